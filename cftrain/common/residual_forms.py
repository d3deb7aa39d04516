"""How a residual agent's action r in [-1, 1]^9 acts on the base actor's (``--residual-form``,
:class:`cftrain.common.agent.Residual`): the forms, each form's default and largest alpha, and
the torque form's margin. Constants only, so that the configuration reads them without the
agent's imports."""

from __future__ import annotations

#: ``torque``: r moves the torque the controller asks for; ``target``: r moves joint targets.
RESIDUAL_FORMS = ("torque", "target")
RESIDUAL_ALPHA = {"torque": 3.0, "target": 0.3}
RESIDUAL_ALPHA_MAX = {"torque": 4.0, "target": 2.0}
#: The torque form holds the base actor's joint error to this many saturation errors.
TORQUE_MARGIN = 2.0
