"""The one table of install hints: import name -> what to install, and the extra of
pyproject.toml that installs it. cfdata's own needs are here; ``cfmodels`` and ``cftrain``
add theirs with :func:`register` when their command line starts.

Example:
    >>> from cfdata.base.install import install_hint
    >>> install_hint("mcap")
    "pip install 'mcap'"
    >>> install_hint("rerun")
    "pip install -e '.[viz]' in the project (that is: pip install 'rerun-sdk==0.41.0')"
"""

from __future__ import annotations

import importlib.util

#: import name -> what to install.
PACKAGES = {
    "numpy": "numpy>=2",
    "typer": "typer",
    "rich": "rich",
    "mcap": "mcap",
    "mcap_protobuf": "mcap-protobuf-support",
    "foxglove_schemas_protobuf": "foxglove-schemas-protobuf",
    "google.protobuf": "protobuf",
    "gymnasium": "gymnasium",
    "pyarrow": "pyarrow",
    "minari": "minari",
    "ray": "ray[default,tune]==2.61.0",
    "stable_baselines3": "stable-baselines3",
    "pybullet": "pybullet>=3.2.7",
    "gym": "gym==0.26.2",
    "causal_world": "--no-deps causal-world==1.2",
    "rerun": "rerun-sdk==0.41.0",
    "threadpoolctl": "threadpoolctl",
    "torch": "torch==2.13.0",  # what an SB3 actor (cfdata.sim.sb3file) runs on
}
#: import name -> the extra of pyproject.toml that installs it (the base install has the rest).
EXTRAS = {
    "gymnasium": "sim",
    "pybullet": "sim",
    "gym": "sim",
    "causal_world": "sim",
    "threadpoolctl": "sim",
    "stable_baselines3": "train",
    "torch": "train",
    "rerun": "viz",
    "minari": "minari",
    "ray": "ray",
}
#: What reading a recording needs.
READ = ("numpy", "mcap", "mcap_protobuf", "foxglove_schemas_protobuf", "google.protobuf")
#: What stepping the simulator needs.
SIMULATE = (*READ, "gymnasium", "pybullet", "gym", "causal_world", "threadpoolctl")


def register(packages: dict[str, str], extras: dict[str, str] | None = None) -> None:
    """Add a package's own needs to the table (import name -> pip spec, and -> extra)."""
    PACKAGES.update(packages)
    EXTRAS.update(extras or {})


def missing(name: str) -> bool:
    """True when ``name`` cannot be imported (checked with ``find_spec``: nothing is imported)."""
    try:
        return importlib.util.find_spec(name) is None
    except (ImportError, ValueError):  # a parent package missing, or a None entry in sys.modules
        return True


def install_hint(*names: str) -> str:
    """``pip install -e '.[extra]'`` (the project's extras) or ``pip install 'a' 'b'`` for
    ``names`` (causal-world on its own line: it needs ``--no-deps``)."""
    specs = [PACKAGES.get(n, n) for n in names]
    plain = [f"'{s}'" for s in specs if not s.startswith("--")]
    commands = [f"pip install {' '.join(plain)}"] if plain else []
    commands += [f"pip install {s}" for s in specs if s.startswith("--")]
    extras = sorted({EXTRAS[n] for n in names if n in EXTRAS})
    if extras:
        via = f"pip install -e '.[{','.join(extras)}]' in the project"
        if "causal_world" in names:
            via += " and pip install --no-deps -r requirements-causal-world.txt"
        return f"{via} (that is: {'; '.join(commands)})"
    return "; ".join(commands)
