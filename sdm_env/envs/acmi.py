"""Tacview export: flown episodes as ACMI 2.2 text flight recordings.

Format: Tacview's "Technical Reference – ACMI flight recordings 2.2" (https://www.tacview.net/documentation/acmi/).
A file is UTF-8 text: the two header lines ``FileType=text/acmi/tacview`` and ``FileVersion=2.2``; global
properties on object ``0`` (``ReferenceTime`` in ISO 8601 UTC, ``ReferenceLongitude``/``ReferenceLatitude`` [deg]
to which every object's longitude and latitude are relative, ``Title``, ``DataSource``...); then time frames
``#<seconds after ReferenceTime>``, each followed by object lines ``<hex id>,T=<lon>|<lat>|<alt>|<roll>|<pitch>|<yaw>``
(degrees, altitude [m] above mean sea level, yaw = heading clockwise from true north) and further properties
(``Type=Air+FixedWing``, ``Name=...``, ``AOA`` [deg], ``Mach``, ``TAS`` [m/s]). Commas inside text values are
escaped with a backslash.

Geography: the longitudinal model flies in a vertical plane. The plane's ground track is the great circle
leaving the reference origin (``longitude_deg``, ``latitude_deg``; default 0° N 0° E, over the open Gulf of Guinea,
so that the model's altitude is also the height above the surface) along the fixed initial course ``heading_deg``
(default 090°, due east). Downrange distance x [m] is the arc length along it on a sphere of the mean Earth
radius 6,371,008.8 m (IUGG); the destination-point formulas on the sphere (e.g. Snyder, *Map Projections: A Working
Manual*, USGS PP 1395, Eqs. 5-5 and 5-6) give latitude, longitude and the local course (the yaw written).
Roll is zero (wings level); pitch is the pitch attitude θ.

:func:`write_acmi` writes any recorded episode; :class:`ACMIRecorder` records the episodes of an environment.
"""

from __future__ import annotations

import datetime as _dt
import math
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from sdm_env._cachedir import atomic_write

__all__ = ["EARTH_RADIUS", "ACMIRecorder", "ground_track", "write_acmi"]

EARTH_RADIUS = 6_371_008.8  # [m] IUGG mean Earth radius R1
DEFAULT_REFERENCE_TIME = "2000-01-01T12:00:00Z"
_OBJECT_ID = 0x101  # any non-zero 64-bit hex id; ids below 0x100 are easy to confuse with the global object 0


def ground_track(x_downrange, longitude_deg: float = 0.0, latitude_deg: float = 0.0, heading_deg: float = 90.0):
    """Longitude, latitude [deg] and local course [deg, clockwise from north] of the points ``x_downrange`` [m]
    along the great circle leaving (``longitude_deg``, ``latitude_deg``) on the initial course ``heading_deg``."""
    x = np.asarray(x_downrange, dtype=float)
    phi1, lam1, psi = math.radians(latitude_deg), math.radians(longitude_deg), math.radians(heading_deg)
    d = x / EARTH_RADIUS  # angular distance
    sin_phi2 = math.sin(phi1) * np.cos(d) + math.cos(phi1) * np.sin(d) * math.cos(psi)
    phi2 = np.arcsin(np.clip(sin_phi2, -1.0, 1.0))
    lam2 = lam1 + np.arctan2(math.sin(psi) * np.sin(d) * math.cos(phi1), np.cos(d) - math.sin(phi1) * sin_phi2)
    # azimuth of the great circle at angular distance d (signed) from the origin
    course = np.arctan2(math.sin(psi) * math.cos(phi1),
                        math.cos(phi1) * math.cos(psi) * np.cos(d) - math.sin(phi1) * np.sin(d))
    lon = (np.degrees(lam2) + 180.0) % 360.0 - 180.0
    return lon, np.degrees(phi2), np.degrees(course) % 360.0


def _text(value: Any) -> str:
    s = str(value)
    if "\n" in s or "\r" in s:
        raise ValueError(f"ACMI text property must be one line, got {s!r}")
    return s.replace("\\", "\\\\").replace(",", "\\,")


def _num(v: float, digits: int) -> str:
    s = f"{v:.{digits}f}"
    if "." in s:
        s = s.rstrip("0").rstrip(".")
    return "0" if s in ("-0", "") else s


def _reference_time(value) -> str:
    if value is None:
        return DEFAULT_REFERENCE_TIME
    if isinstance(value, _dt.datetime):
        if value.tzinfo is None:
            raise ValueError("reference_time must be timezone-aware (UTC)")
        return value.astimezone(_dt.timezone.utc).strftime("%Y-%m-%dT%H:%M:%S") + "Z"
    s = str(value)
    try:
        _dt.datetime.strptime(s.replace(".", "").rstrip("Z")[:19], "%Y-%m-%dT%H:%M:%S")
    except ValueError:
        raise ValueError(f"reference_time must be ISO 8601 UTC like {DEFAULT_REFERENCE_TIME!r}, got {s!r}") from None
    if not s.endswith("Z"):
        raise ValueError(f"reference_time must be UTC and end in 'Z', got {s!r}")
    return s


def write_acmi(path, times, x_downrange, altitude, pitch, *, alpha=None, mach=None, airspeed=None,
               name: str = "F-16", longitude_deg: float = 0.0, latitude_deg: float = 0.0,
               heading_deg: float = 90.0, reference_time=None, title: str = "sdm-env episode",
               color: str = "Blue", comments: str | None = None) -> Path:
    """Write one flown episode as an ACMI 2.2 text file and return its path (see the module docstring).

    Args:
        path: output file (``.acmi`` by convention); its folder must exist.
        times: (n,) time [s] after ``reference_time``, non-decreasing.
        x_downrange: (n,) downrange distance [m] along the ground track.
        altitude: (n,) altitude [m] (above mean sea level).
        pitch: (n,) pitch attitude θ [rad].
        alpha: optional (n,) angle of attack [rad] (written as ``AOA`` [deg]).
        mach, airspeed: optional (n,) Mach number and true airspeed [m/s] (``Mach``, ``TAS``).
        name: the aircraft's ``Name``; longitude_deg, latitude_deg, heading_deg: reference origin and course.
        reference_time: ``datetime`` (aware) or ISO 8601 UTC string (default 2000-01-01T12:00:00Z).
        title, color, comments: ``Title``, ``Color`` and ``Comments`` properties.
    """
    t = np.asarray(times, dtype=float)
    if t.ndim != 1 or t.size == 0:
        raise ValueError(f"times must be a non-empty 1-D array, got shape {t.shape}")
    cols = {"times": t}
    for key, val in (("x_downrange", x_downrange), ("altitude", altitude), ("pitch", pitch), ("alpha", alpha),
                     ("mach", mach), ("airspeed", airspeed)):
        if val is None:
            continue
        a = np.asarray(val, dtype=float)
        if a.shape != t.shape:
            raise ValueError(f"{key} must have the shape of times {t.shape}, got {a.shape}")
        cols[key] = a
    for key, a in cols.items():
        if not np.all(np.isfinite(a)):
            raise ValueError(f"{key} contains NaN or infinite values")
    if np.any(np.diff(t) < 0):
        raise ValueError("times must be non-decreasing")
    if not (-180.0 <= longitude_deg <= 180.0 and -90.0 < latitude_deg < 90.0):
        raise ValueError(f"reference origin must satisfy -180 <= longitude_deg <= 180 and -90 < latitude_deg < 90, "
                         f"got ({longitude_deg}, {latitude_deg})")
    if not math.isfinite(heading_deg):
        raise ValueError(f"heading_deg must be finite, got {heading_deg}")
    path = Path(path)
    if not path.parent.is_dir():
        raise ValueError(f"ACMI output folder {str(path.parent)!r} does not exist")
    lon, lat, course = ground_track(cols["x_downrange"], longitude_deg, latitude_deg, heading_deg)
    dlon = (lon - longitude_deg + 180.0) % 360.0 - 180.0
    dlat = lat - latitude_deg
    pitch_deg = np.degrees(cols["pitch"])
    pitch_deg = (pitch_deg + 180.0) % 360.0 - 180.0
    if np.any(np.abs(pitch_deg) > 90.0):
        # ACMI pitch is in [-90, 90]: a looping attitude is the same orientation with roll and yaw turned by 180
        raise ValueError("pitch beyond +-90 deg (inverted flight) is not supported by this exporter")
    lines = [
        "FileType=text/acmi/tacview",
        "FileVersion=2.2",
        f"0,ReferenceTime={_reference_time(reference_time)}",
        f"0,ReferenceLongitude={_num(longitude_deg, 7)},ReferenceLatitude={_num(latitude_deg, 7)}",
        f"0,Title={_text(title)},DataSource={_text(_source())}"
        + (f",Comments={_text(comments)}" if comments else ""),
    ]
    oid = f"{_OBJECT_ID:x}"
    for i in range(t.size):
        lines.append(f"#{_num(t[i], 4)}")
        pose = (_num(dlon[i], 7), _num(dlat[i], 7), _num(cols["altitude"][i], 2), "0", _num(pitch_deg[i], 3),
                _num(course[i], 3))
        props = [f"{oid},T={'|'.join(pose)}"]
        if i == 0:
            props += [f"Type=Air+FixedWing,Name={_text(name)},Color={_text(color)}"]
        if "alpha" in cols:
            props.append(f"AOA={_num(math.degrees(cols['alpha'][i]), 3)}")
        if "mach" in cols:
            props.append(f"Mach={_num(cols['mach'][i], 4)}")
        if "airspeed" in cols:
            props.append(f"TAS={_num(cols['airspeed'][i], 2)}")
        lines.append(",".join(props))
    text = ("\n".join(lines) + "\n").encode("utf-8")
    atomic_write(path, lambda f: f.write(text))
    return path


def _source() -> str:
    from sdm_env._version import __version__

    return f"sdm-env {__version__}"


class ACMIRecorder(gym.Wrapper):
    """Record every episode of an SDM environment and write it as an ACMI file when it ends.

    Episode ``n`` (from 0) goes to ``folder / f"{prefix}-{n:04d}.acmi"``; :attr:`paths` lists the files
    written. The record is taken from the environment's public state after ``reset`` and after every ``step``
    (``env.unwrapped.flight_data()``: time, downrange x, altitude, pitch attitude, α, Mach, airspeed).
    An episode still running at :meth:`close` is written then. Keyword arguments go to :func:`write_acmi`
    (reference origin, heading, name...).
    """

    def __init__(self, env: gym.Env, folder, prefix: str = "episode", **acmi_options: Any):
        super().__init__(env)
        self.folder = Path(folder)
        if not self.folder.is_dir():
            raise ValueError(f"ACMIRecorder folder {str(self.folder)!r} does not exist")
        from sdm_env.envs.tracking import TrackingEnv

        if not isinstance(env.unwrapped, TrackingEnv):
            raise TypeError(f"ACMIRecorder needs an SDM tracking environment, got {type(env.unwrapped).__name__}")
        self._sdm: TrackingEnv = env.unwrapped
        self.prefix = str(prefix)
        self.acmi_options = acmi_options
        self.paths: list[Path] = []
        self._episode = 0
        self._rows: list[dict] | None = None

    def _record(self) -> None:
        if self._rows is not None:
            self._rows.append(self._sdm.flight_data())

    def reset(self, **kwargs):
        if self._rows is not None and len(self._rows) > 1:
            self._write()
        obs, info = self.env.reset(**kwargs)
        self._rows = []
        self._record()
        return obs, info

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        if self._rows is not None:
            self._record()
            if terminated or truncated:
                self._write()
        return obs, reward, terminated, truncated, info

    def _write(self) -> None:
        rows = self._rows or []
        col = {k: np.array([r[k] for r in rows], dtype=float) for k in ("t", "x", "h", "theta", "alpha", "mach",
                                                                          "airspeed")}
        path = self.folder / f"{self.prefix}-{self._episode:04d}.acmi"
        write_acmi(path, col["t"], col["x"], col["h"], col["theta"], alpha=col["alpha"], mach=col["mach"],
                   airspeed=col["airspeed"], **self.acmi_options)
        self.paths.append(path)
        self._episode += 1
        self._rows = None

    def close(self):
        if self._rows is not None and len(self._rows) > 1:
            self._write()
        super().close()
