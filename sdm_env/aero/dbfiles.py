"""File formats of the indicial database: the ``.npz`` file and the folder of CSV tables.

Readers return the keyword arguments of :class:`sdm_env.aero.schema.IndicialDatabase` (plain arrays, dicts and
strings); writers take the fields of a validated database. Validation of the content is the schema's; this
module checks what only the file can tell: its structure, member names and sizes, types of the metadata values,
and (CSV) the file and line of every row.

``.npz`` reading never unpickles and never decompresses more than the file's own structure allows: the zip
directory is checked first (a member whose name is not one of the format's keys is rejected without being read),
each member's ``.npy`` header is read (a few hundred bytes) to learn its dtype and shape, the shapes must agree
with the sample counts (``alpha``, ``s``, ``static_mach``, ``drag_alpha``, ``drag_mach``, ``holdout_alpha``)
before any array body is decompressed, and each body is read up to exactly the size its header declares.
Corrupt compressed data (``zlib.error``, ``BadZipFile``, a CRC mismatch) becomes a :class:`DatabaseError`
naming the file.

Writing is atomic: a uniquely named temporary file in the target folder, then ``os.replace``, so two writers of
one path never collide and a reader never sees a half-written file.
"""

from __future__ import annotations

import csv
import datetime as _dt
import json
import math
import stat
import zipfile
import zlib
from collections.abc import Callable, Iterator, Mapping
from pathlib import Path
from typing import Any

import numpy as np
from numpy.lib import format as npy_format

from sdm_env._cachedir import atomic_write
from sdm_env.aero.dbspec import (
    FORMAT_NAME,
    FORMAT_VERSION,
    INPUTS,
    LOCAL_PAIRS,
    OUTPUTS,
    PAIRS,
    READABLE_VERSIONS,
    UNITS,
    DatabaseError,
    fail,
    pair_key,
)

__all__ = ["CSV_FILES", "file_identity", "read_csv_folder", "read_npz", "write_csv_folder", "write_npz"]

#: The CSV folder's files and the database fields each one holds (errors about a field name its file).
CSV_FILES = {
    "steps.csv": ("alpha", "mach", "s", "steps", "local_steps"),
    "impulse.csv": ("impulse",),
    "static.csv": ("static_mach", "CL0", "Cm0", "static_CL", "static_Cm"),
    "drag.csv": ("drag_alpha", "drag_mach", "CD", "drag_elevator_k"),
    "elevator.csv": ("elevator_alpha", "elevator_delta", "elevator_mach", "elevator_CL", "elevator_Cm", "elevator_CD"),
    "reference.json": ("name", "reference", "provenance"),
}
# The JSON metadata is a description, not data: it does not grow with the database.
_METADATA_MAX_BYTES = 16 * 2**20
# Slack for a member's .npy header on top of its data (numpy's headers are 128 bytes, or a multiple of 64).
_NPY_HEADER_MAX = 65536


# -- identity of a source on disk --------------------------------------------------------------------------------------
def _stat_key(path: Path) -> tuple:
    st = path.stat()
    return (path.name, st.st_size, st.st_mtime_ns, st.st_ino)


def file_identity(path: str | Path) -> tuple:
    """A hashable key that changes when the database at ``path`` is re-saved or edited.

    For a file: its resolved path, size, modification time [ns] and inode; for a CSV folder: its resolved path
    and the same for each of its files (a file added, removed or edited in place changes the key). Raises
    FileNotFoundError when ``path`` does not exist.
    """
    path = Path(path).resolve()
    if path.is_dir():
        files = sorted(p for p in path.iterdir() if p.is_file())
        return (str(path), "folder", tuple(_stat_key(p) for p in files))
    return (str(path), "file", _stat_key(path))


# -- .npz ------------------------------------------------------------------------------------------------------------------
#: Members added by format version 2 (optional there; a version-1 file holding one is rejected).
_V2_KEYS = frozenset({"static_CL", "static_Cm", *(f"local_step__{pair_key(p)}" for p in LOCAL_PAIRS),
                      "elevator_alpha", "elevator_delta", "elevator_mach", "elevator_CL", "elevator_Cm", "elevator_CD"})
_ELEVATOR_KEYS = ("elevator_alpha", "elevator_delta", "elevator_mach", "elevator_CL", "elevator_Cm", "elevator_CD")


def _array_keys(meta_pairs: tuple = PAIRS) -> set[str]:
    keys = {"alpha", "mach", "s", "static_mach", "CL0", "Cm0", "drag_alpha", "drag_mach", "CD", "drag_elevator_k",
            "holdout_alpha", "holdout_mach"}
    for pair in meta_pairs:
        keys |= {f"step__{pair_key(pair)}", f"impulse__{pair_key(pair)}", f"holdout_step__{pair_key(pair)}"}
    return keys | _V2_KEYS


_ARRAY_KEYS = frozenset(_array_keys())


def _expected_shapes(shapes: Mapping[str, tuple]) -> dict[str, tuple]:
    """The shape every present member must have, given the 1-D members that fix the counts."""

    def n(key: str) -> int:
        shape = shapes.get(key, ())
        return int(shape[0]) if len(shape) == 1 else -1

    m, p, k, na, nm, mh = n("alpha"), n("s"), n("static_mach"), n("drag_alpha"), n("drag_mach"), n("holdout_alpha")
    ea, ed, em = n("elevator_alpha"), n("elevator_delta"), n("elevator_mach")
    expect: dict[str, tuple] = {"mach": (m,), "CL0": (k,), "Cm0": (k,), "CD": (na, nm), "drag_elevator_k": (nm,),
                                "holdout_mach": (mh,), "static_CL": (m,), "static_Cm": (m,)}
    for key in ("elevator_CL", "elevator_Cm", "elevator_CD"):
        expect[key] = (ea, ed, em)
    for pair in LOCAL_PAIRS:
        expect[f"local_step__{pair_key(pair)}"] = (m, p)
    for pair in PAIRS:
        expect[f"step__{pair_key(pair)}"] = (m, p)
        expect[f"impulse__{pair_key(pair)}"] = (m,)
        expect[f"holdout_step__{pair_key(pair)}"] = (mh, p)
    return expect


class _Member:
    """One ``.npy`` member of the zip: its header, and a bounded read of its body."""

    def __init__(self, zf: zipfile.ZipFile, info: zipfile.ZipInfo) -> None:
        self.zf, self.info = zf, info
        with zf.open(info) as fh:
            version = npy_format.read_magic(fh)
            if version == (1, 0):
                shape, fortran, dtype = npy_format.read_array_header_1_0(fh)
            elif version == (2, 0):
                shape, fortran, dtype = npy_format.read_array_header_2_0(fh)
            else:
                raise ValueError(f"unsupported .npy version {version}")
            self.offset = fh.tell()
        self.shape, self.fortran, self.dtype = tuple(shape), bool(fortran), np.dtype(dtype)

    @property
    def nbytes(self) -> int:
        return int(math.prod(self.shape)) * self.dtype.itemsize

    def read(self) -> np.ndarray:
        """The array, decompressing no more than its header declares (and checking the member's CRC)."""
        with self.zf.open(self.info) as fh:
            fh.read(self.offset)
            body = fh.read(self.nbytes)
            trailing = fh.read(1)  # reaching the end also makes zipfile check the CRC
        if len(body) != self.nbytes or trailing:
            raise ValueError("member size does not match its header")
        arr = np.frombuffer(body, dtype=self.dtype)
        return arr.reshape(self.shape, order="F" if self.fortran else "C").copy()


def read_npz(path: str | Path) -> dict[str, Any]:
    """Read a database file written by :func:`write_npz`: the keyword arguments of ``IndicialDatabase``."""
    path = Path(path)
    src = str(path)
    if not path.exists():
        raise FileNotFoundError(f"indicial database file not found: {src}")
    if not stat.S_ISREG(path.stat().st_mode):
        raise DatabaseError(f"{src}: not a database file (not a regular file)", source=src)
    try:
        with zipfile.ZipFile(path) as zf:
            return _read_zip(zf, src, path.stem)
    except DatabaseError:
        raise
    except (zipfile.BadZipFile, zlib.error, EOFError, OSError, ValueError, NotImplementedError) as exc:
        raise DatabaseError(f"{src}: not a readable .npz indicial database ({type(exc).__name__}: {exc})",
                            source=src) from None


def _read_zip(zf: zipfile.ZipFile, src: str, stem: str) -> dict[str, Any]:
    infos: dict[str, zipfile.ZipInfo] = {}
    for info in zf.infolist():
        key = info.filename[:-4] if info.filename.endswith(".npy") else info.filename
        if key != "__metadata__" and key not in _ARRAY_KEYS:
            raise fail(src, key, "unknown member (not a field of the sdm-env indicial format); the file is not read")
        if key in infos:
            raise fail(src, key, "member appears twice in the zip directory")
        infos[key] = info
    if "__metadata__" not in infos:
        raise fail(src, "__metadata__", "missing (not an sdm-env indicial database)")
    members = {}
    for key, info in infos.items():
        member = _Member(zf, info)
        if member.dtype.hasobject:
            raise fail(src, key, "object arrays are not read (the file would need unpickling)")
        members[key] = member
    meta = _read_metadata(members.pop("__metadata__"), src)
    for key, member in members.items():
        if member.dtype.kind not in "fiu":
            raise fail(src, key, f"must hold real numbers, got dtype {member.dtype} "
                       + ("(complex values are not accepted)" if member.dtype.kind == "c" else ""))
    if meta["format_version"] == 1:
        late = sorted(set(members) & _V2_KEYS)
        if late:
            raise fail(src, late[0], "member of format version 2 in a version-1 file")
    shapes = {key: member.shape for key, member in members.items()}
    for key, shape in _expected_shapes(shapes).items():
        if key in shapes and -1 not in shape and shapes[key] != shape:  # -1: the count's own member is missing
            raise fail(src, key, f"shape {shapes[key]} does not match the sample counts (expected {shape})")
    for key in ("alpha", "s", "static_mach", "drag_alpha", "drag_mach", "holdout_alpha", "elevator_alpha",
                "elevator_delta", "elevator_mach"):
        if key in shapes and len(shapes[key]) != 1:
            raise fail(src, key, f"expected a 1-D array, got shape {shapes[key]}")
    for key, member in members.items():
        if member.info.file_size > member.nbytes + _NPY_HEADER_MAX:
            raise fail(src, key, f"member holds {member.info.file_size} bytes, its header declares {member.nbytes}")
    data = {key: member.read() for key, member in members.items()}
    return _fields_from_npz(data, meta, src, stem)


def _read_metadata(member: _Member, src: str) -> dict:
    if member.dtype.kind != "U" or member.shape != () or member.nbytes > _METADATA_MAX_BYTES:
        raise fail(src, "__metadata__", f"must be one JSON string of at most {_METADATA_MAX_BYTES} bytes "
                   f"(got dtype {member.dtype}, shape {member.shape})")
    try:
        meta = json.loads(str(member.read()[()]))
    except (ValueError, TypeError) as exc:
        raise fail(src, "__metadata__", f"is not valid JSON ({exc})") from None
    if not isinstance(meta, dict) or meta.get("format") != FORMAT_NAME:
        got = meta.get("format") if isinstance(meta, dict) else meta
        raise fail(src, "__metadata__.format", f"expected {FORMAT_NAME!r}, got {got!r}")
    version = meta.get("format_version")
    if type(version) is not int or version not in READABLE_VERSIONS:  # noqa: E721 - True and 1.0 are not versions
        raise fail(src, "__metadata__.format_version",
                   f"file has version {version!r}, this sdm-env reads versions {list(READABLE_VERSIONS)} (an integer)")
    units = meta.get("units", {})
    if isinstance(units, dict) and units.get("alpha", "rad") != "rad":
        raise fail(src, "__metadata__.units.alpha", f"expected 'rad', got {units.get('alpha')!r}")
    return meta


def _fields_from_npz(data: dict[str, np.ndarray], meta: dict, src: str, stem: str) -> dict[str, Any]:
    def need(key: str) -> np.ndarray:
        if key not in data:
            raise fail(src, key, "missing array")
        return data[key]

    name = meta.get("name", stem)
    if not isinstance(name, str):
        raise fail(src, "__metadata__.name", f"must be a string, got {name!r}")
    if meta["format_version"] == 1 and np.any(need("alpha") < 0):
        raise fail(src, "alpha", "a version-1 file holds samples at alpha >= 0 only (negative alpha by symmetry)")
    local = None
    if any(f"local_step__{pair_key(p)}" in data for p in LOCAL_PAIRS):
        local = {pair: need(f"local_step__{pair_key(pair)}") for pair in LOCAL_PAIRS}
    holdout = None
    if "holdout_alpha" in data:
        holdout = {
            "alpha": data["holdout_alpha"],
            "mach": need("holdout_mach"),
            "steps": {pair: need(f"holdout_step__{pair_key(pair)}") for pair in PAIRS},
        }
    return {
        "name": name,
        "alpha": need("alpha"),
        "mach": need("mach"),
        "s": need("s"),
        "steps": {pair: need(f"step__{pair_key(pair)}") for pair in PAIRS},
        "impulse": {pair: data[f"impulse__{pair_key(pair)}"] for pair in PAIRS if f"impulse__{pair_key(pair)}" in data},
        "static_mach": need("static_mach"),
        "CL0": need("CL0"),
        "Cm0": need("Cm0"),
        "drag_alpha": need("drag_alpha"),
        "drag_mach": need("drag_mach"),
        "CD": need("CD"),
        "drag_elevator_k": data.get("drag_elevator_k"),
        "reference": meta.get("reference", {}),
        "provenance": meta.get("provenance", {}),
        "holdout": holdout,
        "static_CL": data.get("static_CL"),
        "static_Cm": data.get("static_Cm"),
        "local_steps": local,
        **{key: data.get(key) for key in _ELEVATOR_KEYS},
        "source": src,
    }


def write_npz(path: str | Path, fields: Mapping[str, Any]) -> Path:
    """Write the fields of a validated database as a compressed ``.npz`` (float64 arrays + JSON metadata).

    ``fields``: ``name``, ``reference`` (dict), ``provenance`` (dict), the arrays, ``steps`` and ``impulse``
    ({pair: array}) and ``holdout`` (None or {"alpha", "mach", "steps"}). Returns the path written.
    """
    path = Path(path)
    if path.suffix != ".npz":
        raise ValueError(f"database path must end in .npz, got {str(path)!r}")
    version = int(fields.get("format_version", FORMAT_VERSION))
    meta = {
        "format": FORMAT_NAME,
        "format_version": version,
        "name": fields["name"],
        "units": UNITS,
        "reference": dict(fields["reference"]),
        "provenance": dict(fields["provenance"]),
        "pairs": [list(p) for p in PAIRS],
        "saved": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
    }
    arrays: dict[str, Any] = {"__metadata__": np.array(json.dumps(meta))}
    for key in ("alpha", "mach", "s", "static_mach", "CL0", "Cm0", "drag_alpha", "drag_mach", "CD", "drag_elevator_k"):
        arrays[key] = np.asarray(fields[key], dtype=np.float64)
    for pair in PAIRS:
        arrays[f"step__{pair_key(pair)}"] = np.asarray(fields["steps"][pair], dtype=np.float64)
        arrays[f"impulse__{pair_key(pair)}"] = np.asarray(fields["impulse"][pair], dtype=np.float64)
    if version >= 2:
        for key in ("static_CL", "static_Cm", *_ELEVATOR_KEYS):
            if fields.get(key) is not None:
                arrays[key] = np.asarray(fields[key], dtype=np.float64)
        for pair in LOCAL_PAIRS:
            if fields.get("local_steps") is not None:
                arrays[f"local_step__{pair_key(pair)}"] = np.asarray(fields["local_steps"][pair], dtype=np.float64)
    holdout = fields.get("holdout")
    if holdout is not None:
        arrays["holdout_alpha"] = np.asarray(holdout["alpha"], dtype=np.float64)
        arrays["holdout_mach"] = np.asarray(holdout["mach"], dtype=np.float64)
        for pair in PAIRS:
            arrays[f"holdout_step__{pair_key(pair)}"] = np.asarray(holdout["steps"][pair], dtype=np.float64)
    atomic_write(path, lambda fh: np.savez_compressed(fh, **arrays))
    return path


# -- CSV folder --------------------------------------------------------------------------------------------------------
def _rows(path: Path, columns: list[str]) -> Iterator[tuple[str, dict[str, str]]]:
    """(``"<file>:<line>"``, row) for every row of a CSV file with at least ``columns`` (physical line numbers)."""
    if not path.is_file():
        raise fail(str(path.parent), path.name, "missing file")
    with open(path, newline="") as fh:
        reader = csv.DictReader(fh)
        header = reader.fieldnames or []
        missing = [c for c in columns if c not in header]
        if missing:
            raise fail(str(path), ",".join(missing), f"missing column(s); the header is {header}")
        for row in reader:
            yield f"{path}:{reader.line_num}", row  # line_num counts the blank lines DictReader skips


def _num(row: Mapping[str, str], field: str, src: str) -> float:
    try:
        value = float(row[field])
    except (TypeError, ValueError):
        raise DatabaseError(f"{src}: field '{field}': not a number ({row.get(field)!r})", source=src, field=field) from None
    if not math.isfinite(value):
        raise DatabaseError(f"{src}: field '{field}': NaN or inf", source=src, field=field)
    return value


_LOCAL_INPUT = "alpha_local"  # the input name of the local α-steps in steps.csv


def _pair(row: Mapping[str, str], src: str, local: bool = False) -> tuple[str, str]:
    pair = (row["output"], row["input"])
    if pair not in PAIRS and not (local and pair[1] == _LOCAL_INPUT and pair[0] in OUTPUTS):
        inputs = (*INPUTS, _LOCAL_INPUT) if local else INPUTS
        raise DatabaseError(f"{src}: field 'output,input': unknown pair {pair}; expected output in {OUTPUTS}, input in {inputs}",
                            source=src, field="output,input")
    return pair


def _header(path: Path) -> list[str]:
    with open(path, newline="") as fh:
        return next(csv.reader(fh), [])


class _Table:
    """Rows keyed by a tuple; a second row with a key already seen is an error naming both lines."""

    def __init__(self, what: str) -> None:
        self.what = what
        self.values: dict[tuple, Any] = {}
        self.first: dict[tuple, str] = {}

    def add(self, key: tuple, value: Any, src: str) -> None:
        if key in self.values:
            same = "the same value" if self.values[key] == value else f"a different value ({self.values[key]!r})"
            raise DatabaseError(f"{src}: duplicate row for {self.what} = {key}: already given at {self.first[key]} with {same}",
                                source=src, field=self.what)
        self.values[key] = value
        self.first[key] = src


def read_csv_folder(folder: str | Path) -> dict[str, Any]:
    """Read a folder of CSV tables: the keyword arguments of ``IndicialDatabase`` (see docs/architecture.md).

    Files: ``steps.csv`` (output,input,alpha_deg,mach,s,value; rows with input ``alpha_local`` are the optional
    local α-steps), ``static.csv`` (mach,CL0,Cm0 — or per sample alpha_deg,mach,CL,Cm, the zero-α rows giving
    C_0(M)), ``drag.csv`` (alpha_deg,mach,CD), optional ``impulse.csv`` (output,input,alpha_deg,mach,value),
    optional ``elevator.csv`` (alpha_deg,delta_e_deg,mach,CL,Cm,CD) and ``reference.json`` (name, S, cbar, b,
    x_ref, dimension, provenance). Every (output, input) pair must be present for every sample on one common time
    grid; α in degrees (the ``_deg`` columns), signed (samples at negative α make the database asymmetric).
    """
    folder = Path(folder)
    if not folder.is_dir():
        raise FileNotFoundError(f"CSV database folder not found: {folder}")
    ref_path = folder / "reference.json"
    if not ref_path.is_file():
        raise fail(str(folder), "reference.json", "missing file")
    try:
        ref = json.loads(ref_path.read_text())
    except ValueError as exc:
        raise fail(str(ref_path), "reference.json", f"invalid JSON ({exc})") from None
    if not isinstance(ref, dict):
        raise fail(str(ref_path), "reference.json", "must hold a JSON object")
    ref = dict(ref)
    name = ref.pop("name", folder.name)
    if not isinstance(name, str):
        raise fail(str(ref_path), "name", f"must be a string, got {name!r}")
    provenance = ref.pop("provenance", {"source": "csv", "folder": str(folder)})

    steps_file = folder / "steps.csv"
    step_rows = _Table("(output, input, alpha_deg, mach, s)")
    for src, row in _rows(steps_file, ["output", "input", "alpha_deg", "mach", "s", "value"]):
        pair = _pair(row, src, local=True)
        step_rows.add((*pair, _num(row, "alpha_deg", src), _num(row, "mach", src), _num(row, "s", src)), _num(row, "value", src), src)
    if not step_rows.values:
        raise fail(str(steps_file), "value", "no rows")
    samples: dict[tuple[float, float], dict] = {}
    for (o, i, a, m, s), v in step_rows.values.items():
        samples.setdefault((a, m), {}).setdefault((o, i), []).append((s, v))
    keys: list[tuple[float, float]] = sorted(samples)
    s_grid = None
    local_pairs = tuple((o, _LOCAL_INPUT) for o in OUTPUTS)
    has_local = any(p in rows for rows in samples.values() for p in local_pairs)
    steps: dict[tuple[str, str], list] = {pair: [] for pair in PAIRS + local_pairs}
    for key in keys:
        for pair in PAIRS + (local_pairs if has_local else ()):
            if pair not in samples[key]:
                raise fail(str(steps_file), "output,input", f"sample alpha_deg={key[0]}, mach={key[1]} lacks pair {pair}")
            rows = sorted(samples[key][pair])
            s_vals = np.array([r[0] for r in rows])
            if s_grid is None:
                s_grid = s_vals
            elif s_vals.shape != s_grid.shape or not np.allclose(s_vals, s_grid, rtol=0, atol=1e-9):
                raise fail(str(steps_file), "s", f"time grid of sample alpha_deg={key[0]}, mach={key[1]}, pair {pair} differs from the first sample's")
            steps[pair].append([r[1] for r in rows])

    impulse = None
    imp_path = folder / "impulse.csv"
    if imp_path.is_file():
        index = {k: n for n, k in enumerate(keys)}
        imp_rows = _Table("(output, input, alpha_deg, mach)")
        for src, row in _rows(imp_path, ["output", "input", "alpha_deg", "mach", "value"]):
            pair = _pair(row, src)
            sample = (_num(row, "alpha_deg", src), _num(row, "mach", src))
            if sample not in index:
                raise DatabaseError(f"{src}: field 'alpha_deg,mach': no sample {sample} in steps.csv", source=src, field="alpha_deg,mach")
            imp_rows.add((*pair, *sample), _num(row, "value", src), src)
        impulse = {pair: np.zeros(len(keys)) for pair in PAIRS}
        for (o, i, a, m), v in imp_rows.values.items():
            impulse[(o, i)][index[(a, m)]] = v

    static_file = folder / "static.csv"
    static_cl = static_cm = None
    if static_file.is_file() and "alpha_deg" in _header(static_file):
        static, static_cl, static_cm = _per_sample_static(static_file, keys)
    else:
        static_rows = _Table("mach")
        for src, row in _rows(static_file, ["mach", "CL0", "Cm0"]):
            static_rows.add((_num(row, "mach", src),), (_num(row, "CL0", src), _num(row, "Cm0", src)), src)
        static = sorted((k[0], *v) for k, v in static_rows.values.items())

    drag = _Table("(alpha_deg, mach)")
    for src, row in _rows(folder / "drag.csv", ["alpha_deg", "mach", "CD"]):
        drag.add((_num(row, "alpha_deg", src), _num(row, "mach", src)), _num(row, "CD", src), src)
    da = sorted({k[0] for k in drag.values})
    dm = sorted({k[1] for k in drag.values})
    missing = [(a, m) for a in da for m in dm if (a, m) not in drag.values]
    if missing:
        raise fail(str(folder / "drag.csv"), "CD", f"table is not a full alpha x mach grid; missing {missing[:3]}")
    elevator = _elevator_csv(folder / "elevator.csv") if (folder / "elevator.csv").is_file() else {}
    return {
        **elevator,
        "static_CL": static_cl,
        "static_Cm": static_cm,
        "local_steps": {(o, "alpha"): np.array(steps[(o, _LOCAL_INPUT)]) for o in OUTPUTS} if has_local else None,
        "name": name,
        "alpha": np.radians([k[0] for k in keys]),
        "mach": [k[1] for k in keys],
        "s": s_grid,
        "steps": {pair: np.array(steps[pair]) for pair in PAIRS},
        "impulse": impulse,
        "static_mach": [r[0] for r in static],
        "CL0": [r[1] for r in static],
        "Cm0": [r[2] for r in static],
        "drag_alpha": np.radians(da),
        "drag_mach": dm,
        "CD": np.array([[drag.values[(a, m)] for m in dm] for a in da]),
        "reference": ref,
        "provenance": provenance,
        "source": str(folder),
    }


def _per_sample_static(path: Path, keys: list[tuple[float, float]]) -> tuple[list, np.ndarray, np.ndarray]:
    """static.csv in its per-sample form (``alpha_deg,mach,CL,Cm``, format 2): the zero-α rows give C_0(M) (the
    static Mach levels), every sample of steps.csv needs a row; rows at α ≠ 0 must be samples."""
    rows = _Table("(alpha_deg, mach)")
    for src, row in _rows(path, ["alpha_deg", "mach", "CL", "Cm"]):
        rows.add((_num(row, "alpha_deg", src), _num(row, "mach", src)), (_num(row, "CL", src), _num(row, "Cm", src)), src)
    samples = set(keys)
    for key, src in rows.first.items():
        if key[0] != 0.0 and key not in samples:
            raise DatabaseError(f"{src}: field 'alpha_deg,mach': no sample {key} in steps.csv (rows at alpha_deg != 0 "
                                "are per-sample static values)", source=src, field="alpha_deg,mach")
    missing = [k for k in keys if k not in rows.values]
    if missing:
        raise fail(str(path), "CL,Cm", f"no static row for sample(s) alpha_deg, mach = {missing[:3]} (the per-sample "
                   "form needs one row per sample of steps.csv)")
    levels = sorted((k[1], *v) for k, v in rows.values.items() if k[0] == 0.0)
    if not levels:
        raise fail(str(path), "alpha_deg", "no row at alpha_deg = 0: the zero-alpha rows give C_L0(M), C_m0(M)")
    return levels, np.array([rows.values[k][0] for k in keys]), np.array([rows.values[k][1] for k in keys])


def _elevator_csv(path: Path) -> dict[str, np.ndarray]:
    """elevator.csv (``alpha_deg,delta_e_deg,mach,CL,Cm,CD``): static increments over δe = 0 on a full grid."""
    table = _Table("(alpha_deg, delta_e_deg, mach)")
    for src, row in _rows(path, ["alpha_deg", "delta_e_deg", "mach", "CL", "Cm", "CD"]):
        key = (_num(row, "alpha_deg", src), _num(row, "delta_e_deg", src), _num(row, "mach", src))
        table.add(key, tuple(_num(row, c, src) for c in ("CL", "Cm", "CD")), src)
    if not table.values:
        raise fail(str(path), "CL", "no rows")
    grids = [sorted({k[n] for k in table.values}) for n in range(3)]
    missing = [(a, d, m) for a in grids[0] for d in grids[1] for m in grids[2] if (a, d, m) not in table.values]
    if missing:
        raise fail(str(path), "CL,Cm,CD", f"table is not a full alpha x delta_e x mach grid; missing {missing[:3]}")
    cube = np.array([[[table.values[(a, d, m)] for m in grids[2]] for d in grids[1]] for a in grids[0]])
    return {"elevator_alpha": np.radians(grids[0]), "elevator_delta": np.radians(grids[1]), "elevator_mach": np.array(grids[2]),
            "elevator_CL": cube[..., 0], "elevator_Cm": cube[..., 1], "elevator_CD": cube[..., 2]}


def write_csv_folder(folder: str | Path, fields: Mapping[str, Any]) -> Path:
    """Write the fields of a validated database as the CSV folder that :func:`read_csv_folder` reads (hold-out
    set not included). Each file is written atomically."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    alpha, mach, s = fields["alpha"], fields["mach"], fields["s"]

    def text_writer(rows: Callable[[Any], None]) -> Callable[[Any], None]:
        def write(fh: Any) -> None:
            import io

            buf = io.StringIO(newline="")
            rows(csv.writer(buf))
            fh.write(buf.getvalue().encode())

        return write

    def steps(w: Any) -> None:
        w.writerow(["output", "input", "alpha_deg", "mach", "s", "value"])
        for i in range(alpha.size):
            a_deg = repr(math.degrees(alpha[i]))
            for o, inp in PAIRS:
                for sj, v in zip(s, fields["steps"][(o, inp)][i]):
                    w.writerow([o, inp, a_deg, repr(float(mach[i])), repr(float(sj)), repr(float(v))])
            for o, _ in LOCAL_PAIRS if fields.get("local_steps") is not None else ():
                for sj, v in zip(s, fields["local_steps"][(o, "alpha")][i]):
                    w.writerow([o, _LOCAL_INPUT, a_deg, repr(float(mach[i])), repr(float(sj)), repr(float(v))])

    def impulse(w: Any) -> None:
        w.writerow(["output", "input", "alpha_deg", "mach", "value"])
        for i in range(alpha.size):
            for o, inp in PAIRS:
                w.writerow([o, inp, repr(math.degrees(alpha[i])), repr(float(mach[i])), repr(float(fields["impulse"][(o, inp)][i]))])

    def static(w: Any) -> None:
        if fields.get("static_CL") is None:
            w.writerow(["mach", "CL0", "Cm0"])
            for row in zip(fields["static_mach"], fields["CL0"], fields["Cm0"]):
                w.writerow([repr(float(x)) for x in row])
            return
        # per-sample form: the zero-alpha rows carry C_0(M) (a sample at alpha = 0 on a Mach level is that row)
        w.writerow(["alpha_deg", "mach", "CL", "Cm"])
        at_zero = {float(mach[i]) for i in range(alpha.size) if alpha[i] == 0.0}
        for row in zip(fields["static_mach"], fields["CL0"], fields["Cm0"]):
            if float(row[0]) not in at_zero:
                w.writerow(["0.0", *(repr(float(x)) for x in row)])
        for i in range(alpha.size):
            w.writerow([repr(math.degrees(alpha[i])), repr(float(mach[i])), repr(float(fields["static_CL"][i])),
                        repr(float(fields["static_Cm"][i]))])

    def elevator(w: Any) -> None:
        w.writerow(["alpha_deg", "delta_e_deg", "mach", "CL", "Cm", "CD"])
        for ia, a in enumerate(fields["elevator_alpha"]):
            for idl, d in enumerate(fields["elevator_delta"]):
                for im, mm in enumerate(fields["elevator_mach"]):
                    w.writerow([repr(math.degrees(a)), repr(math.degrees(d)), repr(float(mm)),
                                *(repr(float(fields[f"elevator_{c}"][ia, idl, im])) for c in ("CL", "Cm", "CD"))])

    def drag(w: Any) -> None:
        w.writerow(["alpha_deg", "mach", "CD"])
        for ia, a in enumerate(fields["drag_alpha"]):
            for im, mm in enumerate(fields["drag_mach"]):
                w.writerow([repr(math.degrees(a)), repr(float(mm)), repr(float(fields["CD"][ia, im]))])

    files: list[tuple[str, Callable[[Any], None]]] = [("steps.csv", steps), ("impulse.csv", impulse),
                                                      ("static.csv", static), ("drag.csv", drag)]
    if fields.get("elevator_CL") is not None:
        files.append(("elevator.csv", elevator))
    elif (folder / "elevator.csv").is_file():
        (folder / "elevator.csv").unlink()  # a stale table would be read back as this database's
    for name, rows in files:
        atomic_write(folder / name, text_writer(rows))
    ref = {"name": fields["name"], **dict(fields["reference"]), "provenance": dict(fields["provenance"])}
    atomic_write(folder / "reference.json", lambda fh: fh.write(json.dumps(ref, indent=2).encode()))
    return folder
