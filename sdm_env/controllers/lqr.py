"""LQR tracking controllers designed on the linearisation at the episode's trim (full-state feedback).

The model is :func:`sdm_env.dynamics.trim.linearise` at the trimmed initial state (all states except the
horizontal position x, which nothing depends on), augmented with the integral of the tracking error
(θ for PitchTrack, h for PlungeTrack). The gain is K = R⁻¹ Bᵀ P with P from
``scipy.linalg.solve_continuous_are`` (Anderson & Moore 1990, Sec. 3). The control law, sampled at the agent rate,

    u = u_trim − K [x − x_ref ; ∫ e dt],    x_ref = trim with θ → θ_ref (pitch) or h → h_ref (plunge),

reads the true state from ``env.unwrapped.state`` (state feedback, including the ROM lag states) and the reference
from ``env.unwrapped.current_reference``, and takes the model from ``env.unwrapped.linearisation()``, so it needs
the env, not just the observation. For PitchTrack with the auto-throttle only the elevator column of B is used.

AlphaTrack (:class:`AlphaScheduledLQR`, chosen by ``LQRController`` for the ``alpha`` task): the angle of attack
swings far from the trim (up to 25 deg), so one linearisation does not hold. The gain is scheduled over alpha:
at ``n_schedule`` points spanning the database's alpha range about the trim, the aircraft is put in a steady
symmetric pull-up at the trim airspeed and altitude (level flight path, pitch rate q and elevator solved by Newton
so that q' = 0 and alpha' = 0, ROM lags at their steady value 0), linearised there, and an LQR with integral action
is designed on its short-period part (w, q, elevator actuator and, for the indicial model, the ROM lags; airspeed,
attitude, altitude and thrust are slow and left out). In flight the gain, the operating point and the feed-forward
elevator are interpolated linearly at the commanded alpha, and the feedback is scaled by the design dynamic
pressure over the current one (control power scales with q-bar, and the speed bleeds in a pull):

    de = de_op(alpha_ref) − (q̄_design / q̄) K(alpha_ref) [x − x_op(alpha_ref) − (0, alpha_ref', 0, ...) ;
         ∫ (alpha − alpha_ref) dt],

with alpha_ref the command of the next agent step (the one the step is scored against) and alpha_ref' its rate
(central difference of the reference profile): a moving command needs that much more pitch rate.

Design model (``design_model``): by default both designs use the model the environment flies. With
``design_model="quasi_steady"`` the design is made on the quasi-steady linearisation (the same trim, the ROM lag
states frozen: the steady coefficients plus the tables' damping terms) and the law feeds back the rigid states
only, whatever model the environment flies. Flying such a design on ``aero_model="indicial"`` answers how a
controller designed without unsteady aerodynamics copes with it.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg

from sdm_env.controllers.base import Controller, action_from_elevator, action_from_throttle
from sdm_env.dynamics.core import AERO_MODELS, IDE, IH, IQ, ITH, ITHRUST, IU, IW, IX, N_RIGID, derivatives
from sdm_env.dynamics.trim import linearise

__all__ = ["LQRController", "AlphaScheduledLQR", "pull_up_point", "DESIGN_MODELS"]

DESIGN_MODELS = (None, *AERO_MODELS)


def _check_design_model(design_model):
    if design_model not in DESIGN_MODELS:
        raise ValueError(f"design_model must be one of {DESIGN_MODELS} (None: the model the environment flies), "
                         f"got {design_model!r}")
    return design_model


class LQRController(Controller):
    """LQR with integral action.

    Args:
        theta_weight_deg, q_weight_deg_s, h_weight_m, u_weight_ms, integral_weight: state-error scales (Bryson's
            rule: weight 1/scale^2); elevator_weight_deg, throttle_weight: input scales.
        alpha_options: keyword arguments of :class:`AlphaScheduledLQR`, the design used for AlphaTrack.
        design_model: ``None`` (the environment's own model), ``"indicial"`` or ``"quasi_steady"`` (see the module
            docstring); also passed to the AlphaTrack design unless ``alpha_options`` names it.
    """

    name = "lqr"

    def __init__(self, theta_weight_deg: float = 1.0, q_weight_deg_s: float = 10.0, h_weight_m: float = 3.0,
                 u_weight_ms: float = 2.0, integral_weight: float = 1.0, elevator_weight_deg: float = 3.0,
                 throttle_weight: float = 0.1, alpha_options: dict | None = None,
                 design_model: str | None = None) -> None:
        super().__init__()
        self.design_model = _check_design_model(design_model)
        self.alpha_options = {"design_model": design_model, **dict(alpha_options or {})}
        self._alpha: AlphaScheduledLQR | None = None
        self.w = dict(theta=math.radians(theta_weight_deg), q=math.radians(q_weight_deg_s), h=h_weight_m,
                      u=u_weight_ms, z=integral_weight, de=math.radians(elevator_weight_deg), thr=throttle_weight)
        self.K = None

    def reset(self, env, obs, info) -> None:
        super().reset(env, obs, info)
        u = self.env
        self.task = u.config.task
        self._alpha = None
        if self.task == "alpha":
            self._alpha = AlphaScheduledLQR(**self.alpha_options)
            self._alpha.reset(env, obs, info)
            self.K = self._alpha.K
            return
        self.dt = 1.0 / u.config.agent_rate
        self.n_act = int(u.action_space.shape[0])
        self.limit = float(u.elevator_limit)
        # at the episode's trim; frozen states (quasi-steady lags) left out
        lin, dynamic = u.linearisation(self.design_model)
        self.x_trim = lin.state.copy()
        self.u_trim = lin.control.copy()
        keep = [j for j in dynamic if j != IX]
        A = lin.A[np.ix_(keep, keep)]
        B = lin.B[keep]
        self.keep = keep
        yi = keep.index(ITH) if self.task == "pitch" else keep.index(IH)
        self.yi = yi
        n = len(keep)
        Aa = np.zeros((n + 1, n + 1))
        Aa[:n, :n] = A
        Aa[n, yi] = 1.0  # z' = y - y_ref
        use_thr = self.n_act > 1
        Ba = np.zeros((n + 1, 2 if use_thr else 1))
        Ba[:n] = B[:, :Ba.shape[1]]
        qd = np.full(n + 1, 1e-6)  # small weight on every state keeps the Riccati problem well posed
        qd[keep.index(IQ)] = 1.0 / self.w["q"] ** 2
        if self.task == "pitch":
            qd[keep.index(ITH)] = 1.0 / self.w["theta"] ** 2
            qd[n] = 1.0 / (self.w["z"] * math.radians(1.0)) ** 2
        else:
            qd[keep.index(IH)] = 1.0 / self.w["h"] ** 2
            qd[keep.index(IU)] = 1.0 / self.w["u"] ** 2
            qd[keep.index(ITH)] = 1.0 / (5.0 * self.w["theta"]) ** 2
            qd[n] = 1.0 / (self.w["z"] * 10.0) ** 2
        r = [1.0 / self.w["de"] ** 2] + ([1.0 / self.w["thr"] ** 2] if use_thr else [])
        Q = np.diag(qd)
        R = np.diag(r)
        P = scipy.linalg.solve_continuous_are(Aa, Ba, Q, R)
        self.K = np.linalg.solve(R, Ba.T @ P)
        self.closed_loop_eigenvalues = np.linalg.eigvals(Aa - Ba @ self.K)
        self._z = 0.0

    def __call__(self, obs, info=None) -> np.ndarray:
        if self._alpha is not None:
            return self._alpha(obs, info)
        u = self.env
        x = u.state
        ref = u.current_reference
        dx = (x - self.x_trim)[self.keep]
        if self.task == "pitch":
            y = x[ITH]
        else:
            y = x[IH]
        dx[self.yi] = y - ref
        self._z += (y - ref) * self.dt
        du = -self.K @ np.concatenate([dx, [self._z]])
        a = np.zeros(self.n_act, dtype=np.float32)
        de = self.u_trim[0] + du[0]
        a[0] = action_from_elevator(de, self.u_trim[0], self.limit)
        if self.n_act > 1:
            thr = self.u_trim[1] + du[1]
            a[1] = action_from_throttle(min(max(thr, 0.0), 1.0), self.u_trim[1])
        return a


def pull_up_point(alpha: float, airspeed: float, altitude: float, thrust: float, params, tables, n_lag: int,
                  de0: float = 0.0, tol: float = 1e-9, max_iter: int = 30):
    """Steady symmetric pull-up at angle of attack ``alpha`` [rad]: the state (level flight path, theta = alpha,
    ROM lags 0) and elevator [rad] for which q' = 0 and alpha' = 0, solved by Newton on (elevator, q) with a
    central-difference Jacobian of :func:`sdm_env.dynamics.core.derivatives`. Returns ``(state, de)``; raises
    ``RuntimeError`` if Newton does not converge."""
    x = np.zeros(N_RIGID + n_lag)
    x[IU] = airspeed * math.cos(alpha)
    x[IW] = airspeed * math.sin(alpha)
    x[ITH] = alpha
    x[IH] = altitude
    x[ITHRUST] = thrust
    z = np.array([de0, 0.0])

    def resid(zz):
        xx = x.copy()
        xx[IDE] = zz[0]
        xx[IQ] = zz[1]
        f = derivatives(xx, np.array([zz[0], 0.0]), params, tables)
        adot = (xx[IU] * f[IW] - xx[IW] * f[IU]) / airspeed**2
        return np.array([f[IQ], adot])

    for _ in range(max_iter):
        r = resid(z)
        if np.max(np.abs(r)) < tol:
            x[IDE] = z[0]
            x[IQ] = z[1]
            return x, float(z[0])
        J = np.empty((2, 2))
        for j, eps in enumerate((1e-6, 1e-6)):
            dz = np.zeros(2)
            dz[j] = eps
            J[:, j] = (resid(z + dz) - resid(z - dz)) / (2.0 * eps)
        step = np.linalg.solve(J, -r)
        z = z + step * min(1.0, 0.1 / max(abs(step[0]), 1e-300))
    raise RuntimeError(f"pull_up_point: no steady pull-up found at alpha {math.degrees(alpha):.2f} deg")


class AlphaScheduledLQR(Controller):
    """Gain-scheduled LQR for ``SDM/AlphaTrack-v0`` (see the module docstring).

    Args:
        alpha_weight_deg, q_weight_deg_s, integral_weight (deg s), elevator_weight_deg: Bryson scales of the alpha
            error, pitch rate, integral of the alpha error and elevator command.
        n_schedule: number of design points over alpha.
        rate_feedforward: fraction of the command's rate added to the pitch-rate reference (1 would be right if
            the flight path did not turn; the pull or push turns it, so half is used).
        design_model: ``None`` (the environment's own model), ``"indicial"`` or ``"quasi_steady"`` (module
            docstring): with ``"quasi_steady"`` the pull-ups are solved and linearised on the quasi-steady model
            and the ROM lags are not fed back.

    The scales were chosen on the sdm-f16 database (M 0.3-0.5, seeds 0-3): a tighter pitch-rate weight (3 deg/s
    against PitchTrack's 10) keeps the fast alpha swings from saturating the elevator (rate limit 60 deg/s) and
    overshooting out of the database's alpha range.
    """

    name = "lqr"

    def __init__(self, alpha_weight_deg: float = 1.5, q_weight_deg_s: float = 3.0, integral_weight: float = 2.0,
                 elevator_weight_deg: float = 3.0, n_schedule: int = 9, rate_feedforward: float = 0.5,
                 design_model: str | None = None) -> None:
        super().__init__()
        self.design_model = _check_design_model(design_model)
        self.rate_feedforward = float(rate_feedforward)
        self.scales = (math.radians(alpha_weight_deg), math.radians(q_weight_deg_s),
                       math.radians(integral_weight), math.radians(elevator_weight_deg))
        self.n_schedule = int(n_schedule)
        if self.n_schedule < 2:
            raise ValueError(f"n_schedule must be at least 2, got {n_schedule!r}")

    def reset(self, env, obs, info) -> None:
        super().reset(env, obs, info)
        u = self.env
        p = u.params
        self.dt = 1.0 / u.config.agent_rate
        self.n_act = int(u.action_space.shape[0])
        self.limit = float(u.elevator_limit)
        trim = u.trim_state
        self.V0 = float(trim["airspeed"])
        self.de_trim = float(trim["elevator"])
        self.thr_trim = float(trim["throttle"])
        x_trim = u.state
        a_trim = math.atan2(x_trim[IW], x_trim[IU])
        n_lag = p.aero.n_lag
        aircraft, rom = u.model_aircraft(self.design_model)
        lags = list(range(N_RIGID, N_RIGID + n_lag)) if rom else []
        self.keep = [IW, IQ, IDE] + lags
        margin = math.radians(1.0)
        lo = max(p.aero.alpha_min + margin, a_trim - math.radians(6.0))
        hi = p.aero.alpha_max - margin
        self.alphas = np.linspace(lo, hi, self.n_schedule)
        sa, sq, sz, sde = self.scales
        n = len(self.keep)
        Ks, ops, des = [], [], []
        de_guess = self.de_trim
        for a in self.alphas:
            x_op, de_op = pull_up_point(float(a), self.V0, float(trim["altitude"]), float(x_trim[ITHRUST]),
                                        aircraft, p.aero.tables, n_lag, de0=de_guess)
            de_guess = de_op
            lin = linearise(x_op, np.array([de_op, self.thr_trim]), aircraft, p.aero.tables)
            A = lin.A[np.ix_(self.keep, self.keep)]
            B = lin.B[self.keep, :1]
            Aa = np.zeros((n + 1, n + 1))
            Aa[:n, :n] = A
            Aa[n, 0] = math.cos(a) / self.V0  # z' = alpha - alpha_ref, d alpha = cos(alpha) dw / V
            Ba = np.vstack([B, [[0.0]]])
            qd = np.full(n + 1, 1e-6)
            qd[0] = (math.cos(a) / self.V0 / sa) ** 2  # the alpha error, through w
            qd[1] = 1.0 / sq**2
            qd[n] = 1.0 / sz**2
            P = scipy.linalg.solve_continuous_are(Aa, Ba, np.diag(qd), np.array([[1.0 / sde**2]]))
            Ks.append((Ba.T @ P)[0] * sde**2)
            ops.append(x_op[self.keep])
            des.append(de_op)
        self.K_table = np.array(Ks)
        self.op_table = np.array(ops)
        self.de_table = np.array(des)
        self.K = self.K_table[int(np.argmin(np.abs(self.alphas - a_trim)))]
        self.qbar0 = 0.5 * self.V0**2  # the density is taken as constant over an episode
        self._z = 0.0

    def _interp(self, table, a):
        return np.array([np.interp(a, self.alphas, table[:, j]) for j in range(table.shape[1])])

    def __call__(self, obs, info=None) -> np.ndarray:
        u = self.env
        x = u.state
        ref = u.reference
        k = min(u.step_index + 1, ref.shape[0] - 1)  # the command the next step is scored against
        a_ref = float(ref[k])
        a_rate = (float(ref[min(k + 1, ref.shape[0] - 1)]) - float(ref[k - 1])) / (2.0 * self.dt)
        alpha = math.atan2(x[IW], x[IU])
        V = math.hypot(x[IU], x[IW])
        K = self._interp(self.K_table, a_ref)
        op = self._interp(self.op_table, a_ref)
        de_ff = float(np.interp(a_ref, self.alphas, self.de_table))
        dx = x[self.keep] - op
        dx[0] = (alpha - a_ref) * self.V0 / math.cos(a_ref)  # the alpha error in the design's w units
        dx[1] -= self.rate_feedforward * a_rate  # a moving command needs more pitch rate (alpha' = q - gamma')
        z = self._z + (alpha - a_ref) * self.dt
        scale = self.qbar0 / max(0.5 * V * V, 0.25 * self.qbar0)
        de = de_ff - scale * float(K @ np.concatenate([dx, [z]]))
        if abs(de) < self.limit:
            self._z = z  # conditional integration: the integrator holds while the elevator command saturates
        a = np.zeros(self.n_act, dtype=np.float32)
        a[0] = action_from_elevator(de, self.de_trim, self.limit)
        if self.n_act > 1:
            a[1] = action_from_throttle(1.0, self.thr_trim)
        return a
