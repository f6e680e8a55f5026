"""The package's on-disk cache folder (fitted ROM tables, doublet-lattice solutions)."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np

__all__ = ["atomic_savez", "cache_dir"]


def cache_dir() -> Path:
    """The on-disk cache folder: ``$SDM_ENV_CACHE_DIR``, else ``$XDG_CACHE_HOME/sdm-env``, else ``~/.cache/sdm-env``."""
    d = os.environ.get("SDM_ENV_CACHE_DIR", "").strip()
    if d:
        return Path(d).expanduser()
    x = os.environ.get("XDG_CACHE_HOME", "").strip()
    if x:
        return Path(x).expanduser() / "sdm-env"
    return Path.home() / ".cache" / "sdm-env"


def atomic_savez(path: Path, arrays: dict) -> None:
    """Write ``arrays`` as ``path`` (numpy ``savez``) atomically: a temporary file in the same folder, flushed to
    disk, then renamed over ``path``, so that concurrent readers and killed writers never leave a partial file.
    Raises ``OSError`` (the temporary file is removed)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=path.stem + ".", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            np.savez(f, **arrays)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)  # atomic on POSIX and Windows
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise
