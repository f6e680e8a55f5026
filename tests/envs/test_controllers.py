"""Classical controllers fly the default profiles inside the envelope; the ``fly`` CLI reports them."""

import argparse
import json

import pytest

from sdm_env.envs.cli import fly_episode, register


@pytest.mark.parametrize("mach", [0.3, 0.5, 0.7])
def test_pid_tracks_default_pitch_profile_inside_envelope(mach):
    # Brief: the PID tracks PitchTrack's default profile at M 0.3, 0.5, 0.7 without leaving the envelope.
    # Bound: RMS error below 1 deg (measured 0.13 / 0.47 / 0.48 deg; the profile's RMS excursion is ~2 deg at
    # M 0.5-0.7 and is scaled to the alpha margin at M 0.3) and below half of the zero-controller error.
    s, _ = fly_episode("SDM/PitchTrack-v0", "pid", mach, seed=0)
    z, _ = fly_episode("SDM/PitchTrack-v0", "zero", mach, seed=0)
    assert s["terminated_reason"] is None and s["steps"] == 1000
    assert s["max_alpha_deg"] < s["alpha_limit_deg"]
    assert s["rms_error"] < 1.0
    assert s["rms_error"] < 0.5 * z["rms_error"]


@pytest.mark.parametrize("env_id, bound", [("SDM/PitchTrack-v0", 1.0), ("SDM/PlungeTrack-v0", 5.0)])
@pytest.mark.parametrize("controller", ["pid", "lqr"])
def test_controllers_both_tasks_mid_envelope(env_id, bound, controller):
    # M 0.6, quasi-steady aerodynamics (the indicial case is covered above): RMS error < 1 deg / 5 m
    # (measured PID 0.47 deg / 1.28 m, LQR 0.33 deg / 1.66 m)
    s, _ = fly_episode(env_id, controller, 0.6, seed=2, aero_model="quasi_steady")
    assert s["terminated_reason"] is None and s["steps"] == 1000
    assert s["rms_error"] < bound


def test_fly_cli_json(capsys, tmp_path):
    parser = argparse.ArgumentParser(prog="sdm-env")
    sub = parser.add_subparsers(dest="command", required=True)
    register(sub)
    png = tmp_path / "fly.png"
    args = parser.parse_args(["fly", "--env", "SDM/PitchTrack-v0", "--controller", "pid", "--mach", "0.5",
                              "--seed", "1", "--plot", str(png), "--json"])
    assert args.func(args) == 0
    out = json.loads(capsys.readouterr().out)
    for key in ("rms_error", "return", "steps", "terminated_reason"):
        assert key in out
    assert out["terminated_reason"] is None and out["steps"] == 1000 and out["rms_error"] < 1.0
    assert png.stat().st_size > 10_000


def test_random_controller_is_seeded():
    a, _ = fly_episode("SDM/PlungeTrack-v0", "random", 0.5, seed=3, episode_duration=1.0)
    b, _ = fly_episode("SDM/PlungeTrack-v0", "random", 0.5, seed=3, episode_duration=1.0)
    assert a["return"] == b["return"]


@pytest.mark.parametrize("env_id", ["SDM/PitchTrack-v0", "SDM/AlphaTrack-v0"])
def test_lqr_designed_on_quasi_steady_model_matches_the_quasi_steady_env(env_id):
    # A design on the quasi-steady linearisation of an indicial env must be the design a quasi-steady env makes
    # at the same trim: both trims are Newton-converged (residual 1e-10) on the same steady coefficients, so the
    # gains agree to the trim's accuracy (rtol 1e-6 allows the finite-difference Jacobians of the linearisation).
    import gymnasium as gym
    import numpy as np

    from sdm_env.controllers import LQRController
    from sdm_env.dynamics.core import N_RIGID

    gains = {}
    for aero, design in (("indicial", "quasi_steady"), ("quasi_steady", None)):
        env = gym.make(env_id, mach=0.4, aero_model=aero)
        obs, info = env.reset(seed=3)
        c = LQRController(design_model=design)
        c.reset(env, obs, info)
        gains[aero] = np.asarray(c.K, dtype=float)
        if aero == "indicial":
            assert all(j < N_RIGID for j in (c._alpha.keep if c._alpha is not None else c.keep))
            c.act(env, obs, info)  # flies on the indicial state without the lag states
        env.close()
    np.testing.assert_allclose(gains["indicial"], gains["quasi_steady"], rtol=1e-6, atol=1e-9)


def test_lqr_design_model_errors():
    import gymnasium as gym

    from sdm_env.controllers import LQRController

    with pytest.raises(ValueError, match="design_model"):
        LQRController(design_model="unsteady")
    env = gym.make("SDM/PitchTrack-v0", mach=0.4, aero_model="quasi_steady")
    obs, info = env.reset(seed=0)
    with pytest.raises(ValueError, match="aero_model='indicial'"):
        env.unwrapped.linearisation("indicial")
    with pytest.raises(ValueError, match="'indicial' needs an environment"):
        LQRController(design_model="indicial").reset(env, obs, info)
    env.close()
