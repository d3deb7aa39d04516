"""The last lines of `make demo`: what the fitted CF model shows and what to open.

Usage: python scripts/demo_summary.py MODEL_DIR VIZ_RRD
"""

from __future__ import annotations

import json
import sys
from pathlib import Path


def main(model_dir: Path, viz: Path) -> None:
    m = json.loads((model_dir / "metrics.json").read_text())
    names = list(m["u_probe_r2"])

    def r2(key: str) -> str:
        return " / ".join(f"{m[key][n]:.2f}" for n in names)

    ratio = m["val_mse_moving"] / m["copy_c_mse_moving"]
    print(
        f"U carries the confounders ({' / '.join(names)}), which the model never saw: ridge "
        f"probe R^2 {r2('u_probe_r2')} on its {m['data']['val']} validation triplets "
        f"(the untrained encoder {r2('u_probe_r2_random_init')}, ridge on AB statistics "
        f"{r2('ab_stats_probe_r2')})."
    )
    print(
        f"Predicting D: moving-dim MSE {m['val_mse_moving']:.4f} against copy-C "
        f"{m['copy_c_mse_moving']:.4f} (ratio {ratio:.2f})."
    )
    print(
        f"Open the predictions on new triplets (another seed): rerun {viz}\n"
        "  green: the recorded counterfactual, orange: the model's prediction from C and U, "
        "grey: the factual rollout (the key panel names them; the plots on the right follow "
        "the time cursor)."
    )


if __name__ == "__main__":
    main(Path(sys.argv[1]), Path(sys.argv[2]))
