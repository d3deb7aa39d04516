"""A dataset card: what a recording holds and how to read it, as Markdown, from the file's own
metadata (``cfdata info --card``; also ``README.md`` of a Parquet export).

Recordings written before the descriptive header keys (units, frame, actions, reward, licence)
get them from this toolkit's constants, which is what those recordings used.
"""

from __future__ import annotations

import json

from cfdata.format.layout import ACTIONS, LAYOUT, WORLD_FRAME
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


def descriptive_header(task: str) -> dict[str, str]:
    """The header keys a card reads (written into every new recording)."""
    from cfdata.format.tasks import SKIP_FRAME, task_spec

    return {
        "observation_units": json.dumps(LAYOUT.units()),
        "world_frame": WORLD_FRAME,
        "actions": ACTIONS,
        "reward": json.dumps(
            {
                "dense_reward_weights": list(task_spec(task).dense_reward_weights),
                "skip_frame": SKIP_FRAME,
            }
        ),  # fmt: skip
        "licence": LICENCE,
    }


def _json(header: dict, key: str, default):
    try:
        return json.loads(header[key])
    except (KeyError, ValueError):
        return default


def card(rec: Recording) -> str:
    """The Markdown card of ``rec``."""
    h = rec.header
    s = rec.summary()
    fallback = descriptive_header(rec.task)
    units = _json(h, "observation_units", json.loads(fallback["observation_units"]))
    reward = _json(h, "reward", json.loads(fallback["reward"]))
    config = _json(h, "config", {})
    normalised = _json(h, "observation_normalised", [])
    lines = [
        f"# {rec.path.name}: CausalWorld {rec.task}, {rec.mode} recording",
        "",
        f"{s['episodes']} episodes, {s['triplets']} (AB, C, D) triplets, {s['steps']} steps; "
        + ("complete." if rec.complete else "**incomplete** (its writer did not finish)."),
        f"Schema version {h.get('schema_version')}; shard {int(h.get('shard', 0)) + 1} of "
        f"{h.get('shards', 1)} (items {_items(h)}).",
        "",
        "## How it was made",
        "",
        f"- actor: {config.get('actor', '?')}; seed {config.get('seed', '?')} (item i is seeded "
        "from (seed, i) alone); horizon T = " + str(config.get("horizon", "?")),
        f"- confounders: {', '.join(config.get('confounders', [])) or 'none'}; ranges: "
        + (", ".join(_json(h, "confounder_ranges", [])) or "CausalWorld's space "
           + str(config.get("space", "A"))),
        f"- do-intervention: {config.get('intervene', 'none')}",
        f"- interventions recorded: {json.dumps(s['interventions'])}",
        f"- versions: {h.get('versions', '?')}",
        "",
        "## Observations",
        "",
        f"{LAYOUT.dim} float32 values per step, in this order. World frame: "
        f"{h.get('world_frame', WORLD_FRAME)}. Quaternions are x, y, z, w (pybullet's order).",
        "",
        "| variable | values | unit | normalised |",
        "|---|---|---|---|",
    ]  # fmt: skip
    for v in LAYOUT.variables:
        sl = LAYOUT.slice(v)
        norm = "yes" if normalised and all(normalised[sl]) else "no"
        lines.append(f"| `{v}` | {sl.start}-{sl.stop - 1} | {units.get(v, '')} | {norm} |")
    lines += [
        "",
        "Normalised values lie in [-1, 1]: raw = (x + 1) / 2 * (high - low) + low, with `low`",
        "and `high` per value in the header keys `observation_low` / `observation_high`.",
        "",
        "## Actions and reward",
        "",
        f"- actions: {h.get('actions', ACTIONS)} ({h.get('action_dim', 9)} values)",
        f"- reward: CausalWorld's dense reward of the task with weights "
        f"{reward.get('dense_reward_weights')}; skip_frame {reward.get('skip_frame')}, "
        f"dt {h.get('dt', '?')} s per step",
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
        f"Licence: {h.get('licence', LICENCE)}.",
        "",
        "```bibtex",
        CITATION,
        "```",
        "",
    ]
    return "\n".join(lines)


def _items(header) -> str:
    """``first-last`` of a shard's items, e.g. ``0-19`` for 20 items from 0."""
    first, count = int(header.get("first_item", 0)), int(header.get("item_count", 0))
    return f"{first}-{first + count - 1}" if count else "none"
