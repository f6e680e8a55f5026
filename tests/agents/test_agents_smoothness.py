"""agents/smoothness.py: the CAPS action-smoothness terms of the SAC/TD3 actor update."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("torch")
pytest.importorskip("stable_baselines3")

from agents import smoothness  # noqa: E402
from agents.common import ConfigError  # noqa: E402


@pytest.mark.parametrize(
    ("spec", "algo", "needle"),
    [
        ({"temporal": 1.0, "spatail": 1.0}, "sac", "spatail"),
        ({"temporal": -1.0}, "sac", "action_smoothness.temporal"),
        ({"temporal": "1"}, "td3", "action_smoothness.temporal"),
        ({"spatial": 1.0, "sigma": 0.0}, "sac", "action_smoothness.sigma"),
        ({"temporal": 1.0}, "ppo", "ppo"),
        ([1.0], "sac", "action_smoothness"),
    ],
)
def test_bad_settings_fail_naming_the_entry(spec, algo, needle):
    with pytest.raises(ConfigError, match=needle):
        smoothness.parse(spec, algo)


def test_off_and_defaults():
    assert smoothness.parse(None, "ppo") is None and smoothness.parse(False, "sac") is None
    assert smoothness.parse({"temporal": 0.0}, "ppo") is None  # all weights zero: nothing to attach
    assert smoothness.parse({"temporal": 2}, "td3") == {"temporal": 2.0, "spatial": 0.0, "sigma": 0.05}


def _model(algo, seed=0):
    import gymnasium as gym
    from stable_baselines3 import SAC, TD3

    cls = {"sac": SAC, "td3": TD3}[algo]
    env = gym.make("Pendulum-v1")
    return cls("MlpPolicy", env, seed=seed, learning_starts=200, batch_size=64, device="cpu",
               policy_kwargs={"net_arch": [32, 32]})


@pytest.mark.parametrize("algo", ["sac", "td3"])
def test_loss_is_the_mean_distance_of_the_deterministic_actions(algo):
    """Temporal term against the model's own ``predict`` (numpy, an independent path through SB3)."""
    import torch as th

    model = _model(algo)
    rng = np.random.default_rng(0)
    obs = rng.uniform(-1, 1, (16, 3)).astype(np.float32)
    nxt = rng.uniform(-1, 1, (16, 3)).astype(np.float32)
    a, _ = model.predict(obs, deterministic=True)
    b, _ = model.predict(nxt, deterministic=True)
    # predict rescales from [-1, 1] to Pendulum's [-2, 2]; the loss is in the actor's own [-1, 1] units
    expected = 0.7 * np.mean(np.linalg.norm((a - b) / 2.0, axis=-1))
    with th.no_grad():
        got = smoothness.smoothness_loss(model, th.as_tensor(obs), th.as_tensor(nxt),
                                         {"temporal": 0.7, "spatial": 0.0, "sigma": 0.05})
    assert float(got) == pytest.approx(expected, rel=1e-5)
    with th.no_grad():  # spatial term alone with sigma 0: identical states, zero distance
        zero = smoothness.smoothness_loss(model, th.as_tensor(obs), th.as_tensor(nxt),
                                          {"temporal": 0.0, "spatial": 1.0, "sigma": 0.0})
    assert float(zero) == 0.0


@pytest.mark.parametrize("algo", ["sac", "td3"])
def test_attached_terms_make_the_trained_actor_smoother(algo):
    """Same seed, same data collection start: with a large temporal weight the actor's action changes between
    consecutive replay states end up far smaller than without it (the regulariser really enters the update)."""
    import torch as th

    def temporal_distance(model):
        n = model.replay_buffer.size()
        obs = th.as_tensor(model.replay_buffer.observations[:n, 0])
        nxt = th.as_tensor(model.replay_buffer.next_observations[:n, 0])
        with th.no_grad():
            return float(smoothness.smoothness_loss(model, obs, nxt, {"temporal": 1.0, "spatial": 0.0, "sigma": 0.0}))

    plain = _model(algo)
    plain.learn(600)
    smooth = _model(algo)
    smoothness.attach(smooth, {"temporal": 50.0, "spatial": 0.0, "sigma": 0.05})
    smooth.learn(600)
    d_plain, d_smooth = temporal_distance(plain), temporal_distance(smooth)
    assert d_plain > 0.0
    assert d_smooth < 0.5 * d_plain, (d_smooth, d_plain)
