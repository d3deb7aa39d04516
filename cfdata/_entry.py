"""Console-script entry points: check the runtime dependencies before importing the CLIs.

A missing package then gives one line saying what to install instead of an ImportError
traceback from deep inside an import chain.
"""

from __future__ import annotations

import importlib
import sys

#: import name -> what to install
_REQUIRED = {
    "numpy": "numpy>=2",
    "typer": "typer",
    "rich": "rich",
    "gymnasium": "gymnasium",
    "torch": "torch==2.13.0",
    "mcap": "mcap",
    "mcap_protobuf": "mcap-protobuf-support",
    "foxglove_schemas_protobuf": "foxglove-schemas-protobuf",
    "google.protobuf": "protobuf",
}


def _check() -> None:
    for module, package in _REQUIRED.items():
        try:
            importlib.import_module(module)
        except ImportError as exc:
            print(
                f"error: missing dependency {module} ({exc}); install it with "
                f"pip install '{package}', or run `make venv`",
                file=sys.stderr,
            )
            sys.exit(2)


def cfdata() -> None:
    _check()
    from cfdata.cli import main

    main()


def cfmodels() -> None:
    _check()
    from cfmodels.cli import main

    main()


def cftrain() -> None:
    _check()
    from cftrain.cli import main

    main()
