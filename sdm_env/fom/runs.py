"""Runs of the full-order model: steady solutions, indicial (step) responses and prescribed motions.

All runs are rigid grid motions, as in the paper: the lattice does not deform, the inputs enter through
the boundary condition (normalwash) and through the in-plane velocity cos α of the Kutta–Joukowski loads.

* :func:`steady` — steady C_L, C_m, induced drag at (α, M [, q̂, δe]).
* :func:`step` — response to a step in ``"alpha"`` (translation from α = 0 to α_i: the secant
  (C(s) − C_0)/α_i, linear limit at α_i = 0), ``"q"`` (rotation at q̂ about the moment reference while
  translating so that α stays α_i, from the steady state at α_i, per unit q̂) or ``"elevator"`` (all-moving
  tail from the steady state at α_i, per radian). Responses are on s = V t / c̄; the incompressible
  apparent-mass Dirac impulse is returned separately (``impulse_CL``/``impulse_Cm``).
* At 0 < M < 1 the linear (attached-flow, small-amplitude) part of every step and motion comes from the
  doublet-lattice route (:mod:`sdm_env.fom.dlm_response`: DLM frequency response → rational function with
  the piston-theory start and the DLM steady value), and the UVLM supplies only the nonlinear increment:
  C = C_lin,DLM + (C_UVLM − C_UVLM,lin), where C_UVLM,lin is the UVLM's first-order response to the same
  inputs. The increment converges at first order in the panel size (with the time step tied to it); by
  default it is extrapolated to zero panel size from the run's grid and a companion grid with 2/3 of its
  counts at 1.5 times its time step (Richardson, ``FOMSettings.increment_refine``). At M = 0 the UVLM alone
  is used (with its apparent-mass impulse), on the run's grid only.
* :func:`motion` — time-accurate response to prescribed α(s), q̂(s), δe(s); :func:`harmonic` — first
  harmonics of pitch or plunge oscillations.

Every step run checks that the response has settled on the steady solution by ``s_end`` and raises
:class:`~sdm_env.fom.solver.SolverError` otherwise. Because the wake is planar and the boundary condition
linear, the circulation histories are linear in the inputs: one march per (configuration, Mach, input) is
cached and every α_i is a post-processing of it (the vortex lift being evaluated nonlinearly at each step).
"""

from __future__ import annotations

import dataclasses
import math
import time
import warnings
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from . import dlm_response
from .geometry import Configuration, GeometryError, build_lattice, configuration, lattice_counts, similar_companion
from .solver import UVLM, SolverError, SolverSettings, suction_factor

__all__ = [
    "clear_model_cache",
    "resolve_configuration",
    "ALPHA_MAX_DEG",
    "INPUTS",
    "FOMSettings",
    "IncrementExtrapolationWarning",
    "HarmonicResult",
    "MotionResult",
    "SteadyResult",
    "StepResult",
    "harmonic",
    "model",
    "motion",
    "resample",
    "route_name",
    "steady",
    "step",
]

INPUTS = ("alpha", "q", "elevator")
DEFAULT_N_CHORD = 12  # chordwise panels of the main surface of ``wing`` and ``sdm`` (geometry defaults)
ALPHA_MAX_DEG = 20.0  # supported |α| range of the FOM [deg] (attached flow plus Polhamus vortex lift)


@dataclass(frozen=True)
class FOMSettings:
    """Discretisation and run settings of the FOM (defaults justified in docs/fom.md).

    Attributes:
        n_chord, n_span: panels of the main surface (``None``: the configuration's own defaults, 12 x 24
            for ``wing`` and ``sdm``).
        ds: solver time step [chords]; also the wake row length. ``None`` (default): 1 / n_chord, i.e. one
            wake row per chordwise panel of the mean aerodynamic chord (uniform spacing), the pairing for
            which the lumped-vortex wake converges (docs/fom.md); 1/12 when n_chord is not given.
        wake_length: wake length before the frozen far-wake strip [chords].
        s_end: length of step runs [chords].
        settle_tol: a step response must be within this fraction of the steady value at ``s_end``.
        q_step: q̂ amplitude of the central difference that defines the per-unit q response.
        elevator_step: δe amplitude [rad] of the central difference for the elevator response.
        alpha_zero_step: α [rad] used for the secant when α_i = 0 (the linear limit).
        dlm_n_chord, dlm_n_span: doublet-lattice boxes of the main surface (coarsest grid of the Richardson sequence) used
            for the linear part at M > 0; dlm_refine: ratios of the finer grids of the Richardson sequence
            (default (1.5, 2): three grids, extrapolated to zero box size with first- and second-order
            terms; a single ratio: first-order Richardson; 1 or (): no extrapolation).
        increment_refine: at M > 0, ratio r of the coarser companion grid of the first-order Richardson
            extrapolation of the UVLM's nonlinear increment, (r·ΔC(h) − ΔC(r h)) / (r − 1): the companion has the
            panel counts divided by r (which must give an exactly similar lattice, surface by surface and
            planform segment by segment, else the run warns and uses its own grid) and r times the time step.
            Default 1.5 (12 x 24 with 8 x 16); ``None`` (or 1): the run's grid only.
    """

    n_chord: int | None = None
    n_span: int | None = None
    ds: float | None = None
    wake_length: float = 15.0
    s_end: float = 20.0
    settle_tol: float = 0.01
    q_step: float = 1e-3
    elevator_step: float = 1e-3
    alpha_zero_step: float = 1e-5
    dlm_n_chord: int = 8
    dlm_n_span: int = 16
    dlm_refine: tuple[float, ...] = dlm_response.DEFAULT_REFINE
    increment_refine: float | None = 1.5

    def __post_init__(self) -> None:
        if self.ds is None:
            nc = self.n_chord if isinstance(self.n_chord, int) and self.n_chord >= 1 else DEFAULT_N_CHORD
            object.__setattr__(self, "ds", 1.0 / nc)
        for name in ("ds", "wake_length", "s_end", "settle_tol", "q_step", "elevator_step", "alpha_zero_step"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"FOMSettings.{name} must be a positive number, got {v!r}")
        for name in ("n_chord", "n_span", "dlm_n_chord", "dlm_n_span"):
            v = getattr(self, name)
            if v is not None and (int(v) != v or v < 1):
                raise GeometryError(f"FOMSettings.{name} must be a positive integer, got {v!r}")
        try:
            object.__setattr__(self, "dlm_refine", dlm_response.refine_ratios(self.dlm_refine))
        except (TypeError, ValueError) as e:
            raise ValueError(f"FOMSettings.dlm_refine: {e}") from None
        r = self.increment_refine
        if r is not None:
            if isinstance(r, bool) or not isinstance(r, (int, float)) or not math.isfinite(r) or r < 1.0:
                raise ValueError(f"FOMSettings.increment_refine must be None or a ratio >= 1, got {r!r}")
            object.__setattr__(self, "increment_refine", None if r == 1.0 else float(r))
        if self.s_end < self.ds:
            raise ValueError(f"s_end ({self.s_end}) must be at least one time step ({self.ds})")

    @property
    def solver(self) -> SolverSettings:
        return SolverSettings(ds=self.ds, wake_length=self.wake_length)

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)


# ---------------------------------------------------------------------------------------------------------
# Model cache
# ---------------------------------------------------------------------------------------------------------
def _check_mach(mach: float) -> float:
    mach = float(mach)
    if not (0.0 <= mach < 1.0) or not math.isfinite(mach):
        raise ValueError(f"Mach number must satisfy 0 <= M < 1 (subsonic), got {mach}")
    return mach


def _check_alpha(alpha: float) -> float:
    alpha = float(alpha)
    if not math.isfinite(alpha) or abs(alpha) > math.radians(ALPHA_MAX_DEG) + 1e-12:
        raise ValueError(f"|alpha| must be <= {ALPHA_MAX_DEG} deg, got {math.degrees(alpha):.3g} deg")
    return alpha


def resolve_configuration(config: Configuration | str, settings: FOMSettings) -> Configuration:
    """The configuration object of ``config`` (a name or a :class:`Configuration`) with the panel counts of
    ``settings`` applied."""
    if isinstance(config, str):
        config = configuration(config)
    if settings.n_chord is not None or settings.n_span is not None:
        config = config.with_panels(settings.n_chord, settings.n_span)
    return config


@lru_cache(maxsize=16)
def _model_cached(config: Configuration, mach: float, ds: float, wake_length: float) -> Model:
    return Model(config, mach, SolverSettings(ds=ds, wake_length=wake_length))


def clear_model_cache() -> None:
    """Free the cached assembled models and their linear (doublet-lattice) models, e.g. between the Mach
    levels of a database build or between the grids of a convergence study."""
    _model_cached.cache_clear()
    dlm_response.linear_model.cache_clear()


def model(config: Configuration | str, mach: float, settings: FOMSettings | None = None) -> Model:
    """The (cached) assembled FOM of ``config`` at ``mach``."""
    settings = settings or FOMSettings()
    cfg = resolve_configuration(config, settings)
    return _model_cached(cfg, _check_mach(mach), settings.ds, settings.wake_length)


class IncrementExtrapolationWarning(UserWarning):
    """The nonlinear increment of a run at M > 0 is not extrapolated: its grid has no exactly similar companion."""


def _companion(m: Model, settings: FOMSettings, ds: float) -> Model | None:
    """The coarser companion of ``m`` for the Richardson extrapolation of the nonlinear increment: panel counts
    divided by ``settings.increment_refine`` and time step ``ds`` times it; ``None`` at M = 0, when off, or when
    the grid has no exactly similar companion (then with an :class:`IncrementExtrapolationWarning`)."""
    r = settings.increment_refine
    if r is None or m.mach == 0.0:
        return None
    cfg_c = similar_companion(m.config, r)
    if cfg_c is None:
        main = m.config.surfaces[0]
        warnings.warn(
            f"{m.config.name!r} at {main.n_chord} x {main.n_span} panels: the nonlinear increment is not "
            f"extrapolated (FOMSettings.increment_refine = {r:g} needs the counts divided by {r:g} to give an "
            f"exactly similar lattice, surface by surface and planform segment by segment; counts "
            f"{lattice_counts(m.config)}); it converges at first order on this grid alone. Counts that allow "
            "it: multiples of 3 for 1.5 (the default 12 x 24, or 24 x 48); increment_refine=None silences this",
            IncrementExtrapolationWarning, stacklevel=3)
        return None
    return _model_cached(cfg_c, m.mach, ds * r, settings.wake_length)


def _richardson(fine, coarse, ratio: float):
    """First-order Richardson extrapolation to zero step of values on a grid and on one ``ratio`` times coarser."""
    return (ratio * np.asarray(fine) - np.asarray(coarse)) / (ratio - 1.0)


class Model:
    """A lattice, its UVLM at one Mach number, and the load evaluation (per spanwise strip)."""

    def __init__(self, config: Configuration, mach: float, solver_settings: SolverSettings) -> None:
        self.config = config
        self.mach = mach
        self.lat = build_lattice(config)
        self.uvlm = UVLM(self.lat, mach, solver_settings)
        self.ds = solver_settings.ds
        lat = self.lat
        n, ns = lat.n, lat.n_strips
        self._P = np.zeros((n, ns))
        self._P[np.arange(n), lat.strip] = 1.0
        self._Ple = np.zeros((lat.le_index.size, ns))
        self._Ple[np.arange(lat.le_index.size), lat.strip[lat.le_index]] = 1.0
        self.strip_chord = np.zeros(ns)
        self.strip_chord[lat.strip] = lat.strip_chord
        # index of the panel ahead of each panel in its strip (-1 for the leading-edge row)
        prev = np.full(n, -1)
        for k in range(len(lat.nc)):
            nc, nsk, off = lat.nc[k], lat.ns[k], lat.offset[k]
            idx = off + np.arange(nc * nsk).reshape(nc, nsk)
            prev[idx[1:].ravel()] = idx[:-1].ravel()
        self._prev = prev
        self.has_tail = bool(np.any(lat.tail > 0))
        # leading-edge suction correction of each surface's lattice (see solver.suction_factor)
        fac = np.array([suction_factor(nc, config.chord_spacing) for nc in lat.nc])
        self.le_factor = fac[lat.surface[lat.le_index]]
        self._units: dict = {}

    # -- boundary conditions --------------------------------------------------------------------------
    def bc(self, alpha, qhat, delta, ddelta=None, x_rot=None):
        """Normalwash (nt, n) for input histories (nt,) (α [rad], q̂, δe [rad], dδe/ds [rad/chord])."""
        lat = self.lat
        xr = lat.x_ref if x_rot is None else x_rot
        alpha, qhat, delta = (np.atleast_1d(np.asarray(v, float)) for v in (alpha, qhat, delta))
        b = (np.sin(alpha)[:, None] + 2.0 * qhat[:, None] * (lat.colloc[None, :, 0] - xr)
             + (delta * np.cos(alpha))[:, None] * lat.tail[None, :])
        if ddelta is not None:
            b = b + np.asarray(ddelta, float)[:, None] * self.uvlm.bc_elevator_rate()[None, :]
        return b

    def le_motion(self, alpha, qhat, delta, ddelta=None, x_rot=None):
        """Normal relative velocity of the motion at the leading-edge points (nt, n_le)."""
        lat = self.lat
        xr = lat.x_ref if x_rot is None else x_rot
        alpha, qhat, delta = (np.atleast_1d(np.asarray(v, float)) for v in (alpha, qhat, delta))
        le_tail = lat.tail[lat.le_index]
        u = (np.sin(alpha)[:, None] + 2.0 * qhat[:, None] * (lat.le_point[None, :, 0] - xr)
             + (delta * np.cos(alpha))[:, None] * le_tail[None, :])
        if ddelta is not None:
            u = u + np.asarray(ddelta, float)[:, None] * self.uvlm.le_bc_elevator_rate()[None, :]
        return u

    # -- loads ----------------------------------------------------------------------------------------
    def strip_loads(self, gamma, dgds, w_le, alpha, u_le, x_mom=None):
        """Body-axis loads per strip: (C_N, C_X, C_m) each (nt, n_strips), both halves.

        Args:
            gamma: circulation (nt, n); dgds: its rate dγ/ds used by the unsteady Bernoulli term (nt, n);
            w_le: induced normal velocity at the leading-edge points (nt, n_le); alpha: (nt,) [rad];
            u_le: motion normal velocity at the leading-edge points (nt, n_le); x_mom: moment reference
            [c̄] (default: the configuration's).
        """
        lat = self.lat
        xm = lat.x_ref if x_mom is None else x_mom
        S = lat.S
        ca = np.cos(np.asarray(alpha, float))[:, None]
        gprev = np.where(self._prev[None, :] >= 0, gamma[:, np.maximum(self._prev, 0)], 0.0)
        gnet = gamma - gprev
        f_kj = 4.0 * ca * gnet * lat.seg_ly[None, :] / S  # Katz & Plotkin Eq. 13.37, steady part
        f_u = 4.0 * lat.load_area[None, :] * dgds / S  # unsteady Bernoulli term ρ A ∂Γ/∂t
        cn = (f_kj + f_u) @ self._P
        cm = (-(f_kj * (lat.seg_x - xm)[None, :] + f_u * (lat.load_x - xm)[None, :])) @ self._P
        thrust, n_v = self.le_forces(gamma, w_le, u_le)
        cx_le = np.where(lat.le_sharp[None, :], 0.0, -thrust)  # round edges keep the suction as thrust
        cn = cn + n_v @ self._Ple
        cx = cx_le @ self._Ple
        zle = lat.panel_z[lat.le_index] - lat.z_ref
        cm = cm + (-(n_v * (lat.le_point[:, 0] - xm)[None, :]) + cx_le * zle[None, :]) @ self._Ple
        return cn, cx, cm

    def le_forces(self, gamma, w_le, u_le):
        """Leading-edge suction per LE panel, both halves, coefficients (nt, n_le): (thrust, vortex normal force).

        thrust: the forward (−x) Kutta–Joukowski force of the leading bound segment with the local normal
        velocity (motion + induced), corrected by the lattice's suction factor; vortex normal force: on sharp
        edges the in-plane suction (normal to the edge, |thrust| / cos Λ) rotated to act normal to the
        surface in the sense of the local load (Polhamus 1966), zero on round edges.
        """
        lat = self.lat
        g0 = gamma[:, lat.le_index]
        thrust = 4.0 * self.le_factor[None, :] * g0 * (u_le + w_le) * lat.le_ly[None, :] / lat.S
        suction = np.abs(thrust) * (lat.le_len / lat.le_ly)[None, :]
        n_v = np.where(lat.le_sharp[None, :], np.sign(g0) * suction, 0.0)
        return thrust, n_v

    def _bc_unit(self, inp: str) -> np.ndarray:
        u = self.uvlm
        return {"alpha": u.bc_alpha, "q": u.bc_q, "elevator": u.bc_elevator}[inp]()

    # -- linear unit responses ------------------------------------------------------------------------
    def unit(self, inp: str, nt: int):
        """Circulation and LE induced-velocity histories for a unit step of normalwash ``inp`` from rest,
        plus the steady solution: (γ (nt, n), w_le (nt, n_le), γ∞ (n,), w_le∞ (n_le,))."""
        key = (inp, nt)
        if key not in self._units:
            b = self._bc_unit(inp)
            g, w = self.uvlm.march(np.broadcast_to(b, (nt, b.size)))
            self._units[key] = (g, w) + self.steady_unit(inp)
        return self._units[key]

    def steady_unit(self, inp: str):
        """Steady (γ, w_le) for a unit normalwash of input ``inp``."""
        key = ("steady", inp)
        if key not in self._units:
            self._units[key] = self.uvlm.steady(self._bc_unit(inp))
        return self._units[key]


# ---------------------------------------------------------------------------------------------------------
# Steady
# ---------------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class SteadyResult:
    """Steady coefficients (wind axes; C_m about the moment reference, nose up positive)."""

    alpha: float
    mach: float
    CL: float
    Cm: float
    CDi: float  # Trefftz-plane induced drag (attached flow, full suction)
    CD_inviscid: float  # CDi plus the drag of lost leading-edge suction and vortex lift on sharp edges
    CN: float
    CL_potential: float


def _steady_state(m: Model, alpha: float, qhat: float = 0.0, delta: float = 0.0):
    ga, wa = m.steady_unit("alpha")
    g = math.sin(alpha) * ga
    w = math.sin(alpha) * wa
    if qhat:
        gq, wq = m.steady_unit("q")
        g, w = g + qhat * gq, w + qhat * wq
    if delta and m.has_tail:
        gd, wd = m.steady_unit("elevator")
        g, w = g + delta * math.cos(alpha) * gd, w + delta * math.cos(alpha) * wd
    return g, w


def _steady_from_state(m: Model, alpha, qhat, delta, g, w):
    a = np.array([alpha])
    u_le = m.le_motion(a, [qhat], [delta])
    cn, cx, cm = m.strip_loads(g[None, :], np.zeros((1, g.size)), w[None, :], a, u_le)
    return cn[0], cx[0], cm[0]


def _steady_increment(m: Model, alpha: float, qhat: float, delta: float, total=None) -> np.ndarray:
    """The UVLM's steady nonlinear increment (C_L, C_m): its solution minus its first-order part (the solution at
    ε × the inputs, divided by ε). ``total``: the UVLM's (C_L, C_m) at the inputs when already known."""
    if total is None:
        g, w = _steady_state(m, alpha, qhat, delta)
        cn, cx, cm = (v.sum() for v in _steady_from_state(m, alpha, qhat, delta, g, w))
        total = (cn * math.cos(alpha) - cx * math.sin(alpha), cm)
    eps = 1e-7
    g1, w1 = _steady_state(m, eps * alpha, eps * qhat, eps * delta)
    cn1, cx1, cm1 = _steady_from_state(m, eps * alpha, eps * qhat, eps * delta, g1, w1)
    first = ((cn1.sum() * math.cos(eps * alpha) - cx1.sum() * math.sin(eps * alpha)) / eps, cm1.sum() / eps)
    return np.array([total[0] - first[0], total[1] - first[1]])


def steady(config: Configuration | str, mach: float, alpha: float, qhat: float = 0.0, delta: float = 0.0,
           settings: FOMSettings | None = None) -> SteadyResult:
    """Steady solution at angle of attack ``alpha`` [rad], Mach ``mach``, pitch rate ``qhat``, δe ``delta``.

    At M > 0, C_L and C_m follow the same rule as the unsteady runs (the DLM's linear part plus the UVLM's
    nonlinear increment); the drag terms are the UVLM's."""
    settings = settings or FOMSettings()
    alpha = _check_alpha(alpha)
    m = model(config, mach, settings)
    g, w = _steady_state(m, alpha, qhat, delta)
    cn_s, cx_s, cm_s = _steady_from_state(m, alpha, qhat, delta, g, w)
    ca, sa = math.cos(alpha), math.sin(alpha)
    cn, cx, cm = cn_s.sum(), cx_s.sum(), cm_s.sum()
    cl = cn * ca - cx * sa
    cdi = m.uvlm.trefftz_cdi(g)
    # drag of sharp edges: lost suction thrust (cos α) plus vortex normal force (sin α)
    sharp = m.lat.le_sharp
    u_le = m.le_motion(np.array([alpha]), [qhat], [delta])
    thrust, n_v = (v[0] for v in m.le_forces(g[None, :], w[None, :], u_le))
    cd_sharp = float(np.sum(np.where(sharp, thrust * ca + n_v * sa, 0.0)))
    cl_pot = cl - float(np.sum(n_v)) * ca
    if m.mach > 0.0:
        # linear part from the doublet-lattice route plus the UVLM's nonlinear increment (extrapolated)
        inc = _steady_increment(m, alpha, qhat, delta, (cl, cm))
        mc = _companion(m, settings, settings.ds)
        if mc is not None:
            inc = _richardson(inc, _steady_increment(mc, alpha, qhat, delta), settings.increment_refine)
        lin = _linear(m, settings)
        lin_cl = lin.steady("alpha")[0] * alpha + lin.steady("q")[0] * qhat
        lin_cm = lin.steady("alpha")[1] * alpha + lin.steady("q")[1] * qhat
        if m.has_tail:
            lin_cl += lin.steady("elevator")[0] * delta
            lin_cm += lin.steady("elevator")[1] * delta
        d_cl = lin_cl + inc[0] - cl
        cl, cm, cl_pot, cn = cl + d_cl, lin_cm + inc[1], cl_pot + d_cl, cn + d_cl * ca
    return SteadyResult(alpha=alpha, mach=m.mach, CL=float(cl), Cm=float(cm), CDi=cdi,
                        CD_inviscid=float(cdi + cd_sharp), CN=float(cn), CL_potential=float(cl_pot))


# ---------------------------------------------------------------------------------------------------------
# Steps
# ---------------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class StepResult:
    """A step response per unit input on the native grid ``s`` (chords).

    ``CL``/``Cm`` hold the total response except the incompressible Dirac impulse, whose coefficients
    (the response contains ``impulse · δ(s)``) are ``impulse_CL``/``impulse_Cm``; at M > 0 these are zero.
    ``CL_c``/``Cm_c``: at M = 0 the circulatory part (without the impulse); at M > 0 the linear
    doublet-lattice part (``CL − CL_c`` is then the UVLM's nonlinear increment). ``steady_CL``/``steady_Cm``
    are the steady-state slopes (at M > 0: the DLM's steady value plus the UVLM's steady increment).
    """

    input: str
    alpha: float
    mach: float
    s: np.ndarray
    CL: np.ndarray
    Cm: np.ndarray
    CL_c: np.ndarray
    Cm_c: np.ndarray
    impulse_CL: float
    impulse_Cm: float
    steady_CL: float
    steady_Cm: float
    seconds: float = 0.0
    _strips: dict = field(default=None, repr=False, compare=False)
    _model: Model = field(default=None, repr=False, compare=False)

    def resample(self, s_out: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(C_L, C_m) on ``s_out``: interpolated from the native grid (M = 0); at M > 0 the linear
        doublet-lattice part evaluated analytically on ``s_out`` plus the interpolated UVLM increment."""
        return resample(self, s_out)


def _strip_response(m: Model, inp: str, alpha: float, nt: int, settings: FOMSettings):
    """Per-unit circulatory strip loads (C_N, C_X, C_m) (nt, ns), impulse (C_N, C_m), normalwash dw (n,)
    and the steady per-unit strip loads."""
    ca = math.cos(alpha)
    lat = m.lat
    a_hist = np.full(nt, alpha)
    z = np.zeros(nt)

    def loads_for(g, w, g_prev, qh, dl, a_h):
        dg = np.gradient(g, m.ds, axis=0, edge_order=1) if g.shape[0] > 1 else np.zeros_like(g)
        u_le = m.le_motion(a_h, qh, dl)
        cn, cx, cm = m.strip_loads(g, dg, w, a_h, u_le)
        jump = g[0] - g_prev
        imp_n = 4.0 * np.sum(lat.load_area * jump) / lat.S  # incompressible impulse (used at M = 0 only)
        imp_m = -4.0 * np.sum(lat.load_area * jump * (lat.load_x - lat.x_ref)) / lat.S
        return cn, cx, cm, imp_n, imp_m

    if inp == "alpha":
        ga, wa, gas, was = m.unit("alpha", nt)
        amp = alpha if alpha != 0.0 else settings.alpha_zero_step
        s_amp = math.sin(amp)
        cn, cx, cm, imp_n, imp_m = loads_for(s_amp * ga, s_amp * wa, 0.0, z, z, np.full(nt, amp))
        cn_s, cx_s, cm_s = _steady_from_state(m, amp, 0.0, 0.0, s_amp * gas, s_amp * was)
        scale = 1.0 / amp
        dw = np.full(lat.n, s_amp) * scale
        out = (cn * scale, cx * scale, cm * scale), (imp_n * scale, imp_m * scale), dw
        st = (cn_s * scale, cx_s * scale, cm_s * scale)
        return out + (st, amp)
    # q or elevator: base steady state at α_i plus ± h of the unit history
    gb, wb = _steady_state(m, alpha)
    if inp == "q":
        h = settings.q_step
        gu, wu, gus, wus = m.unit("q", nt)
        amp_g = h
        qh, dl = np.full(nt, h), z
    else:
        if not m.has_tail:
            raise GeometryError(f"configuration {m.config.name!r} has no movable surface for an elevator step")
        h = settings.elevator_step
        gu, wu, gus, wus = m.unit("elevator", nt)
        amp_g = h * ca
        qh, dl = z, np.full(nt, h)
    res = []
    st = []
    for sign in (1.0, -1.0):
        g = gb[None, :] + sign * amp_g * gu
        w = wb[None, :] + sign * amp_g * wu
        res.append(loads_for(g, w, gb, sign * qh, sign * dl, a_hist))
        gs_ = gb + sign * amp_g * gus
        ws_ = wb + sign * amp_g * wus
        st.append(_steady_from_state(m, alpha, sign * qh[0], sign * dl[0], gs_, ws_))
    d = 1.0 / (2.0 * h)
    cn, cx, cm = ((res[0][i] - res[1][i]) * d for i in range(3))
    imp = ((res[0][3] - res[1][3]) * d, (res[0][4] - res[1][4]) * d)
    stl = tuple((st[0][i] - st[1][i]) * d for i in range(3))
    bcu = m.uvlm.bc_q() if inp == "q" else m.uvlm.bc_elevator() * ca
    return (cn, cx, cm), imp, bcu, stl, alpha


def _uvlm_totals(resp) -> tuple[np.ndarray, np.ndarray, float, float]:
    """(C_L(s), C_m(s), steady C_L, steady C_m) of a :func:`_strip_response` result."""
    (cn, cx, cm), _, _, (cn_s, cx_s, cm_s), a_eval = resp
    ca, sa = math.cos(a_eval), math.sin(a_eval)
    return (cn.sum(1) * ca - cx.sum(1) * sa, cm.sum(1), float(cn_s.sum() * ca - cx_s.sum() * sa),
            float(cm_s.sum()))


def _step_increment(m: Model, inp: str, alpha: float, nt: int, settings: FOMSettings, resp=None):
    """The UVLM's nonlinear increment of a step at α_i = ``alpha`` ≠ 0 on ``m``'s grid: (ΔC_L(s), ΔC_m(s),
    (steady ΔC_L, steady ΔC_m)), the response minus the UVLM's linear limit. ``resp``: the step's
    :func:`_strip_response` when already computed."""
    cl_u, cm_u, st_cl, st_cm = _uvlm_totals(resp or _strip_response(m, inp, alpha, nt, settings))
    # the UVLM's linear limit: its step at α_i = 0 with vanishing difference steps (vortex lift, O(h²), then
    # drops out of the central differences)
    lim = dataclasses.replace(settings, q_step=1e-7, elevator_step=1e-7, alpha_zero_step=1e-7)
    cl0, cm0, st_cl0, st_cm0 = _uvlm_totals(_strip_response(m, inp, 0.0, nt, lim))
    return cl_u - cl0, cm_u - cm0, (st_cl - st_cl0, st_cm - st_cm0)


def step(config: Configuration | str, inp: str, mach: float, alpha: float = 0.0,
         settings: FOMSettings | None = None, check_settled: bool = True) -> StepResult:
    """Indicial response to a step in ``inp`` ∈ {"alpha", "q", "elevator"} at α_i = ``alpha`` [rad], per unit input.

    See the module docstring for the definition of each step. Raises SolverError when the response has
    not settled on the steady solution by ``settings.s_end``.
    """
    t0 = time.perf_counter()
    settings = settings or FOMSettings()
    if inp not in INPUTS:
        raise ValueError(f"input must be one of {INPUTS}, got {inp!r}")
    alpha = _check_alpha(alpha)
    if alpha < 0:
        raise ValueError("step responses are defined for alpha >= 0 (negative alpha by symmetry)")
    m = model(config, mach, settings)
    nt = int(round(settings.s_end / settings.ds)) + 1
    s = np.arange(nt) * settings.ds
    base = _strip_response(m, inp, alpha, nt, settings)
    (cn, cx, cm), (imp_n, imp_m), dw, _, a_eval = base
    ca = math.cos(a_eval)
    strips = {"CN": cn, "CX": cx, "Cm": cm}
    cl_u, cm_u, steady_cl, steady_cm = _uvlm_totals(base)
    uvlm_steady = (steady_cl, steady_cm)
    extra = {}
    if m.mach > 0.0:
        # linear part from the doublet-lattice route, nonlinear increment from the UVLM
        lin = _linear(m, settings)
        cl_c, cm_c = lin.step(inp, s)
        st_l = lin.steady(inp)
        if alpha != 0.0:
            d_cl, d_cm, d_st = _step_increment(m, inp, alpha, nt, settings, base)
            mc = _companion(m, settings, settings.ds)
            if mc is not None:
                r = settings.increment_refine
                nt_c = int(round(settings.s_end / mc.ds)) + 1
                s_c = np.arange(nt_c) * mc.ds
                e_cl, e_cm, e_st = _step_increment(mc, inp, alpha, nt_c, settings)
                d_cl = _richardson(d_cl, np.interp(s, s_c, e_cl), r)
                d_cm = _richardson(d_cm, np.interp(s, s_c, e_cm), r)
                d_st = tuple(float(v) for v in _richardson(d_st, e_st, r))
        else:
            d_cl = d_cm = np.zeros(nt)
            d_st = (0.0, 0.0)
        CL, Cm = cl_c + d_cl, cm_c + d_cm
        steady_cl, steady_cm = st_l[0] + d_st[0], st_l[1] + d_st[1]
        imp_cl = imp_cm = 0.0
        extra = {"linear": lin, "increment": (d_cl, d_cm)}
    else:
        cl_c, cm_c = cl_u, cm_u
        CL, Cm = cl_u, cm_u
        imp_cl, imp_cm = imp_n * ca, imp_m
    if check_settled:
        # the marching UVLM must have settled on its steady solution (at M > 0 the linear part is a sum of
        # exponentials that tends to its steady value exactly: the check is on the UVLM's own response)
        chk = ((("CL", CL, steady_cl), ("Cm", Cm, steady_cm)) if m.mach == 0.0 else
               (("CL", cl_u, uvlm_steady[0]), ("Cm", cm_u, uvlm_steady[1])))
        for name, arr, ref in chk:
            scale = max(abs(ref), 0.05 * float(np.max(np.abs(arr))), 1e-3)
            err = abs(arr[-1] - ref) / scale
            if err > settings.settle_tol:
                raise SolverError(
                    f"{inp}-step {name} has not settled by s_end = {settings.s_end} chords: final "
                    f"{arr[-1]:.5g} vs steady {ref:.5g} ({100 * err:.2g} % > {100 * settings.settle_tol:g} %); "
                    "run longer (s_end) or check the wake length")
    return StepResult(input=inp, alpha=alpha, mach=m.mach, s=s, CL=CL, Cm=Cm, CL_c=cl_c, Cm_c=cm_c,
                      impulse_CL=float(imp_cl), impulse_Cm=float(imp_cm), steady_CL=steady_cl,
                      steady_Cm=steady_cm, seconds=time.perf_counter() - t0,
                      _strips={"raw": strips, "dw": dw, "a_eval": a_eval, **extra}, _model=m)


def resample(res: StepResult, s_out: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Step response on a finer grid ``s_out`` (uniform, starting at 0): see :meth:`StepResult.resample`."""
    s_out = np.asarray(s_out, float)
    if res.mach == 0.0:
        cl = np.interp(s_out, res.s, res.CL)
        cm = np.interp(s_out, res.s, res.Cm)
        return cl, cm
    if np.any(s_out < 0.0):
        raise ValueError("resample needs s_out >= 0")
    cl_l, cm_l = res._strips["linear"].step(res.input, s_out)
    d_cl, d_cm = res._strips["increment"]
    return cl_l + np.interp(s_out, res.s, d_cl), cm_l + np.interp(s_out, res.s, d_cm)


def _linear(m: Model, settings: FOMSettings) -> dlm_response.LinearModel:
    """The (cached) linear compressible model of the model's configuration (doublet-lattice route)."""
    return dlm_response.linear_model(m.config, m.mach, settings.dlm_n_chord, settings.dlm_n_span,
                                     settings.dlm_refine)


def _uvlm_first_order(m: Model, h: float, alpha, qhat, delta, ddelta, x_rot) -> tuple[np.ndarray, np.ndarray]:
    """The UVLM's first-order (small-amplitude) (C_L, C_m) response to input histories, from the steady
    state of the first sample: normalwash linear in the inputs (α for sin α, cos α = 1) and loads in the
    limit of vanishing amplitude (no vortex lift or leading-edge suction, which are quadratic)."""
    lat, u = m.lat, m.uvlm
    z = np.zeros_like(alpha)
    dd = z if ddelta is None else ddelta
    b = (alpha[:, None] + 2.0 * qhat[:, None] * (lat.colloc[None, :, 0] - x_rot) + delta[:, None] * lat.tail[None, :]
         + dd[:, None] * u.bc_elevator_rate()[None, :])
    le_tail = lat.tail[lat.le_index]
    u_le = (alpha[:, None] + 2.0 * qhat[:, None] * (lat.le_point[None, :, 0] - x_rot) + delta[:, None] * le_tail[None, :]
            + dd[:, None] * u.le_bc_elevator_rate()[None, :])
    g0, _ = u.steady(b[0])
    g, w = u.march(b, gamma0=g0)
    eps = 1e-7  # loads of ε × the state, divided by ε: the quadratic terms vanish to O(ε)
    cn, _, cm = m.strip_loads(eps * g, eps * np.gradient(g, h, axis=0), eps * w, z, eps * u_le, x_mom=x_rot)
    return cn.sum(1) / eps, cm.sum(1) / eps


# ---------------------------------------------------------------------------------------------------------
# Prescribed motions
# ---------------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class MotionResult:
    """Time-accurate response to prescribed inputs on the grid ``s`` [chords]."""

    s: np.ndarray
    alpha: np.ndarray
    qhat: np.ndarray
    delta: np.ndarray
    CL: np.ndarray
    Cm: np.ndarray
    CD_inviscid: np.ndarray
    mach: float
    seconds: float


def _uvlm_motion(m: Model, h: float, alpha, qhat, delta, ddelta, x_rot) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The UVLM's (C_L, C_m, C_D) for input histories on a grid of step ``h`` = ``m.ds``, from the steady state of
    the first sample."""
    bc = m.bc(alpha, qhat, delta, ddelta, x_rot)
    u_le = m.le_motion(alpha, qhat, delta, ddelta, x_rot)
    g0, _ = m.uvlm.steady(bc[0])
    g, w = m.uvlm.march(bc, gamma0=g0)
    cn, cx, cm = m.strip_loads(g, np.gradient(g, h, axis=0), w, alpha, u_le, x_mom=x_rot)
    CN, CX = cn.sum(1), cx.sum(1)
    ca, sa = np.cos(alpha), np.sin(alpha)
    return CN * ca - CX * sa, cm.sum(1), CN * sa + CX * ca


def _motion_increment(m: Model, h: float, alpha, qhat, delta, ddelta, x_rot, cl, cm):
    """The UVLM's nonlinear increment of a motion: its (C_L, C_m) minus its first-order response."""
    cl1, cm1 = _uvlm_first_order(m, h, alpha, qhat, delta, ddelta, x_rot)
    return cl - cl1, cm - cm1


def motion(config: Configuration | str, mach: float, s: np.ndarray, alpha, qhat=None, delta=None,
           settings: FOMSettings | None = None, pivot: float | None = None,
           elevator_rate: bool = True) -> MotionResult:
    """Time-accurate response to prescribed α(s) [rad], q̂(s), δe(s) [rad] on a uniform grid ``s`` [chords].

    The run starts from the steady state of the initial inputs. ``pivot`` is the centre of rotation of q̂
    and the moment reference, as a fraction of c̄ aft of the MAC leading edge (default: the configuration's
    moment reference). ``elevator_rate`` adds the normalwash of the tail's rotation rate about its hinge.
    """
    t0 = time.perf_counter()
    settings = settings or FOMSettings()
    s = np.asarray(s, float)
    nt = s.size
    if nt < 2:
        raise ValueError("a motion needs at least two time points")
    h = float(s[1] - s[0])
    if not (h > 0) or not np.allclose(np.diff(s), h, rtol=1e-9, atol=1e-12):
        raise ValueError("motion() needs a uniform, increasing time grid s")
    alpha = np.broadcast_to(np.asarray(alpha, float), s.shape).copy()
    qhat = np.zeros(nt) if qhat is None else np.broadcast_to(np.asarray(qhat, float), s.shape).copy()
    delta = np.zeros(nt) if delta is None else np.broadcast_to(np.asarray(delta, float), s.shape).copy()
    if np.any(np.abs(alpha) > math.radians(ALPHA_MAX_DEG) + 1e-12):
        raise ValueError(f"|alpha| must stay <= {ALPHA_MAX_DEG} deg")
    st = dataclasses.replace(settings, ds=h)
    m = model(config, mach, st)
    cfg_ref = m.config.reference
    x_rot = m.lat.x_ref if pivot is None else (cfg_ref.x_mac_le / cfg_ref.cbar + float(pivot))
    ddelta = np.gradient(delta, h) if (elevator_rate and m.has_tail) else None
    CL, Cm, CD = _uvlm_motion(m, h, alpha, qhat, delta, ddelta, x_rot)
    if m.mach > 0.0:
        # linear part from the doublet-lattice route plus the UVLM's nonlinear increment (extrapolated)
        cl_lin, cm_lin = _linear(m, settings).simulate(s, alpha, qhat, delta, ddelta, x_rot)
        d_cl, d_cm = _motion_increment(m, h, alpha, qhat, delta, ddelta, x_rot, CL, Cm)
        mc = _companion(m, settings, h)
        if mc is not None:
            # the companion runs the same inputs on its coarser time grid (linear interpolation both ways)
            r, hc = settings.increment_refine, mc.ds
            s_c = s[0] + hc * np.arange(int(math.ceil((s[-1] - s[0]) / hc - 1e-9)) + 1)
            a_c, q_c, d_c = (np.interp(s_c, s, v) for v in (alpha, qhat, delta))
            dd_c = np.gradient(d_c, hc) if ddelta is not None else None
            cl_c, cm_c, _ = _uvlm_motion(mc, hc, a_c, q_c, d_c, dd_c, x_rot)
            e_cl, e_cm = _motion_increment(mc, hc, a_c, q_c, d_c, dd_c, x_rot, cl_c, cm_c)
            d_cl = _richardson(d_cl, np.interp(s, s_c, e_cl), r)
            d_cm = _richardson(d_cm, np.interp(s, s_c, e_cm), r)
        CL = cl_lin + d_cl
        Cm = cm_lin + d_cm
    return MotionResult(s=s, alpha=alpha, qhat=qhat, delta=delta, CL=CL, Cm=Cm, CD_inviscid=CD,
                        mach=m.mach, seconds=time.perf_counter() - t0)


def route_name(mach: float, settings: FOMSettings | None = None) -> str:
    """Which formulation produces the FOM's unsteady loads at ``mach`` (reported by the CLI)."""
    settings = settings or FOMSettings()
    if float(mach) == 0.0:
        return "uvlm (incompressible vortex lattice, apparent-mass impulse)"
    ext = (", Richardson x" + "/".join(f"{r:g}" for r in settings.dlm_refine) if settings.dlm_refine else "")
    inc = (f", Richardson with a companion grid of 1/{settings.increment_refine:g} the panel counts" if settings.increment_refine else "")
    return (f"dlm+uvlm: linear part from the doublet-lattice route ({settings.dlm_n_chord}x{settings.dlm_n_span} "
            f"boxes{ext}; rational fit with the piston start), nonlinear increment from the UVLM{inc}")


@dataclass(frozen=True)
class HarmonicResult:
    """First harmonics per unit amplitude: input = A0 + Re{Â e^{iωt}} with Â real, output
    C ≈ C_mean + Re{Ĉ e^{iωt}}, and (CL_re + i CL_im) = Ĉ_L / Â (same for C_m, about the pivot)."""

    motion: str
    mach: float
    k: float
    alpha0: float
    amplitude: float
    pivot: float
    CL_re: float
    CL_im: float
    Cm_re: float
    Cm_im: float
    CL_mean: float
    Cm_mean: float
    seconds: float
    route: str = ""
    history: MotionResult = field(default=None, repr=False, compare=False)

    @property
    def damping_CL(self) -> float:
        """C_Lq + C_Lα̇ per q̂ (pitch; per α̇ c̄/2V for plunge) = Im/k."""
        return self.CL_im / self.k

    @property
    def damping_Cm(self) -> float:
        """C_mq + C_mα̇ per q̂ (pitch) = Im(Ĉ_m/Â)/k."""
        return self.Cm_im / self.k


def harmonic(config: Configuration | str, motion_kind: str, mach: float, k: float, alpha0: float = 0.0,
             amplitude: float = math.radians(1.0), pivot: float | None = None, cycles: int = 3,
             settings: FOMSettings | None = None, steps_per_cycle: int | None = None) -> HarmonicResult:
    """Pitch (about ``pivot``, fraction of c̄ from the MAC leading edge) or plunge oscillation at reduced
    frequency k = ω c̄ / (2V); plunge amplitudes are effective-α amplitudes ḣ/V [rad]. The first harmonic
    is taken over the last of ``cycles`` cycles."""
    t0 = time.perf_counter()
    settings = settings or FOMSettings()
    if motion_kind not in ("pitch", "plunge"):
        raise ValueError(f"motion must be 'pitch' or 'plunge', got {motion_kind!r}")
    if not (k > 0 and math.isfinite(k)):
        raise ValueError(f"reduced frequency k must be positive, got {k}")
    if int(cycles) != cycles or cycles < 1:
        raise ValueError(f"cycles must be a positive integer, got {cycles}")
    if not (amplitude > 0):
        raise ValueError(f"amplitude must be positive, got {amplitude}")
    if abs(alpha0) + amplitude > math.radians(ALPHA_MAX_DEG) + 1e-12:
        raise ValueError(f"|alpha0| + amplitude must be <= {ALPHA_MAX_DEG} deg")
    omega = 2.0 * k  # rad per chord of travel
    period = 2.0 * math.pi / omega
    n_per = steps_per_cycle or max(32, int(math.ceil(period / settings.ds)))
    h = period / n_per
    s = np.arange(cycles * n_per + 1) * h
    ph = omega * s
    if motion_kind == "pitch":
        a = alpha0 + amplitude * np.cos(ph)
        qh = 0.5 * (-amplitude * omega * np.sin(ph))  # q̂ = (dθ/ds)/2
    else:
        a = alpha0 + amplitude * np.cos(ph)
        qh = np.zeros_like(s)
    res = motion(config, mach, s, a, qh, None, settings, pivot=pivot)
    last = slice(s.size - 1 - n_per, s.size - 1)
    e = np.exp(-1j * ph[last])
    cl_hat = 2.0 * np.mean(res.CL[last] * e)
    cm_hat = 2.0 * np.mean(res.Cm[last] * e)
    cfg = resolve_configuration(config, settings)
    pv = cfg.reference.x_ref_frac if pivot is None else float(pivot)
    return HarmonicResult(motion=motion_kind, mach=float(mach), k=float(k), alpha0=float(alpha0),
                          amplitude=float(amplitude), pivot=pv, CL_re=float(cl_hat.real / amplitude),
                          CL_im=float(cl_hat.imag / amplitude), Cm_re=float(cm_hat.real / amplitude),
                          Cm_im=float(cm_hat.imag / amplitude), CL_mean=float(np.mean(res.CL[last])),
                          Cm_mean=float(np.mean(res.Cm[last])), seconds=time.perf_counter() - t0,
                          route=route_name(mach, settings), history=res)
