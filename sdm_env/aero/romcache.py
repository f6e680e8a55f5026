"""On-disk cache of the fitted recursive-ROM tables.

The fit (VarPro exponential fits, kriging of the residues, tabulation; :mod:`sdm_env.aero.romtables`) takes
seconds per process, so the fitted core (tables and exponential fits) is stored as one ``.npz`` (written with
numpy's ``savez``, read back with ``allow_pickle=False``) in the user cache folder (``$SDM_ENV_CACHE_DIR``, else
``$XDG_CACHE_HOME/sdm-env``, else ``~/.cache/sdm-env``). The file name and a copy of the key inside the file are a
SHA-256 of: every array of the database (name, dtype, shape, bytes), the fit settings, :data:`CACHE_FORMAT_VERSION`,
``kernels.TABLES_VERSION``, the numpy and scipy versions and the source text of the modules that compute the fit
(``romtables``, ``romcache``, ``expfit``, ``indicial``, ``kriging``, ``flow_state``), so that a changed database, setting or
fitting code never meets a stale file. Writes are atomic (temporary file in the same folder + ``os.replace``).
A file that cannot be read, whose key differs, or whose arrays fail the consistency checks is ignored (logged as a
warning) and rebuilt. (The fit itself is not bit-reproducible across BLAS thread counts: poles differ at the 1e-6
level between ``OPENBLAS_NUM_THREADS=1`` and the default; with the cache every later process uses the tables of
the process that wrote it.)
"""

from __future__ import annotations

import functools
import hashlib
import importlib
import json
import logging
import time
from pathlib import Path

import numpy as np

from sdm_env import _version
from sdm_env._cachedir import atomic_savez, cache_dir
from sdm_env.aero import kernels as K
from sdm_env.aero.expfit import ExpFit
from sdm_env.aero.romtables import N_TABLES, PAIR_ORDER, FitSettings, FittedTables, check_tables, fit_tables

__all__ = ["CACHE_FORMAT_VERSION", "cache_dir", "cache_key", "cache_path", "fitted_tables"]

_LOG = logging.getLogger(__name__)
#: Bump when the layout of the cache file or the meaning of its arrays changes.
CACHE_FORMAT_VERSION = 2  # 2: the flow-state tables (GK_*) and their identification diagnostics (JSON)
_FIT_MODULES = ("romtables", "romcache", "expfit", "indicial", "kriging", "flow_state")


@functools.lru_cache(maxsize=1)
def _code_digest() -> str:
    """SHA-256 of the numpy/scipy versions and the source of the modules that compute the fit (a code or library
    change invalidates the cache)."""
    import scipy

    h = hashlib.sha256()
    h.update(f"numpy {np.__version__} scipy {scipy.__version__}\n".encode())
    for name in _FIT_MODULES:
        mod = importlib.import_module(f"sdm_env.aero.{name}")
        h.update(name.encode())
        try:
            h.update(Path(str(mod.__file__)).read_bytes())
        except (OSError, TypeError):  # pragma: no cover - frozen installs: fall back to the package version
            h.update(_version.version().encode())
    return h.hexdigest()


def _database_arrays(db) -> list[tuple[str, np.ndarray]]:
    """Every array the fit reads, with a stable name (order fixed by PAIR_ORDER)."""
    arrays = [("alpha", db.alpha), ("mach", db.mach), ("s", db.s)]
    for out, inp in PAIR_ORDER:
        arrays.append((f"step__{out}__{inp}", db.steps[(out, inp)]))
        arrays.append((f"impulse__{out}__{inp}", db.impulse[(out, inp)]))
    for name in ("static_mach", "CL0", "Cm0", "drag_alpha", "drag_mach", "CD", "drag_elevator_k"):
        arrays.append((name, getattr(db, name)))
    for name in ("static_CL", "static_Cm"):  # the fit holds K∞ at the static values when the database has them
        if getattr(db, name, None) is not None:
            arrays.append((name, getattr(db, name)))
    for name in ("elevator_alpha", "elevator_delta", "elevator_mach", "elevator_CL", "elevator_Cm", "elevator_CD"):
        if getattr(db, name, None) is not None:  # copied into the kernels' tables
            arrays.append((name, getattr(db, name)))
    if getattr(db, "local_steps", None) is not None:  # the flow states are identified from the local steps
        for pair in sorted(db.local_steps):
            arrays.append((f"local__{pair[0]}__{pair[1]}", db.local_steps[pair]))
    return arrays


def cache_key(db, settings: tuple) -> str:
    """SHA-256 (hex) of the database's arrays, the settings tuple, the cache and table versions and the fit code."""
    h = hashlib.sha256()
    h.update(f"sdm-env-rom-cache v{CACHE_FORMAT_VERSION} tables v{K.TABLES_VERSION}\n".encode())
    h.update(_code_digest().encode())
    h.update(repr(settings).encode())
    for name, a in _database_arrays(db):
        a = np.ascontiguousarray(a, dtype=np.float64)
        h.update(f"{name}|{a.dtype.str}|{a.shape}\n".encode())
        h.update(a.tobytes())
    return h.hexdigest()


def cache_path(db, key: str) -> Path:
    """The cache file of database ``db`` under ``key``."""
    stem = "".join(c if (c.isalnum() or c in "-_") else "_" for c in str(db.name))[:40] or "db"
    return cache_dir() / f"rom-{stem}-{key[:32]}.npz"


def _to_npz(fitted: FittedTables, key: str) -> dict:
    out = {"key": np.array(key), "format_version": np.array(CACHE_FORMAT_VERSION, dtype=np.int64),
           "fit_seconds": np.array(fitted.fit_seconds, dtype=np.float64),
           "flow_state_diagnostics": np.array(json.dumps(fitted.flow_state_diagnostics, default=float))}
    for i, t in enumerate(fitted.tables):
        out[f"table_{i}"] = np.asarray(t, dtype=np.float64)
    for k, pair in enumerate(PAIR_ORDER):
        f = fitted.fits[pair]
        out[f"fit_{k}_poles"] = f.poles
        out[f"fit_{k}_residues"] = f.residues
        out[f"fit_{k}_steady"] = f.steady
        out[f"fit_{k}_scalars"] = np.array([f.max_error, f.rel_error, f.scale], dtype=np.float64)
    return out


def _from_npz(z, key: str) -> FittedTables:
    """Rebuild from an open npz; raises ValueError on any mismatch or inconsistency."""
    if str(z["key"][()]) != key:
        raise ValueError("key mismatch")
    if int(z["format_version"][()]) != CACHE_FORMAT_VERSION:
        raise ValueError("format version mismatch")
    tables = []
    for i in range(N_TABLES):
        t = np.array(z[f"table_{i}"], dtype=np.float64)  # a private, contiguous copy
        t.setflags(write=False)
        tables.append(t)
    fits = {}
    for k, pair_name in enumerate(PAIR_ORDER):
        sc = np.asarray(z[f"fit_{k}_scalars"], dtype=np.float64)
        fits[pair_name] = ExpFit(poles=np.asarray(z[f"fit_{k}_poles"], dtype=np.float64),
                                 residues=np.asarray(z[f"fit_{k}_residues"], dtype=np.float64),
                                 steady=np.asarray(z[f"fit_{k}_steady"], dtype=np.float64),
                                 max_error=float(sc[0]), rel_error=float(sc[1]), scale=float(sc[2]))
    check_tables(tuple(tables), fits)
    diag = json.loads(str(z["flow_state_diagnostics"][()]))
    return FittedTables(tables=tuple(tables), fits=fits, fit_seconds=float(z["fit_seconds"][()]), from_cache=True,
                        flow_state_diagnostics=diag)


def _load_cached(path: Path, key: str) -> FittedTables | None:
    if not path.is_file():
        return None
    try:
        with np.load(path, allow_pickle=False) as z:
            return _from_npz(z, key)
    except Exception as exc:  # noqa: BLE001 - any unreadable/mismatched file is rebuilt, never trusted
        _LOG.warning("ignoring ROM cache file %s (%s: %s); rebuilding", path, type(exc).__name__, exc)
        return None


def _store_cached(path: Path, key: str, fitted: FittedTables) -> None:
    try:
        atomic_savez(path, _to_npz(fitted, key))
        _LOG.info("stored ROM cache file %s", path)
    except OSError as exc:
        _LOG.warning("could not write the ROM cache file %s (%s)", path, exc)


def fitted_tables(db, settings: FitSettings, *, cache: bool = True) -> FittedTables:
    """The fitted tables of ``db``: from the on-disk cache when allowed and valid, else fitted (and stored)."""
    if not cache:
        return fit_tables(db, settings)
    t0 = time.perf_counter()
    key = cache_key(db, settings.key())
    path = cache_path(db, key)
    hit = _load_cached(path, key)
    if hit is not None:
        _LOG.debug("ROM tables of %s loaded from %s in %.3f s", db.name, path, time.perf_counter() - t0)
        return hit
    _LOG.info("fitting the recursive ROM of database %r (first use with these settings; the tables are then "
              "cached in %s)", db.name, path.parent)
    fitted = fit_tables(db, settings)
    _store_cached(path, key, fitted)
    return fitted
