"""Lifting-surface geometry of the full-order model: planforms, configurations and vortex lattices.

Frame and units
---------------
Body frame with x aft (downstream), y to starboard, z up; metres; origin at the leading edge of the
reference wing's root chord (the trapezoid extended to the centreline). Only the starboard half is
panelled: the port half is its mirror image (symmetric flow, image panels in the solver).

Configurations
--------------
``wing``   the F-16 / SDM reference wing alone (for validation against PanelAero and PteraSoftware).
``sdm``    strake + wing (one surface with a cranked leading edge) + all-moving horizontal tail.
``rectangular(AR)``, ``delta(AR)`` and ``elliptic(AR)`` planforms for tests.

Geometric choices for ``sdm`` (full F-16 scale) and why
-------------------------------------------------------
Reference wing (REFERENCES §2-3, derived exactly from S = 27.87 m², b = 9.144 m, c̄ = 3.4503 m,
Λ_LE = 40°, straight trailing edge): AR = 3, taper λ = 0.2275, c_root = 1.4393 c̄ = 4.966 m,
c_tip = 0.3274 c̄ = 1.1296 m, semispan 1.3251 c̄ = 4.572 m, MAC leading edge 0.4393 c̄ = 1.516 m behind the
root leading edge. The moment reference is 0.35 c̄ aft of the MAC leading edge (x_ref = 2.724 m), the
F-16's reference centre of gravity and the paper's moment reference.

Strake: a sharp leading-edge extension with Λ = 76° (F-16). Its outer end meets the wing leading edge at
y_s = 1.10 m (0.24 of the semispan), which is about where the F-16's 40° leading edge emerges from the
strake/fuselage blend (fuselage half-width ≈ 0.8 m plus the blend). With both sweeps fixed this sets the
apex 3.49 m (1.01 c̄) ahead of the reference-wing root leading edge, i.e. near the aft end of the canopy as on
the F-16, and an exposed strake area (both sides) of 3.84 m² = 13.8 % of S. The strake and the wing form one
lifting surface with a kinked leading edge (no junction gap); the fuselage is not modelled, so the lifting
surface is carried to the centreline as in the reference-wing definition.

Horizontal tail (all-moving): area 5.92 m² and tail arm 5.02 m from JSBSim's F-16 model (REFERENCES §3),
which fix the tail volume coefficient V_H = S_t l_t / (S c̄) = 0.309 that governs the tail's share of C_mα
and C_mq. Planform from the F-16 stabilator: leading-edge sweep 40° (as the wing), taper 0.3 and aspect
ratio 3.0 (the F-16 stabilator's exposed panels have an aspect ratio of roughly 2.5-3); like the reference
wing it is carried to the centreline, giving span 4.214 m, root chord 2.161 m, tip chord 0.648 m and MAC
1.540 m. The tail arm is measured from x_ref to the quarter chord of the tail MAC, which puts the tail root
leading edge at x = 6.633 m (1.67 m behind the wing root trailing edge). The tail plane lies 0.1 c̄ (0.345 m)
below the wing plane: the F-16 stabilator pivots close to, slightly below, the wing-root chord plane, and
the offset keeps the wing's planar wake sheet off the tail's collocation points (a coplanar tail would put
wake vortex lines through its control points). The tail's hinge line is at the quarter chord of its MAC; the
tail leading edge is treated as round (full leading-edge suction, no vortex lift), the strake and wing edges
as sharp (Polhamus vortex lift).

Lattice
-------
Each panel holds one vortex ring whose leading segment lies on the panel's quarter-chord line; the ring's
trailing segment is on the next panel's quarter-chord line, or a quarter of the last panel's chord behind
the trailing edge. Collocation points are at the panel's three-quarter chord, mid span. Chordwise spacing
is uniform (``"uniform"``, the default of ``wing`` and ``sdm``: the unsteady solver's wake rows then have
the length of the trailing-edge panels, see :mod:`sdm_env.fom.solver`) or cosine (``"cosine"``: panels
cluster at the leading and trailing edges; fine for steady runs); spanwise spacing is uniform or ``"sine"``
(clustered at the tip). The lattice ends a quarter of its tip panel inboard of each tip (Hough 1973).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

__all__ = [
    "F16",
    "Configuration",
    "GeometryError",
    "Lattice",
    "Reference",
    "Surface",
    "build_lattice",
    "configuration",
    "delta",
    "elliptic",
    "rectangular",
    "reference_wing",
    "sdm",
    "trapezoid",
]


class GeometryError(ValueError):
    """Raised for degenerate or inconsistent geometry (non-positive span or chord, zero panels...)."""


# ---------------------------------------------------------------------------------------------------------
# F-16 / SDM data (REFERENCES §2-3)
# ---------------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class _F16Data:
    S: float = 27.87  # wing reference area [m²]
    b: float = 9.144  # span [m]
    cbar: float = 3.4503  # mean aerodynamic chord [m]
    sweep_le_deg: float = 40.0  # wing leading-edge sweep [deg]
    x_ref_frac: float = 0.35  # moment reference, fraction of c̄ aft of the MAC leading edge
    strake_sweep_deg: float = 76.0  # strake leading-edge sweep [deg]
    strake_span: float = 1.10  # y where the strake meets the wing leading edge [m]
    tail_area: float = 5.92  # horizontal tail area (JSBSim F-16) [m²]
    tail_arm: float = 5.02  # x_ref to tail MAC quarter chord (JSBSim F-16) [m]
    tail_aspect_ratio: float = 3.0
    tail_taper: float = 0.3
    tail_sweep_le_deg: float = 40.0
    tail_z_frac: float = -0.1  # tail plane height, fraction of c̄ (negative: below the wing plane)


F16 = _F16Data()


# ---------------------------------------------------------------------------------------------------------
# Data classes
# ---------------------------------------------------------------------------------------------------------
_CHORD_SPACINGS = ("cosine", "uniform")
_SPAN_SPACINGS = ("uniform", "sine")


@dataclass(frozen=True)
class Surface:
    """One planar lifting surface (starboard half), piecewise-linear in span between breakpoints.

    Attributes:
        name: label (``"wing"``, ``"tail"``...).
        y: spanwise breakpoints [m], strictly increasing, ``y[0] >= 0`` (``y[0] == 0``: root on the
            symmetry plane).
        x_le: leading-edge x at the breakpoints [m].
        chord: chord at the breakpoints [m]; ≥ 0 everywhere, > 0 at the root (a pointed tip is allowed).
        z: height of the surface plane [m].
        n_chord, n_span: panel counts (chordwise, spanwise over the half span).
        sharp_le: sharp leading edge: its leading-edge suction becomes vortex lift (Polhamus).
        movable: all-moving surface deflected by the elevator input δe.
        hinge_x: x of the hinge line of a movable surface [m].
    """

    name: str
    y: tuple[float, ...]
    x_le: tuple[float, ...]
    chord: tuple[float, ...]
    z: float = 0.0
    n_chord: int = 8
    n_span: int = 12
    sharp_le: bool = False
    movable: bool = False
    hinge_x: float | None = None

    def __post_init__(self) -> None:
        y = tuple(float(v) for v in self.y)
        x_le = tuple(float(v) for v in self.x_le)
        chord = tuple(float(v) for v in self.chord)
        object.__setattr__(self, "y", y)
        object.__setattr__(self, "x_le", x_le)
        object.__setattr__(self, "chord", chord)
        if not (len(y) == len(x_le) == len(chord)) or len(y) < 2:
            raise GeometryError(f"surface {self.name!r}: y, x_le and chord need the same length >= 2")
        if not all(np.isfinite(v) for v in y + x_le + chord + (float(self.z),)):
            raise GeometryError(f"surface {self.name!r}: non-finite geometry")
        if y[0] < 0.0:
            raise GeometryError(f"surface {self.name!r}: root y must be >= 0 (starboard half), got {y[0]}")
        if any(b <= a for a, b in zip(y[:-1], y[1:])):
            raise GeometryError(f"surface {self.name!r}: span must be positive (y strictly increasing), got {y}")
        if any(c < 0.0 for c in chord) or chord[0] <= 0.0:
            raise GeometryError(f"surface {self.name!r}: chords must be >= 0 with a positive root chord, got {chord}")
        if any(c <= 0.0 for c in chord[:-1]):
            raise GeometryError(f"surface {self.name!r}: only the tip chord may be zero, got {chord}")
        if int(self.n_chord) < 1 or int(self.n_span) < 1 or self.n_chord != int(self.n_chord) or self.n_span != int(self.n_span):
            raise GeometryError(f"surface {self.name!r}: panel counts must be positive integers, got {self.n_chord}x{self.n_span}")
        if self.n_span < len(y) - 1:
            raise GeometryError(f"surface {self.name!r}: need at least one spanwise panel per planform segment ({len(y) - 1})")
        if self.movable and self.hinge_x is None:
            raise GeometryError(f"surface {self.name!r}: a movable surface needs hinge_x")

    # -- planform helpers -------------------------------------------------------------------------------
    def chord_at(self, yq):
        """Chord [m] at span stations ``yq`` [m] (linear between breakpoints)."""
        return np.interp(yq, self.y, self.chord)

    def x_le_at(self, yq):
        """Leading-edge x [m] at span stations ``yq`` [m]."""
        return np.interp(yq, self.y, self.x_le)

    @property
    def area(self) -> float:
        """Planform area of the starboard half [m²]."""
        y, c = np.asarray(self.y), np.asarray(self.chord)
        return float(np.sum(0.5 * (c[1:] + c[:-1]) * np.diff(y)))

    def mac(self) -> tuple[float, float, float]:
        """Mean aerodynamic chord of the half surface: (MAC [m], x of its leading edge [m], y [m])."""
        yy = np.linspace(self.y[0], self.y[-1], 4001)
        c = self.chord_at(yy)
        a = np.trapezoid(c, yy)
        mac = np.trapezoid(c * c, yy) / a
        x = np.trapezoid(self.x_le_at(yy) * c, yy) / a
        ym = np.trapezoid(yy * c, yy) / a
        return float(mac), float(x), float(ym)


@dataclass(frozen=True)
class Reference:
    """Reference quantities for coefficients.

    Attributes:
        S: reference area (both sides) [m²].
        cbar: reference (mean aerodynamic) chord [m].
        b: span [m].
        x_mac_le: x of the MAC leading edge [m].
        x_ref_frac: moment reference point, fraction of c̄ aft of the MAC leading edge.
        z_ref: height of the moment reference [m].
    """

    S: float
    cbar: float
    b: float
    x_mac_le: float
    x_ref_frac: float = 0.35
    z_ref: float = 0.0

    def __post_init__(self) -> None:
        if not (self.S > 0 and self.cbar > 0 and self.b > 0):
            raise GeometryError(f"reference S, cbar and b must be positive, got {self.S}, {self.cbar}, {self.b}")

    @property
    def x_ref(self) -> float:
        """Moment reference x [m]."""
        return self.x_mac_le + self.x_ref_frac * self.cbar

    def as_dict(self) -> dict:
        return {"S": self.S, "cbar": self.cbar, "b": self.b, "x_ref": self.x_ref_frac, "dimension": "3d"}


@dataclass(frozen=True)
class Configuration:
    """A set of lifting surfaces with its reference quantities."""

    name: str
    surfaces: tuple[Surface, ...]
    reference: Reference
    chord_spacing: str = "cosine"
    span_spacing: str = "uniform"
    tip_inset: float = 0.25  # lattice tip inboard of the true tip, fraction of the tip panel width (Hough 1973)

    def __post_init__(self) -> None:
        if not (isinstance(self.tip_inset, (int, float)) and 0.0 <= self.tip_inset < 1.0):
            raise GeometryError(f"tip_inset must be in [0, 1), got {self.tip_inset!r}")
        if not self.surfaces:
            raise GeometryError("a configuration needs at least one surface")
        if self.chord_spacing not in _CHORD_SPACINGS:
            raise GeometryError(f"chord_spacing must be one of {_CHORD_SPACINGS}, got {self.chord_spacing!r}")
        if self.span_spacing not in _SPAN_SPACINGS:
            raise GeometryError(f"span_spacing must be one of {_SPAN_SPACINGS}, got {self.span_spacing!r}")
        names = [s.name for s in self.surfaces]
        if len(set(names)) != len(names):
            raise GeometryError(f"surface names must be unique, got {names}")

    @property
    def n_panels(self) -> int:
        return sum(s.n_chord * s.n_span for s in self.surfaces)

    def with_panels(self, n_chord: int | None = None, n_span: int | None = None, **kw) -> Configuration:
        """Copy with the first (main) surface re-panelled to ``n_chord`` x ``n_span``; the other surfaces
        keep their panel counts in the same proportion to the main surface's (rounded, at least 2)."""
        main = self.surfaces[0]
        nc = main.n_chord if n_chord is None else n_chord
        ns = main.n_span if n_span is None else n_span
        for v, nm in ((nc, "n_chord"), (ns, "n_span")):
            if int(v) != v or v < 1:
                raise GeometryError(f"{nm} must be a positive integer, got {v}")
        rc, rs = nc / main.n_chord, ns / main.n_span
        surfs = [replace(main, n_chord=int(nc), n_span=int(ns))]
        for s in self.surfaces[1:]:
            surfs.append(replace(s, n_chord=max(2, int(round(s.n_chord * rc))),
                                 n_span=max(2, len(s.y) - 1, int(round(s.n_span * rs)))))
        return replace(self, surfaces=tuple(surfs), **kw)


# ---------------------------------------------------------------------------------------------------------
# Builders
# ---------------------------------------------------------------------------------------------------------
def trapezoid(name: str, span: float, root_chord: float, tip_chord: float, sweep_le_deg: float = 0.0,
              x_root_le: float = 0.0, z: float = 0.0, n_chord: int = 8, n_span: int = 12,
              sharp_le: bool = False, movable: bool = False, hinge_x: float | None = None) -> Surface:
    """A trapezoidal half surface from the centreline: ``span`` is the full span (both sides) [m]."""
    if not span > 0:
        raise GeometryError(f"span must be positive, got {span}")
    half = 0.5 * span
    return Surface(name, (0.0, half), (x_root_le, x_root_le + half * math.tan(math.radians(sweep_le_deg))),
                   (root_chord, tip_chord), z=z, n_chord=n_chord, n_span=n_span, sharp_le=sharp_le,
                   movable=movable, hinge_x=hinge_x)


def _reference_from(surface: Surface, x_ref_frac: float) -> Reference:
    mac, x_mac, _ = surface.mac()
    area = 2.0 * surface.area
    return Reference(S=area, cbar=mac, b=2.0 * surface.y[-1], x_mac_le=x_mac, x_ref_frac=x_ref_frac)


def _wing_surface(n_chord: int, n_span: int) -> Surface:
    b, S = F16.b, F16.S
    c_root = 2.0 * S / (b * (1.0 + _F16_TAPER))
    c_tip = _F16_TAPER * c_root
    return trapezoid("wing", b, c_root, c_tip, F16.sweep_le_deg, n_chord=n_chord, n_span=n_span, sharp_le=True)


def _f16_taper() -> float:
    # Straight trailing edge: c_root - c_tip = (b/2) tan Λ_LE with c_root + c_tip = 2 S / b.
    b, S = F16.b, F16.S
    d = 0.5 * b * math.tan(math.radians(F16.sweep_le_deg))
    s = 2.0 * S / b
    return (s - d) / (s + d)


_F16_TAPER = _f16_taper()  # 0.2275


def _f16_reference() -> Reference:
    b, lam = F16.b, _F16_TAPER
    y_mac = b / 6.0 * (1.0 + 2.0 * lam) / (1.0 + lam)
    x_mac_le = y_mac * math.tan(math.radians(F16.sweep_le_deg))
    return Reference(S=F16.S, cbar=F16.cbar, b=b, x_mac_le=x_mac_le, x_ref_frac=F16.x_ref_frac)


def reference_wing(n_chord: int = 12, n_span: int = 24, chord_spacing: str = "uniform",
                   span_spacing: str = "uniform") -> Configuration:
    """The F-16 / SDM reference wing alone (trapezoid to the centreline, sharp leading edge)."""
    return Configuration("wing", (_wing_surface(n_chord, n_span),), _f16_reference(), chord_spacing, span_spacing)


def sdm(n_chord: int = 12, n_span: int = 24, chord_spacing: str = "uniform",
        span_spacing: str = "uniform") -> Configuration:
    """Strake + wing + all-moving horizontal tail at full F-16 scale (choices: module docstring).

    ``n_chord``/``n_span`` are the strake-wing surface's counts; the tail gets half of them (at least 2), so
    that the default 12 x 24 grid and its companions 8 x 16, 16 x 32 and 24 x 48 are exactly similar surface by
    surface (the Richardson extrapolation of the nonlinear increment, ``FOMSettings.increment_refine``, needs
    that; the former 0.6 share rounded the tail to 5 x 9, 7 x 14 and 14 x 28 panels).
    """
    ref = _f16_reference()
    b, S = F16.b, F16.S
    c_root = 2.0 * S / (b * (1.0 + _F16_TAPER))
    c_tip = _F16_TAPER * c_root
    t40 = math.tan(math.radians(F16.sweep_le_deg))
    t76 = math.tan(math.radians(F16.strake_sweep_deg))
    ys = F16.strake_span
    ls = ys * (t76 - t40)  # apex ahead of the root leading edge [m]
    half = 0.5 * b
    # one surface: apex -> strake/wing junction (76°) -> tip (40°); straight trailing edge at x = c_root
    wing = Surface("wing", (0.0, ys, half), (-ls, ys * t40, half * t40),
                   (c_root + ls, c_root - ys * t40, c_tip), z=0.0, n_chord=n_chord, n_span=n_span,
                   sharp_le=True)
    # tail
    st, lam_t, ar_t = F16.tail_area, F16.tail_taper, F16.tail_aspect_ratio
    bt = math.sqrt(ar_t * st)
    crt = 2.0 * st / (bt * (1.0 + lam_t))
    mac_t = 2.0 / 3.0 * crt * (1.0 + lam_t + lam_t**2) / (1.0 + lam_t)
    y_mac_t = bt / 6.0 * (1.0 + 2.0 * lam_t) / (1.0 + lam_t)
    x_mac_le_rel = y_mac_t * math.tan(math.radians(F16.tail_sweep_le_deg))
    x_qc = ref.x_ref + F16.tail_arm
    x_root_le = x_qc - 0.25 * mac_t - x_mac_le_rel
    tail = trapezoid("tail", bt, crt, lam_t * crt, F16.tail_sweep_le_deg, x_root_le=x_root_le,
                     z=F16.tail_z_frac * F16.cbar, n_chord=max(2, int(round(0.5 * n_chord))),
                     n_span=max(2, int(round(0.5 * n_span))), sharp_le=False, movable=True, hinge_x=x_qc)
    return Configuration("sdm", (wing, tail), ref, chord_spacing, span_spacing)


def rectangular(aspect_ratio: float, chord: float = 1.0, n_chord: int = 8, n_span: int = 16,
                chord_spacing: str = "cosine", span_spacing: str = "uniform", x_ref_frac: float = 0.25,
                sharp_le: bool = False) -> Configuration:
    """Rectangular flat wing of aspect ratio ``aspect_ratio`` (moment reference at its quarter chord)."""
    if not aspect_ratio > 0 or not chord > 0:
        raise GeometryError(f"aspect ratio and chord must be positive, got {aspect_ratio}, {chord}")
    s = trapezoid("wing", aspect_ratio * chord, chord, chord, 0.0, n_chord=n_chord, n_span=n_span, sharp_le=sharp_le)
    return Configuration(f"rectangular-AR{aspect_ratio:g}", (s,), _reference_from(s, x_ref_frac), chord_spacing, span_spacing)


def delta(aspect_ratio: float, root_chord: float = 1.0, n_chord: int = 12, n_span: int = 16,
          chord_spacing: str = "cosine", span_spacing: str = "uniform", x_ref_frac: float = 0.25,
          sharp_le: bool = True) -> Configuration:
    """Flat delta wing (pointed tip, straight trailing edge) with sharp leading edges."""
    if not aspect_ratio > 0 or not root_chord > 0:
        raise GeometryError(f"aspect ratio and root chord must be positive, got {aspect_ratio}, {root_chord}")
    b = 0.5 * aspect_ratio * root_chord
    s = Surface("wing", (0.0, 0.5 * b), (0.0, root_chord), (root_chord, 0.0), n_chord=n_chord, n_span=n_span,
                sharp_le=sharp_le)
    return Configuration(f"delta-AR{aspect_ratio:g}", (s,), _reference_from(s, x_ref_frac), chord_spacing, span_spacing)


def elliptic(aspect_ratio: float, root_chord: float = 1.0, n_chord: int = 12, n_span: int = 24,
             chord_spacing: str = "uniform", x_ref_frac: float = 0.25) -> Configuration:
    """Flat elliptic wing of aspect ratio ``aspect_ratio`` with a straight (unswept) quarter-chord line.

    The outline c(y) = c0 sqrt(1 - (y/s)²) is sampled at the cosine stations y_j = s sin(π j / 2n),
    j = 0..n (``n = n_span``), which cluster at the tip where the chord falls to zero, and the lattice's
    spanwise panel edges are placed on those stations (the planform is piecewise linear between them, with a
    zero tip chord). The root chord is scaled so that b²/S of that outline is exactly ``aspect_ratio``
    (``root_chord`` sets the span). The quarter-panel tip inset of :class:`Configuration` applies.
    """
    if not (isinstance(aspect_ratio, (int, float)) and math.isfinite(aspect_ratio) and aspect_ratio > 0):
        raise GeometryError(f"aspect_ratio must be a positive number, got {aspect_ratio!r}")
    if not (isinstance(root_chord, (int, float)) and math.isfinite(root_chord) and root_chord > 0):
        raise GeometryError(f"root_chord must be a positive number, got {root_chord!r}")
    if int(n_span) != n_span or n_span < 2:
        raise GeometryError(f"n_span must be an integer >= 2 for an elliptic wing, got {n_span!r}")
    n = int(n_span)
    theta = 0.5 * np.pi * np.arange(n + 1) / n
    eta, shape = np.sin(theta), np.cos(theta)  # y/s and c/c0 at the stations
    shape[-1] = 0.0
    half_area_unit = float(np.sum(0.5 * (shape[1:] + shape[:-1]) * np.diff(eta)))  # (S/2) / (s c0)
    # b²/S = (2 s)² / (2 s c0 half_area_unit) = 2 s / (c0 half_area_unit)
    semispan = 0.5 * aspect_ratio * root_chord * half_area_unit
    y = semispan * eta
    c = root_chord * shape
    x_le = 0.25 * (root_chord - c)  # straight quarter-chord line
    s = Surface("wing", tuple(y), tuple(x_le), tuple(c), n_chord=n_chord, n_span=n)
    return Configuration(f"elliptic-AR{aspect_ratio:g}", (s,), _reference_from(s, x_ref_frac), chord_spacing,
                         "uniform")


def configuration(name: str, n_chord: int | None = None, n_span: int | None = None, **kw) -> Configuration:
    """Named configuration (``"wing"`` or ``"sdm"``), optionally re-panelled."""
    builders = {"wing": reference_wing, "sdm": sdm}
    if name not in builders:
        raise GeometryError(f"unknown configuration {name!r}; choose from {sorted(builders)}")
    args = {k: v for k, v in (("n_chord", n_chord), ("n_span", n_span)) if v is not None}
    for k, v in args.items():
        if int(v) != v or v < 1:
            raise GeometryError(f"{k} must be a positive integer, got {v}")
    return builders[name](**args, **kw)


# ---------------------------------------------------------------------------------------------------------
# Lattice
# ---------------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Lattice:
    """Vortex-ring lattice of a configuration, non-dimensional (lengths in units of c̄), physical x.

    Per surface ``k`` the ring grid ``ring_x[k]``, ``ring_y[k]`` has shape (n_chord + 1, n_span + 1);
    panel ``(i, j)`` of surface ``k`` has global index ``offset[k] + i * n_span + j``.

    Panel arrays (shape (n,)): ``colloc`` (n, 3), ``area`` (panel area), ``load_area``/``load_x``
    (area and x-centroid of the ring clipped at the trailing edge: where ∂Γ/∂t acts), ``seg_x``/``seg_ly``
    (midpoint x and y-extent of each ring's leading segment: where its net bound circulation acts),
    ``strip_chord`` (local chord of the panel's strip), ``surface`` (index), ``strip`` (global strip index),
    ``tail`` (1.0 on movable-surface panels), ``hinge_x``.
    """

    config: Configuration
    nc: tuple[int, ...]
    ns: tuple[int, ...]
    offset: tuple[int, ...]
    ring_x: tuple[np.ndarray, ...]
    ring_y: tuple[np.ndarray, ...]
    z: tuple[float, ...]
    colloc: np.ndarray
    area: np.ndarray
    load_area: np.ndarray
    load_x: np.ndarray
    seg_x: np.ndarray
    seg_ly: np.ndarray
    strip_chord: np.ndarray
    surface: np.ndarray
    strip: np.ndarray
    tail: np.ndarray
    hinge_x: np.ndarray
    panel_z: np.ndarray
    panel_x: np.ndarray
    x_ref: float
    z_ref: float
    S: float
    le_index: np.ndarray = field(default=None)  # panels of the leading-edge row
    le_point: np.ndarray = field(default=None)  # (n_le, 3) midpoints of their leading segments
    le_ly: np.ndarray = field(default=None)
    le_len: np.ndarray = field(default=None)  # physical segment length
    le_sharp: np.ndarray = field(default=None)
    te_index: np.ndarray = field(default=None)  # panels of the trailing-edge row (wake columns)
    n_strips: int = 0

    @property
    def n(self) -> int:
        return int(self.colloc.shape[0])


def _chord_fractions(n: int, spacing: str) -> np.ndarray:
    i = np.arange(n + 1)
    if spacing == "cosine":
        xi = 0.5 * (1.0 - np.cos(np.pi * i / n))
    else:
        xi = i / n
    xi[0], xi[-1] = 0.0, 1.0
    return xi


def span_stations(surface: Surface, spacing: str, tip_inset: float = 0.0) -> np.ndarray:
    """Spanwise panel edges [c̄] of ``surface``: ``spacing`` "uniform" or "sine" (clustered at the tip), interior
    edges snapped to the planform breakpoints, the last edge moved inboard by ``tip_inset`` of the tip panel
    (Hough 1973)."""
    y0, y1 = surface.y[0], surface.y[-1]
    n = surface.n_span
    eta = np.arange(n + 1) / n
    if spacing == "sine":
        eta = np.sin(0.5 * np.pi * eta)
    ys = y0 + (y1 - y0) * eta
    # snap the nearest interior station to each interior planform breakpoint
    used = {0, n}
    for yb in surface.y[1:-1]:
        cand = np.argsort(np.abs(ys - yb))
        for j in cand:
            if int(j) not in used:
                ys[j] = yb
                used.add(int(j))
                break
    ys = np.sort(ys)
    if np.any(np.diff(ys) <= 0.0):
        raise GeometryError(f"surface {surface.name!r}: too few spanwise panels ({n}) for its breakpoints")
    if tip_inset > 0.0:
        # Hough (1973): ending the lattice a quarter of a panel width inboard of the tip removes the first-order
        # spanwise error of the tip; the outermost planform segment is shrunk so that the lattice tip lies
        # tip_inset x (new tip panel width) inboard of the true tip (breakpoint stations stay in place)
        jb = int(np.argmin(np.abs(ys - (surface.y[-2] if len(surface.y) > 2 else y0))))
        seg = ys[jb:] - ys[jb]
        length = seg[-1]
        f = length / (length + tip_inset * (ys[-1] - ys[-2]))
        ys[jb:] = ys[jb] + f * seg
    return ys


def lattice_counts(config: Configuration) -> tuple:
    """Panel counts of ``config``'s lattice per surface: (chordwise count, spanwise counts per planform segment,
    after the stations are snapped to the breakpoints). Two lattices are exactly similar when one's counts are
    the other's times a common ratio."""
    out = []
    for s in config.surfaces:
        ys = span_stations(s, config.span_spacing, config.tip_inset)
        cuts = [0] + [int(np.argmin(np.abs(ys - yb))) for yb in s.y[1:-1]] + [ys.size - 1]
        out.append((int(s.n_chord), tuple(int(n) for n in np.diff(cuts))))
    return tuple(out)


def similar_companion(config: Configuration, ratio: float) -> Configuration | None:
    """``config`` with its main surface's panel counts divided by ``ratio`` (the other surfaces in proportion), when
    that lattice is exactly similar to ``config``'s (:func:`lattice_counts` scaled by ``ratio``); else ``None``."""
    main = config.surfaces[0]
    nc, ns = main.n_chord / ratio, main.n_span / ratio
    if abs(nc - round(nc)) > 1e-9 or abs(ns - round(ns)) > 1e-9 or round(nc) < 1 or round(ns) < 1:
        return None
    coarse = config.with_panels(int(round(nc)), int(round(ns)))
    fine_c, coarse_c = lattice_counts(config), lattice_counts(coarse)
    ok = all(abs(f[0] - ratio * c[0]) < 1e-9 and len(f[1]) == len(c[1])
             and all(abs(a - ratio * b) < 1e-9 for a, b in zip(f[1], c[1])) for f, c in zip(fine_c, coarse_c))
    return coarse if ok else None


def build_lattice(config: Configuration) -> Lattice:
    """Vortex-ring lattice of ``config`` in units of c̄ (see :class:`Lattice`)."""
    ref = config.reference
    cb = ref.cbar
    nc_l, ns_l, off_l, rx_l, ry_l, z_l = [], [], [], [], [], []
    cols, areas, larea, lx, sx, sly, sch, sid, strip, tail, hx, pz, pxc = ([] for _ in range(13))
    le_idx, le_pt, le_ly, le_len, le_sh, te_idx = ([] for _ in range(6))
    off = 0
    strip0 = 0
    for k, s in enumerate(config.surfaces):
        nc, ns = s.n_chord, s.n_span
        xi = _chord_fractions(nc, config.chord_spacing)
        ys = span_stations(s, config.span_spacing, config.tip_inset)
        xle = s.x_le_at(ys)
        ch = s.chord_at(ys)
        # panel corner grid (nc+1, ns+1)
        px = (xle[None, :] + xi[:, None] * ch[None, :]) / cb
        py = np.broadcast_to(ys[None, :] / cb, px.shape).copy()
        # ring grid: quarter-chord lines of each panel, last line 1/4 of the last panel behind the TE
        dxi = np.diff(xi)
        xi_r = np.concatenate([xi[:-1] + 0.25 * dxi, [1.0 + 0.25 * dxi[-1]]])
        rx = (xle[None, :] + xi_r[:, None] * ch[None, :]) / cb
        ry = py.copy()
        # collocation points: 3/4 of each panel at mid span
        ym = 0.5 * (ys[1:] + ys[:-1])
        xlem, chm = s.x_le_at(ym), s.chord_at(ym)
        xi_c = xi[:-1] + 0.75 * dxi
        cx = (xlem[None, :] + xi_c[:, None] * chm[None, :]) / cb
        cy = np.broadcast_to(ym[None, :] / cb, cx.shape)
        dy = np.diff(ys)[None, :] / cb
        # panel areas (trapezoids between the two edges)
        pch = np.diff(px, axis=0)  # chordwise length of panel edges (nc, ns+1)
        a = 0.5 * (pch[:, 1:] + pch[:, :-1]) * dy
        # ring clipped at the trailing edge: from its leading line to min(trailing line, TE)
        rx_clip = rx.copy()
        rx_clip[-1] = px[-1]
        rlen = np.diff(rx_clip, axis=0)  # (nc, ns+1)
        la = 0.5 * (rlen[:, 1:] + rlen[:, :-1]) * dy
        mid = 0.5 * (rx_clip[:-1] + rx_clip[1:])
        lcx = 0.5 * (mid[:, 1:] + mid[:, :-1])
        segx = 0.5 * (rx[:-1, 1:] + rx[:-1, :-1])
        n = nc * ns
        cols.append(np.stack([cx.ravel(), cy.ravel(), np.full(n, s.z / cb)], axis=1))
        areas.append(a.ravel())
        larea.append(la.ravel())
        lx.append(lcx.ravel())
        sx.append(segx.ravel())
        sly.append(np.broadcast_to(dy, (nc, ns)).ravel())
        sch.append(np.broadcast_to(chm[None, :] / cb, (nc, ns)).ravel())
        sid.append(np.full(n, k))
        strip.append(np.broadcast_to(strip0 + np.arange(ns)[None, :], (nc, ns)).ravel())
        tail.append(np.full(n, 1.0 if s.movable else 0.0))
        hx.append(np.full(n, (s.hinge_x / cb) if s.hinge_x is not None else 0.0))
        pz.append(np.full(n, s.z / cb))
        pxc.append(((xlem[None, :] + (xi[:-1] + 0.5 * dxi)[:, None] * chm[None, :]) / cb).ravel())
        # leading-edge row
        j = np.arange(ns)
        le_idx.append(off + j)
        le_pt.append(np.stack([segx[0], cy[0], np.full(ns, s.z / cb)], axis=1))
        le_ly.append(dy[0])
        lxs = rx[0, 1:] - rx[0, :-1]
        le_len.append(np.hypot(lxs, dy[0]))
        le_sh.append(np.full(ns, bool(s.sharp_le)))
        te_idx.append(off + (nc - 1) * ns + j)
        nc_l.append(nc), ns_l.append(ns), off_l.append(off), rx_l.append(rx), ry_l.append(ry), z_l.append(s.z / cb)
        off += n
        strip0 += ns
    cat = np.concatenate
    return Lattice(
        config=config, nc=tuple(nc_l), ns=tuple(ns_l), offset=tuple(off_l), ring_x=tuple(rx_l), ring_y=tuple(ry_l),
        z=tuple(z_l), colloc=cat(cols), area=cat(areas), load_area=cat(larea), load_x=cat(lx), seg_x=cat(sx),
        seg_ly=cat(sly), strip_chord=cat(sch), surface=cat(sid), strip=cat(strip), tail=cat(tail),
        hinge_x=cat(hx), panel_z=cat(pz), panel_x=cat(pxc), x_ref=ref.x_ref / cb, z_ref=ref.z_ref / cb, S=ref.S / cb**2,
        le_index=cat(le_idx), le_point=cat(le_pt), le_ly=cat(le_ly), le_len=cat(le_len), le_sharp=cat(le_sh),
        te_index=cat(te_idx), n_strips=strip0,
    )
