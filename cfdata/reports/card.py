"""A dataset card: what a recording holds and how to read it, as Markdown, from the file's own
metadata (``cfdata info --card``; also ``README.md`` of a Parquet export).

Recordings written before the descriptive header keys (units, frame, actions, reward, licence)
get them from this toolkit's constants, which is what those recordings used.
"""

from __future__ import annotations

import json
from typing import Any

from cfdata.data.layout import ACTIONS, N_JOINTS, WORLD_FRAME
from cfdata.data.tasks import SKIP_FRAME, task_spec
from cfdata.format.header import RecordingHeader
from cfdata.format.reader import Recording

LICENCE = "MIT (the toolkit's licence; CausalWorld, the simulator, is MIT-licensed too)"
CITATION = """\
@inproceedings{he2023causalcf,
  title     = {Causal Counterfactuals for Improving the Robustness of Reinforcement Learning},
  author    = {He, Tom and Gajcin, Jasmina and Dusparic, Ivana},
  booktitle = {Proceedings of AAMAS 2023},
  year      = {2023}
}
@inproceedings{ahmed2021causalworld,
  title     = {CausalWorld: A Robotic Manipulation Benchmark for Causal Structure and Transfer
               Learning},
  author    = {Ahmed, Ossama and Tr{\\"a}uble, Frederik and Goyal, Anirudh and Neitz, Alexander
               and W{\\"u}thrich, Manuel and Bengio, Yoshua and Sch{\\"o}lkopf, Bernhard and
               Bauer, Stefan},
  booktitle = {International Conference on Learning Representations},
  year      = {2021}
}"""


def descriptive_header(task: str) -> dict[str, Any]:
    """The header fields a card reads (written into every new recording), by field name."""

    return {
        "observation_units": task_spec(task).layout.units(),
        "world_frame": WORLD_FRAME,
        "actions": ACTIONS,
        "reward": {
            "dense_reward_weights": list(task_spec(task).dense_reward_weights),
            "skip_frame": SKIP_FRAME,
        },
        "licence": LICENCE,
    }


def card(rec: Recording) -> str:
    """The Markdown card of ``rec``."""
    h = rec.header
    s = rec.summary()
    fallback = descriptive_header(rec.task)
    units = h.observation_units or fallback["observation_units"]
    reward = h.reward or fallback["reward"]
    config = h.config
    normalised = h.observation_normalised
    layout = rec.layout
    lines = [
        f"# {rec.path.name}: CausalWorld {rec.task}, {rec.mode} recording",
        "",
        f"{s['episodes']} episodes, {s['triplets']} (AB, C, D) triplets, {s['steps']} steps; "
        + ("complete." if rec.complete else "**incomplete** (its writer did not finish)."),
        f"Schema version {h.schema_version}; shard {(h.shard or 0) + 1} of "
        f"{h.shards or 1} (items {_items(h)}).",
        "",
        "## How it was made",
        "",
        f"- actor: {config.get('actor', '?')}; seed {config.get('seed', '?')} (item i is seeded "
        "from (seed, i) alone); horizon T = " + str(config.get("horizon", "?")),
        f"- confounders: {', '.join(config.get('confounders', [])) or 'none'}; ranges: "
        + (
            ", ".join(h.confounder_ranges or ())
            or "CausalWorld's space " + str(config.get("space", "A"))
        ),
        f"- do-intervention: {config.get('intervene', 'none')}",
        f"- interventions recorded: {json.dumps(s['interventions'])}",
        f"- versions: {json.dumps(h.versions, sort_keys=True) if h.versions else '?'}",
        "",
        "## Observations",
        "",
        f"{layout.dim} float32 values per step, in this order. World frame: "
        f"{h.world_frame or WORLD_FRAME}. Quaternions are x, y, z, w (pybullet's order).",
        "",
        "| variable | values | unit | normalised |",
        "|---|---|---|---|",
    ]
    for v in layout.variables:
        sl = layout.slice(v)
        norm = "yes" if normalised and all(normalised[sl]) else "no"
        lines.append(f"| `{v}` | {sl.start}-{sl.stop - 1} | {units.get(v, '')} | {norm} |")
    lines += [
        "",
        "Normalised values lie in [-1, 1]: raw = (x + 1) / 2 * (high - low) + low, with `low`",
        "and `high` per value in the header keys `observation_low` / `observation_high`.",
        "",
        "## Actions and reward",
        "",
        f"- actions: {h.actions or ACTIONS} ({h.action_dim or N_JOINTS} values)",
        f"- reward: CausalWorld's dense reward of the task with weights "
        f"{reward.get('dense_reward_weights')}; skip_frame {reward.get('skip_frame')}, "
        f"dt {h.dt!r} s per step",
        "- `fractional_success` per step: the task's own measure of progress, in [0, 1]",
        "",
        "## What is privileged",
        "",
        "The latched confounders (block mass, floor friction) are stored with every episode and",
        "triplet **for evaluation only**: a model or an agent must infer them from the",
        "observations; a deployed one would not be told them.",
        "",
        "## Licence and citation",
        "",
        f"Licence: {h.licence or LICENCE}.",
        "",
        "```bibtex",
        CITATION,
        "```",
        "",
    ]
    return "\n".join(lines)


def _items(header: RecordingHeader) -> str:
    """``first-last`` of a shard's items, e.g. ``0-19`` for 20 items from 0."""
    first = header.first_item or 0
    count = header.item_count or 0
    return f"{first}-{first + count - 1}" if count else "none"
