"""The package's on-disk cache folder (fitted ROM tables, doublet-lattice solutions) and its atomic file writer
(also used for database files and ACMI recordings)."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import BinaryIO, Callable

import numpy as np

__all__ = ["atomic_savez", "atomic_write", "cache_dir"]


def cache_dir() -> Path:
    """The on-disk cache folder: ``$SDM_ENV_CACHE_DIR``, else ``$XDG_CACHE_HOME/sdm-env``, else ``~/.cache/sdm-env``."""
    d = os.environ.get("SDM_ENV_CACHE_DIR", "").strip()
    if d:
        return Path(d).expanduser()
    x = os.environ.get("XDG_CACHE_HOME", "").strip()
    if x:
        return Path(x).expanduser() / "sdm-env"
    return Path.home() / ".cache" / "sdm-env"


def atomic_write(path: Path, write: Callable[[BinaryIO], object]) -> None:
    """Write ``path`` atomically through ``write(binary file)``: a unique temporary file in the same folder, flushed
    to disk, then renamed over ``path``, so that concurrent readers and writers (threads, processes, hosts on a
    shared folder) and killed writers never leave a partial file. Raises ``OSError`` (the temporary file is
    removed)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            write(f)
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


def atomic_savez(path: Path, arrays: dict) -> None:
    """Write ``arrays`` as ``path`` (numpy ``savez``, uncompressed) atomically (:func:`atomic_write`)."""
    atomic_write(path, lambda f: np.savez(f, **arrays))
