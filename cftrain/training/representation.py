"""The causal representation a run uses: loaded from a CF model folder and checked."""

from __future__ import annotations

from pathlib import Path

from cfdata.base.errors import ConfigError
from cfdata.data.tasks import task_spec
from cftrain.common.config import TrainConfig, Variant


def load_representation(cfg: TrainConfig):
    """The CF model's :class:`~cfmodels.rep.CausalRepresentation` for the variant, checked:
    ``transfer`` needs a model fitted on another task (of the same observation layout: pushing
    and picking), the other variants one fitted on this task; ``causal_rep.npy`` must have the
    model's width."""
    # torch: imported where used, not at start-up
    from cfmodels.rep import CausalRepresentation

    rep = CausalRepresentation.load(Path(cfg.cf_model))
    fitted_on = rep.loaded.task
    if cfg.variant is Variant.TRANSFER and fitted_on == cfg.task:
        raise ConfigError(
            f"transfer needs a CF model fitted on another task; {cfg.cf_model} was fitted on "
            f"{fitted_on}"
        )
    if cfg.variant is not Variant.TRANSFER and fitted_on != cfg.task:
        raise ConfigError(
            f"{cfg.cf_model} was fitted on {fitted_on}, not {cfg.task}; use --variant transfer"
        )
    layout = task_spec(cfg.task).layout
    if rep.model.layout != layout:
        raise ConfigError(
            f"{cfg.cf_model} was fitted on another observation layout ({fitted_on}, "
            f"{rep.model.layout.dim} values) than {cfg.task}'s ({layout.dim})"
        )
    if rep.constant is None:
        raise ConfigError(f"{cfg.cf_model} has no causal_rep.npy")
    if rep.constant.shape != (rep.dim,):
        raise ConfigError(
            f"{cfg.cf_model}/causal_rep.npy has shape {rep.constant.shape}, the model gives "
            f"({rep.dim},)"
        )
    return rep
