"""Where the toolkit keeps what it can rebuild (decoded triplets, fetched datasets): the user's
cache folder, which follows ``XDG_CACHE_HOME`` (platformdirs)."""

from __future__ import annotations

from pathlib import Path


def cache_root() -> Path:
    """``$XDG_CACHE_HOME/causalcf`` (``~/.cache/causalcf`` when it is unset), or the platform's
    own cache folder elsewhere."""
    # platformdirs: imported where used, not at start-up
    import platformdirs

    return platformdirs.user_cache_path("causalcf")
