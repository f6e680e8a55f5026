"""Stateful Gymnasium environments ``SDM/PitchTrack-v0``, ``SDM/PlungeTrack-v0`` and ``SDM/AlphaTrack-v0``.

Thin wrappers over :mod:`sdm_env.envs.functional`: they hold the batch-of-one :class:`TaskState`, the RNG and the
preallocated buffers, and call the fused compiled step once per ``step``. The user manual of each environment is
its class docstring (the same text as ``docs/envs.md``).
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np

from sdm_env.dynamics.core import AERO_MODELS, IDE, IH, ITH, ITHRUST, IU, IW, IX, N_RIGID
from sdm_env.envs import functional as F
from sdm_env.envs.config import TrackingConfig, make_config

__all__ = ["AlphaTrackEnv", "PitchTrackEnv", "PlungeTrackEnv", "TrackingEnv"]

_REASONS = F.TERMINATION_REASONS
_I_ERROR = F.MEM.index("error")  # the step kernel stores the current tracking error there
_TERM_NAMES = ("tracking", "control_effort", "control_rate", "termination")


class TrackingEnv(gym.Env):
    """Common implementation of the tracking tasks (see :class:`PitchTrackEnv` and :class:`PlungeTrackEnv`)."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 50}
    task = "pitch"

    def __init__(self, render_mode: str | None = None, config: TrackingConfig | dict | None = None, **options: Any):
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be None or one of {self.metadata['render_modes']}, got {render_mode!r}")
        self.render_mode = render_mode
        self.config = make_config(self.task, config, **options)
        self.params = F.make_params(self.config)
        p = self.params
        self.metadata = dict(self.metadata, render_fps=int(round(self.config.agent_rate)))
        self.observation_space = gym.spaces.Box(-1.0, 1.0, shape=(p.n_obs,), dtype=np.float32)
        self.action_space = gym.spaces.Box(-1.0, 1.0, shape=(p.n_act,), dtype=np.float32)
        self._n_act = p.n_act
        self._max_steps = self.config.max_episode_steps
        self._act = np.zeros((1, 2))
        self._obs = np.zeros((1, p.n_obs), dtype=np.float32)
        self._rew = np.zeros(1)
        self._reason = np.zeros(1, dtype=np.int64)
        self._terms = np.zeros((1, 4))
        self._state: F.TaskState | None = None
        self._episode_config = self.config
        self._history: list | None = None
        self._done = False

    # ------------------------------------------------------------------ gymnasium API
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        cfg = self.config.with_episode_options(options)  # options validated before the generator is reseeded
        if cfg is not self.config:
            F.check_mach_range(cfg.mach, self.params.aero, "reset option")
            F.check_flyable(cfg, self.params, "reset option")
        super().reset(seed=seed)
        self._episode_config = cfg
        self._noise = cfg.sensor_noise
        self._state = F.initial([self.np_random], self.params, cfg)
        self._trim_x = self._state.x[0].copy()
        self._arrays = F.step_arrays(self._state, self._act, self.params, self._obs, self._rew, self._reason,
                                     self._terms)
        self._turbulent = self._state.gust_model[0] is not None
        F.observe_inplace(self._state, self.params, self._obs)
        self._done = False
        obs = self._noisy(self._obs[0].copy())
        if self.render_mode == "rgb_array":
            self._history = [self._snapshot()]
        return obs, self._reset_info()

    def step(self, action):
        if self._state is None:
            raise gym.error.ResetNeeded("call reset() before step()")
        if self._done:
            raise gym.error.ResetNeeded("the episode has ended (terminated or truncated): call reset() before step()")
        a = np.asarray(action, dtype=np.float64)
        if a.size != self._n_act:
            raise ValueError(f"action must have shape ({self._n_act},), got {np.shape(action)}")
        self._act[0, :self._n_act] = a.reshape(-1)
        if self._turbulent:
            # validated before the gust generator advances (without turbulence the kernel checks before any change)
            if not np.all(np.isfinite(a)):
                raise ValueError(f"action contains NaN or infinite values: {action!r}")
            F.advance_gusts(self._state, [self.np_random])
        if not F.step_serial(*self._arrays):
            raise ValueError(f"action contains NaN or infinite values: {action!r}")
        obs = self._obs[0].copy()
        if self._noise > 0.0:
            obs = self._noisy(obs)
        code = int(self._reason[0])
        k = int(self._state.k[0])
        terminated = code != 0
        truncated = k >= self._max_steps
        self._done = terminated or truncated
        t = self._terms[0]
        info = {
            "rewards": {"tracking": float(t[0]), "control_effort": float(t[1]), "control_rate": float(t[2]),
                        "termination": float(t[3])},
            "tracking_error": float(self._state.mem[0, _I_ERROR]),
            "time": k / self.config.agent_rate,
            "terminated_reason": _REASONS[code],
        }
        if terminated or truncated:
            info["episode_metrics"] = F.episode_metrics(self._state.mem[0], self.params)
        if self._history is not None:
            self._history.append(self._snapshot())
        return obs, float(self._rew[0]), terminated, truncated, info

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        from sdm_env.envs.render import render_history

        return render_history(self._history or [], self.task, self.params)

    def close(self):
        self._history = None

    # ------------------------------------------------------------------ helpers
    def _noisy(self, obs):
        if self._noise > 0.0:
            obs = obs + (self._noise * self.np_random.standard_normal(obs.shape)).astype(np.float32)
            np.clip(obs, -1.0, 1.0, out=obs)
        return obs

    def _reset_info(self) -> dict:
        s = self._state
        ep = F.EP.unpack(s.ep[0])
        return {
            "mach": float(F.mach_of(s, self.params)[0]),
            "altitude": ep["altitude"],
            "trim_alpha": float(math.atan2(s.x[0, IW], s.x[0, IU])),
            "trim_elevator": ep["elevator"],
            "trim_throttle": ep["throttle"],
            "terminated_reason": None,
        }

    def _snapshot(self):
        return self.flight_data()

    def flight_data(self) -> dict:
        """The current flight as named values: ``t`` [s], ``ref`` (reference, rad or m), ``y`` (tracked output:
        pitch attitude [rad], altitude [m] or angle of attack [rad]),
        ``alpha`` [rad] and ``mach`` (air-relative), ``de`` (elevator) [rad], ``throttle`` (thrust / T_max at the
        episode's start altitude, as in the observation), ``x``, ``h`` [m], ``theta`` (pitch attitude) [rad],
        ``airspeed`` (inertial speed in the body plane) [m/s]."""
        if self._state is None:
            raise gym.error.ResetNeeded("call reset() before flight_data()")
        s = self._state
        x = s.x[0]
        air = F.mach_of(s, self.params)[0], F.alpha_of(s, self.params)[0]
        y = {"pitch": x[ITH], "plunge": x[IH], "alpha": air[1]}[self.task]
        return {"t": self.step_index / self.config.agent_rate, "ref": self.current_reference,
                "y": float(y), "alpha": float(air[1]), "de": float(x[IDE]),
                "throttle": float(x[ITHRUST] / F.EP.get(s.ep[0], "thrust_max")), "mach": float(air[0]),
                "x": float(x[IX]), "h": float(x[IH]), "theta": float(x[ITH]),
                "airspeed": float(math.hypot(x[IU], x[IW]))}

    @property
    def state(self) -> np.ndarray:
        """Copy of the physical state vector (8 + n_lag,) (layout in :mod:`sdm_env.dynamics.core`)."""
        return self._state.x[0].copy()

    @property
    def reference(self) -> np.ndarray:
        """Copy of the episode's reference profile (pitch attitude [rad], altitude [m] or angle of attack [rad] per
        agent step)."""
        return self._state.ref[0].copy()

    @property
    def trim_state(self):
        """Trim values of the episode: airspeed [m/s], throttle, elevator [rad], altitude [m], pitch [rad]."""
        ep = F.EP.unpack(self._state.ep[0])
        return {"airspeed": ep["airspeed"], "throttle": ep["throttle"], "elevator": ep["elevator"],
                "altitude": ep["altitude"], "theta": ep["theta"]}

    @property
    def step_index(self) -> int:
        """Agent steps taken in the current episode."""
        return int(self._state.k[0])

    @property
    def current_reference(self) -> float:
        """The reference (pitch attitude [rad], altitude [m] or angle of attack [rad]) at the current step."""
        ref = self._state.ref[0]
        return float(ref[min(self.step_index, ref.shape[0] - 1)])

    @property
    def observation_description(self) -> list[dict]:
        """Per observation entry: ``name``, ``unit`` and ``physical = offset + scale * observation``
        (:func:`sdm_env.envs.packing.observation_description`); ``preview_time`` [s] is :attr:`preview_time`."""
        return F.observation_description(self.params)

    @property
    def preview_time(self) -> float:
        """Horizon of the observation's reference preview [s]."""
        return self.params.preview_time

    @property
    def elevator_limit(self) -> float:
        """Elevator position limit [rad] (action +-1 maps to +-this limit)."""
        return float(self.params.aircraft.actuator_limit)

    def model_aircraft(self, aero_model: str | None = None):
        """The aircraft parameters of ``aero_model`` (``None``: the model this environment flies, or
        ``"indicial"`` / ``"quasi_steady"``) with this environment's database, and whether its ROM lag states
        are dynamic (``True`` for the indicial model). ``"indicial"`` needs an environment that flies it."""
        import dataclasses

        model = self.config.aero_model if aero_model is None else aero_model
        if model not in AERO_MODELS:
            raise ValueError(f"aero_model must be None or one of {AERO_MODELS}, got {aero_model!r}")
        if model == "indicial" and self.config.aero_model != "indicial":
            raise ValueError("aero_model='indicial' needs an environment that flies the indicial model (the "
                             "quasi-steady one has no lag dynamics)")
        aircraft = self.params.aircraft
        if model != aircraft.aero_model:
            aircraft = dataclasses.replace(aircraft, aero_model=model)
        return aircraft, model == "indicial"

    def linearisation(self, aero_model: str | None = None):
        """The linear model (:class:`sdm_env.dynamics.trim.LinearModel`) of the aircraft at the episode's trim,
        with ``dynamic_states``: the indices of the states that evolve (the ROM lag states are frozen with
        ``aero_model="quasi_steady"``).

        ``aero_model``: ``None`` (the model this environment flies) or ``"quasi_steady"``: the quasi-steady model at
        the same trim, e.g. to design a controller without the unsteady aerodynamics and fly it on them
        (:meth:`model_aircraft`)."""
        from sdm_env.dynamics.trim import linearise

        if self._state is None:
            raise RuntimeError("call reset() before linearisation()")
        aircraft, rom = self.model_aircraft(aero_model)
        x0 = self._trim_x.copy()
        ep = F.EP.unpack(self._state.ep[0])
        lin = linearise(x0, np.array([ep["elevator"], ep["throttle"]]), aircraft, self.params.aero.tables)
        n_dyn = x0.size if rom else N_RIGID
        return lin, tuple(range(n_dyn))


_MANUAL_COMMON = """
    ## Starting state

    Trimmed steady level flight at the episode's Mach number (sampled uniformly from ``mach``, default
    [0.3, 0.7]) and altitude (default 300 m): angle of attack, elevator, thrust and the ROM lag states solved by
    Newton on the full model (residual <= 1e-10). All memory (ROM lags, actuator, engine, auto-throttle integrator,
    gust filter, previous action, metrics) is cleared at reset. Profiles are drawn from the env's ``np_random``
    at reset, so ``reset(seed=s)`` reproduces the episode exactly.

    ## Episode end

    *Termination* (``info["terminated_reason"]``): ``"alpha"`` when alpha leaves the database's valid alpha range (±max for a mirrored database);
    ``"mach_low"`` / ``"mach_high"`` when Mach leaves the database Mach range by more than ``mach_margin`` (0.05);
    ``"altitude_low"`` / ``"altitude_high"`` outside [``min_altitude``, ``max_altitude``] (100 m, 15,000 m);
    ``"non_finite"`` for a NaN/inf state. The termination step carries the ``termination`` reward term.
    *Truncation*: after ``episode_duration * agent_rate`` steps (default 20 s at 50 Hz = 1,000 steps; also the
    registered ``max_episode_steps``). The final step's ``info["episode_metrics"]`` holds the RMS and maximum
    tracking error, the overshoot (largest excursion of the response beyond the reference in the direction the
    reference last moved), the RMS elevator rate [deg/s], the mean control effort and rate, ``max_alpha_deg``
    (the largest angle of attack flown) and ``min_mach`` (the lowest Mach number flown).

    ## Rewards

    Named terms (``info["rewards"]``), weights of the same names in ``reward_weights``:
    ``reward = w_tracking * exp(-(e/tracking_scale)^2) - w_control_effort * mean(a^2)
    - w_control_rate * mean((a - a_prev)^2) - w_termination * [terminated]``
    with defaults 1, 0.05, 0.5, 100; e is the tracking error in {units}.

    ## Arguments

    ``gym.make(ID, render_mode=None | "rgb_array", **options)``; every option is a field of
    :class:`sdm_env.envs.config.TrackingConfig` (an unknown key raises ``TypeError`` naming it, an out-of-range value
    ``ValueError``): ``mach``, ``altitude``, ``aero_model`` ("indicial" | "quasi_steady"), ``database``,
    ``agent_rate`` (50 Hz), ``sim_rate`` (50 Hz), ``episode_duration`` (20 s), ``turbulence``
    ("none" | "light" | "moderate" | "severe", Dryden MIL-F-8785C), ``sensor_noise``, ``x_cg`` (0.35),
    ``throttle_mode``, ``profile``, ``pitch_amplitude_deg``, ``plunge_amplitude``, ``profile_segment``,
    ``profile_smoothing``, ``reward_weights``, ``tracking_scale``, ``observe_rom_states``, ``mach_margin``,
    ``min_altitude``, ``max_altitude``. Per episode, ``reset(options={...})`` accepts ``mach``, ``altitude``,
    ``turbulence``, ``sensor_noise`` and the profile options.

    NaN or infinite actions raise ``ValueError`` before anything changes (state, gust generator); finite
    actions outside [-1, 1] are clipped. After an episode ends (terminated or truncated) ``step`` raises
    ``gymnasium.error.ResetNeeded`` until ``reset``. Options may be Python or numpy scalars. Construction (and a
    ``reset`` with ``mach`` / ``altitude`` options) checks that the aircraft trims on a 5 x 5 grid over the
    (Mach, altitude) box the options span and raises ``ValueError`` naming both options otherwise (with the
    shipped database the heavy F-16 trims at M 0.3 up to about 8.5 km, at M >= 0.55 up to 12 km).

    ## Version history

    * v0: initial version. Later, without a version bump (same ids, same spaces and rewards): `step` after the end of an
      episode raises `ResetNeeded`; untrimmable (Mach, altitude) boxes are rejected at construction; alpha terminates at
      both ends of a signed database range; Pillow rendering; the database behind the default id was rebuilt; the
      episode metrics gained ``max_alpha_deg`` and ``min_mach``; on a signed database the references are also scaled
      to the margin to alpha_min.
"""

_OBS_TABLE = """
    ## Observation space

    ``Box(-1, 1, (11 [+ n_lag],), float32)``; each entry is scaled and clipped to [-1, 1]:

    | idx | observation | scaling |
    |-----|-------------|---------|
    | 0 | tracking error, reference minus response | {err} |
    | 1 | reference excursion from its start value | {ref} |
    | 2 | reference change over the next 0.5 s (preview) | {prev} |
    | 3 | pitch attitude theta | / 45 deg |
    | 4 | pitch rate q | / 30 deg/s |
    | 5 | angle of attack alpha | / database alpha max (10 deg for the shipped sdm-uvlm) |
    | 6 | climb rate h_dot | / 50 m/s |
    | 7 | airspeed change from trim | / (0.2 V_trim) |
    | 8 | Mach number | (M - 0.5) / 0.3 |
    | 9 | elevator deflection (actuator output) | / 25 deg |
    | 10 | thrust | 2 T / T_max(h) - 1 |
    | 11.. | ROM lag states (only with ``observe_rom_states=True``) | tanh(lag / 0.1) |

    With ``sensor_noise = s`` Gaussian noise of standard deviation s is added to the scaled entries before clipping.
"""


class PitchTrackEnv(TrackingEnv):
    __doc__ = """Pitch-attitude tracking with an F-16-like fighter (``SDM/PitchTrack-v0``).

    ## Description

    Longitudinal flight (body-axis u, w, q, theta, x, h) of the Standard Dynamics Model fighter: full-scale F-16
    mass and inertia (9,295 kg, 75,674 kg m^2), cg 0.35 cbar, elevator servo 20.2 rad/s with 60 deg/s and 25 deg
    limits, F100-class engine with 1 s spool lag, ISA atmosphere, and unsteady lift and pitching moment from the
    indicial-function reduced-order model (or its quasi-steady limit). The agent must make the pitch attitude
    follow a command profile of smoothed steps, doublets and ramps of up to ``pitch_amplitude_deg`` (4 deg) about
    the trim attitude. The nose-up part of each episode's profile is scaled to at most half of the trim
    angle-of-attack margin (alpha_max - alpha_trim), so that a good controller can stay in the database's alpha
    range (at M 0.3 and 300 m the trim alpha is 7.9 deg against 10 deg: excursions of about 1 deg). An
    auto-throttle (PI on airspeed, gains 5 and 0.5 1/s) holds the trim airspeed unless ``throttle_mode="agent"``.

    ## Action space

    ``Box(-1, 1, (1,), float32)`` (``(2,)`` with ``throttle_mode="agent"``):

    | idx | action | mapping |
    |-----|--------|---------|
    | 0 | elevator command | piecewise linear, -1 -> -25 deg, 0 -> trim elevator, +1 -> +25 deg (trailing edge down) |
    | 1 | throttle (agent mode) | piecewise linear, -1 -> 0, 0 -> trim throttle, +1 -> 1 |
""" + _OBS_TABLE.format(err="/ 10 deg", ref="/ 20 deg", prev="/ 10 deg") + _MANUAL_COMMON.replace(
        "{units}", "deg (tracking_scale default 2 deg)")
    task = "pitch"


class PlungeTrackEnv(TrackingEnv):
    __doc__ = """Altitude (plunge) tracking with an F-16-like fighter (``SDM/PlungeTrack-v0``).

    ## Description

    The same aircraft model as ``SDM/PitchTrack-v0``. The agent must make the altitude follow a command profile
    of climbs and descents (3-6 m/s) and sinusoidal plunges (period 8-14 s) within ``plunge_amplitude`` (40 m) of
    the start altitude, using elevator and throttle. Each episode's profile is scaled so that its vertical
    acceleration needs at most 30 % of the load-factor margin to alpha_max, (C_L(alpha_max) - C_L,trim)/C_L,trim.

    ## Action space

    ``Box(-1, 1, (2,), float32)``:

    | idx | action | mapping |
    |-----|--------|---------|
    | 0 | elevator command | piecewise linear, -1 -> -25 deg, 0 -> trim elevator, +1 -> +25 deg |
    | 1 | throttle | piecewise linear, -1 -> 0, 0 -> trim throttle, +1 -> 1 |
""" + _OBS_TABLE.format(err="/ 100 m", ref="/ 200 m", prev="/ 50 m") + _MANUAL_COMMON.replace(
        "{units}", "m (tracking_scale default 10 m)")
    task = "plunge"


class AlphaTrackEnv(TrackingEnv):
    __doc__ = """Angle-of-attack capture with an F-16-like fighter (``SDM/AlphaTrack-v0``).

    ## Description

    The same aircraft model as ``SDM/PitchTrack-v0``. The agent must make the (air-relative) angle of attack
    follow a command of high-alpha captures and low-alpha recoveries. After 1 s at the trim alpha the command
    goes up to a capture level (the first of each episode to 85-100 % of the way from trim to the ceiling, later
    ones to 1/3-1 of it), holds it for ``alpha_hold`` (1.5-3 s), comes down to a recovery level and holds it, and
    so on. Each transition is a step (smoothed by the reference filter, ``profile_smoothing`` 0.25 s) or a ramp at
    10-20 deg/s (``profile`` "steps", "ramps" or "mixed"). The ceiling is the smaller of ``alpha_amplitude_deg``
    (25 deg) and trim + 85 % of the margin to the database's alpha_max (the rest is room for overshoot); the floor
    is trim - 60 % of the margin to alpha_min. A high-alpha hold is a hard pull (25 deg at M 0.4 and 1 km: about 5 g,
    drag about 160 kN against 69 kN of full thrust, on sdm-f16), so the speed bleeds and the flight path turns up. Each recovery is therefore sized
    to undo it: its level makes the lift deficit below the trim lift over the recovery (a duration drawn from
    ``profile_segment``, 2.5-5 s) cancel the lift excess of the capture, sum (C_L(cmd) - C_L,trim) dt = 0 with the
    quasi-steady C_L(alpha) at the episode's Mach number; where that level would lie below the floor the recovery
    is held at the floor for longer. The load factor above 1 g then has its counterpart below 1 g, and the flight
    path comes back toward level (a recovery is typically a 0 to -1 g push at a few degrees of negative alpha).
    The auto-throttle (PI on the trim airspeed, as PitchTrack) goes to full power while the command, now or 0.5 s
    ahead, is more than 2 deg above the trim alpha; below the trim airspeed it stays at full power through the
    recoveries. Default conditions: M 0.3-0.5 at 1,000 m. The episode terminates like the other tasks' (below),
    which on this task matters most at the database's alpha range (an overshoot beyond alpha_max or below
    alpha_min) and at its lowest Mach number less ``mach_margin`` (M 0.15 for a database starting at M 0.2).

    ## Action space

    ``Box(-1, 1, (1,), float32)`` (``(2,)`` with ``throttle_mode="agent"``):

    | idx | action | mapping |
    |-----|--------|---------|
    | 0 | elevator command | piecewise linear, -1 -> -25 deg, 0 -> trim elevator, +1 -> +25 deg (trailing edge down) |
    | 1 | throttle (agent mode) | piecewise linear, -1 -> 0, 0 -> trim throttle, +1 -> 1 |
""" + _OBS_TABLE.format(err="/ 10 deg", ref="/ 30 deg (from the trim alpha)", prev="/ 10 deg") + (
        _MANUAL_COMMON.replace("{units}", "deg (tracking_scale default 2 deg)")
        .replace("(sampled uniformly from ``mach``, default\n    [0.3, 0.7]) and altitude (default 300 m)",
                 "(sampled uniformly from ``mach``, default\n    [0.3, 0.5]) and altitude (default 1,000 m)")
        .replace("``min_altitude``, ``max_altitude``. Per episode",
                 "``min_altitude``, ``max_altitude``, ``alpha_amplitude_deg``, ``alpha_hold``. Per episode")
        .split("    ## Version history")[0] + "    ## Version history\n\n    * v0: initial version.\n")
    task = "alpha"
