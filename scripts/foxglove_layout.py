"""Writes docs/foxglove/cfdata-layout.json: a Foxglove layout for a cfdata recording (the robot
from /robot_description posed by /tf, the block and the goal from /scene, in a 3D panel; the
latched confounders of each episode and the fractional success in plots).

Built with the foxglove-sdk package's layout classes, which the toolkit does not depend on:

    python -m venv /tmp/fg && /tmp/fg/bin/pip install foxglove-sdk
    /tmp/fg/bin/python scripts/foxglove_layout.py
"""

from __future__ import annotations

from pathlib import Path

from foxglove import layouts as fl

OUT = Path(__file__).resolve().parents[1] / "docs/foxglove/cfdata-layout.json"
EPISODE = "/cfdata/episode"
CONFOUNDERS = ("block_mass", "floor_friction")


def layout() -> fl.Layout:
    scene = fl.ThreeDeePanel(
        title="scene",
        config=fl.ThreeDeeConfig(
            follow_tf="world",
            topics={
                "/robot_description": fl.BaseRendererUrdfTopicSettings(visible=True),
                "/scene": fl.BaseRendererSceneUpdateTopicSettings(visible=True),
            },
        ),
    )
    confounders = fl.PlotPanel(
        title="latched confounders (per episode; for evaluation only)",
        config=fl.PlotConfig(
            paths=[
                fl.PlotSeries(
                    value=f'{EPISODE}.confounders[:]{{name=="{name}"}}.value[0]', label=name
                )
                for name in CONFOUNDERS
            ],
            show_legend=True,
        ),
    )
    success = fl.PlotPanel(
        title="fractional success",
        config=fl.PlotConfig(
            paths=[fl.PlotSeries(value="/cfdata/step.fractional_success", label="success")],
        ),
    )
    plots = fl.SplitContainer(
        direction="column",
        items=[fl.SplitItem(content=confounders), fl.SplitItem(content=success)],
    )
    return fl.Layout(
        content=fl.SplitContainer(
            direction="row",
            items=[fl.SplitItem(proportion=2, content=scene), fl.SplitItem(content=plots)],
        )
    )


if __name__ == "__main__":
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(layout().to_json() + "\n")
    print(OUT)
