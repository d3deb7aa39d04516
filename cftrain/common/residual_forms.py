"""How a residual agent's action r in [-1, 1]^9 acts on the base actor's (``--residual-form``,
:class:`cftrain.common.agent.Residual`): the forms, each form's default and largest alpha, and
the earlier torque form's margin. Constants only, so that the configuration reads them without
the agent's imports."""

from __future__ import annotations

#: ``substep``: r adds ``alpha r`` caps to the controller's clipped torque at every simulation
#: sub-step (the default); ``torque``: the earlier once-a-step form, r moving the torque the
#: controller asks on the step's first sub-step through the joint target; ``target``: r moves
#: joint targets.
RESIDUAL_FORMS = ("substep", "torque", "target")
RESIDUAL_ALPHA = {"substep": 1.0, "torque": 3.0, "target": 0.3}
RESIDUAL_ALPHA_MAX = {"substep": 2.0, "torque": 4.0, "target": 2.0}
#: The torque form holds the base actor's joint error to this many saturation errors.
TORQUE_MARGIN = 2.0
