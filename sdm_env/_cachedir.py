"""The package's on-disk cache folder (fitted ROM tables, doublet-lattice solutions)."""

from __future__ import annotations

import os
from pathlib import Path

__all__ = ["cache_dir"]


def cache_dir() -> Path:
    """The on-disk cache folder: ``$SDM_ENV_CACHE_DIR``, else ``$XDG_CACHE_HOME/sdm-env``, else ``~/.cache/sdm-env``."""
    d = os.environ.get("SDM_ENV_CACHE_DIR", "").strip()
    if d:
        return Path(d).expanduser()
    x = os.environ.get("XDG_CACHE_HOME", "").strip()
    if x:
        return Path(x).expanduser() / "sdm-env"
    return Path.home() / ".cache" / "sdm-env"
