"""Command-line values, hyperparameter files and their translation into stable-baselines3 arguments."""

from __future__ import annotations

import pytest

pytest.importorskip("torch")
pytest.importorskip("stable_baselines3")
pytest.importorskip("yaml")

from agents import smoothness  # noqa: E402
from agents.common import (  # noqa: E402
    ALGOS,
    ConfigError,
    algo_kwargs,
    check_hyperparam_names,
    load_hyperparams,
    parse_key_values,
)


def test_env_option_values_are_json_when_they_parse():
    got = parse_key_values(
        ["mach=0.5", 'aero_model="quasi_steady"', "profile=steps", "altitude=[1000, 3000]", "observe_rom_states=true"]
    )
    assert got == {
        "mach": 0.5,
        "aero_model": "quasi_steady",
        "profile": "steps",
        "altitude": [1000, 3000],
        "observe_rom_states": True,
    }
    assert isinstance(got["mach"], float)


@pytest.mark.parametrize("items, needle", [(["mach0.5"], "KEY=VALUE"), (["=1"], "KEY=VALUE"),
                                           (["mach=0.4", "mach=0.6"], "given twice")])
def test_malformed_key_values_are_rejected(items, needle):
    with pytest.raises(ConfigError, match=needle):
        parse_key_values(items)


def test_env_section_updates_the_default_section(tmp_path):
    file = tmp_path / "ppo.yml"
    file.write_text("default:\n  n_envs: 8\n  gamma: 0.99\nSDM/PitchTrack-v0:\n  gamma: 0.98\n")
    hp, source = load_hyperparams("ppo", "SDM/PitchTrack-v0", file)
    assert hp == {"n_envs": 8, "gamma": 0.98}
    assert source["sections"] == ["default", "SDM/PitchTrack-v0"]
    hp, source = load_hyperparams("ppo", "Other-v0", file)
    assert hp == {"n_envs": 8, "gamma": 0.99} and source["sections"] == ["default"]
    file.write_text("SDM/PitchTrack-v0:\n  gamma: 0.98\n")
    with pytest.raises(ConfigError, match="no section for 'Other-v0'"):
        load_hyperparams("ppo", "Other-v0", file)


def test_declarative_values_become_sb3_objects():
    from stable_baselines3.common.noise import NormalActionNoise
    from torch import nn

    kw = algo_kwargs(
        "td3",
        {"n_envs": 1, "policy": "MlpPolicy", "learning_rate": {"schedule": "linear", "start": 1e-3, "end": 1e-4},
         "policy_kwargs": {"net_arch": [32], "activation_fn": "relu"}, "action_noise": {"sigma": 0.2},
         "train_freq": [2, "step"]},
        action_dim=2,
    )
    assert "n_envs" not in kw and "policy" not in kw  # consumed by the script
    assert kw["learning_rate"](1.0) == pytest.approx(1e-3) and kw["learning_rate"](0.0) == pytest.approx(1e-4)
    assert kw["policy_kwargs"]["activation_fn"] is nn.ReLU
    assert isinstance(kw["action_noise"], NormalActionNoise) and kw["action_noise"]._sigma.tolist() == [0.2, 0.2]
    assert kw["train_freq"] == (2, "step")


@pytest.mark.parametrize("hp, needle", [
    ({"n_stepz": 64}, "'n_stepz'"),
    ({"policy_kwargs": {"activation_fn": "nn.Tanh"}}, "activation_fn 'nn.Tanh'"),
    ({"learning_rate": {"schedule": "cosine", "start": 1, "end": 0}}, "unknown schedule 'cosine'"),
])
def test_bad_hyperparameters_fail_naming_the_entry(hp, needle):
    with pytest.raises(ConfigError, match=needle):
        algo_kwargs("ppo", hp, action_dim=1)


@pytest.mark.parametrize("algo", ALGOS)
@pytest.mark.parametrize("env_id", ["SDM/PitchTrack-v0", "SDM/PlungeTrack-v0"])
def test_shipped_hyperparameter_files_are_valid(algo, env_id):
    hp, source = load_hyperparams(algo, env_id)
    assert env_id in source["sections"], f"{algo}.yml has no section for {env_id}"
    check_hyperparam_names(algo, hp)
    kw = algo_kwargs(algo, hp, action_dim=2)
    smoothness.parse(hp.get("action_smoothness"), algo)  # raises on a bad or misplaced setting
    assert 0.9 < kw["gamma"] < 1.0
    assert hp["n_timesteps"] > 0 and hp["n_envs"] >= 1
