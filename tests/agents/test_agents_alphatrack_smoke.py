"""Smoke test: PPO, SAC and TD3 train on SDM/AlphaTrack-v0 through agents/train.py with the shipped YAML files.

Each algorithm runs a few thousand steps on 2 s episodes (100 steps, so that training crosses many episode ends
and autoresets) into ``tmp_path``; the check is on the run folder: the model loads and acts, its parameters are
not the untrained ones, the saved evaluation is finite and reproduced by ``evaluate.py``, and ``config.yml``
records the task. The shipped hyperparameters are used apart from the sizes that make the run short (networks,
batch, warm-up, rollout length), so a shipped setting that SB3 rejects or that breaks training fails here.
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("torch")
pytest.importorskip("stable_baselines3")
yaml = pytest.importorskip("yaml")

from agents import evaluate, train  # noqa: E402
from agents.common import algo_class, algo_kwargs  # noqa: E402

ENV = "SDM/AlphaTrack-v0"
ENV_OPTIONS = {"mach": 0.4, "episode_duration": 2.0}
SMALL_NET = '{"net_arch": [32, 32]}'
# per algorithm: steps and the size overrides (everything else comes from agents/hyperparams/<algo>.yml)
RUNS = {
    "ppo": (2048, {"n_envs": 2, "n_steps": 256, "batch_size": 128, "n_epochs": 2}),
    "sac": (1500, {"learning_starts": 500, "batch_size": 64}),
    "td3": (1500, {"learning_starts": 500, "batch_size": 64}),
}
EVAL_EPISODES = 2


def _argv(algo: str, out: Path) -> list[str]:
    steps, overrides = RUNS[algo]
    argv = ["--env", ENV, "--algo", algo, "--out", str(out), "--total-timesteps", str(steps), "--seed", "3",
            "--eval-episodes", str(EVAL_EPISODES), "--no-progress"]
    for key, value in ENV_OPTIONS.items():
        argv += ["--env-option", f"{key}={value}"]
    for key, value in overrides.items():
        argv += ["--hyperparam", f"{key}={value}"]
    return argv + ["--hyperparam", f"policy_kwargs={SMALL_NET}"]


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    base = tmp_path_factory.mktemp("alphatrack")
    for algo in RUNS:
        assert train.main(_argv(algo, base / algo)) == 0, algo
    return base


def _csv_rows(text: str) -> list[dict[str, str]]:
    return list(csv.DictReader(line for line in text.splitlines() if not line.startswith("#")))


@pytest.mark.parametrize("algo", list(RUNS))
def test_run_folder_records_the_task_and_a_finite_evaluation(runs, algo):
    out = runs / algo
    steps, overrides = RUNS[algo]
    config = yaml.safe_load((out / "config.yml").read_text())
    assert config["env"] == ENV and config["algo"] == algo
    assert config["env_options"] == ENV_OPTIONS and config["total_timesteps"] == steps
    assert config["hyperparams_source"]["sections"][0] == "default"
    for key, value in overrides.items():
        assert config["hyperparams"][key] == value, key

    result = json.loads((out / "eval.json").read_text())
    assert result["training"]["total_timesteps"] >= steps  # PPO rounds up to whole rollouts
    ev = result["evaluation"]
    assert ev["episodes_run"] == EVAL_EPISODES
    assert ev["rms_metric"] == "rms_error_deg"
    assert sum(ev["termination_reasons"].values()) == EVAL_EPISODES
    for key in ("mean_return", "std_return", "mean_rms_tracking_error"):
        assert math.isfinite(ev[key]), key
    assert all(math.isfinite(m["mean"]) for m in ev["metrics"].values())
    assert 0.0 < ev["mean_rms_tracking_error"] < 60.0  # alpha error in deg: inside the database's range
    assert ev["mean_return"] <= 100.0 + 1e-9  # 100 steps, tracking reward at most 1 per step

    # the monitor saw the training episodes: 100-step episodes (fewer steps where one terminated)
    rows = [r for f in sorted((out / "monitor").glob("*.monitor.csv")) for r in _csv_rows(f.read_text())]
    assert len(rows) >= steps // 100 // 2 and all(1 <= int(r["l"]) <= 100 for r in rows)
    # gradient updates happened (the losses are logged only once training has started)
    progress = _csv_rows((out / "progress.csv").read_text())
    loss_key = "train/loss" if algo == "ppo" else "train/actor_loss"
    assert any(r.get(loss_key) not in (None, "") and math.isfinite(float(r[loss_key])) for r in progress)


@pytest.mark.parametrize("algo", list(RUNS))
def test_saved_model_loads_acts_and_differs_from_its_initialisation(runs, algo):
    out = runs / algo
    cls = algo_class(algo)
    model = cls.load(str(out / "model.zip"), device="cpu")
    obs = np.zeros((1, *model.observation_space.shape), dtype=np.float32)
    action, _ = model.predict(obs, deterministic=True)
    assert action.shape == (1, 1) and np.all(np.isfinite(action)) and np.all(np.abs(action) <= 1.0)

    # the same constructor (same seed and hyperparameters) before learning gives the run's initial weights (two
    # such models agree exactly); training moved the actor's weights away from them
    config = yaml.safe_load((out / "config.yml").read_text())
    kwargs = algo_kwargs(algo, config["hyperparams"], 1)
    venv = evaluate.make_eval_env(ENV, ENV_OPTIONS)
    try:
        initial, twin = (cls(config["policy"], venv, seed=config["seed"], device="cpu", **kwargs).policy.state_dict()
                         for _ in range(2))
    finally:
        venv.close()
    trained = model.policy.state_dict()
    assert trained.keys() == initial.keys()
    actor = [k for k in trained if k.startswith(("actor.", "mlp_extractor.policy_net", "action_net"))]
    assert actor
    for k in actor:
        np.testing.assert_array_equal(initial[k].numpy(), twin[k].numpy(), err_msg=k)
    assert any(not np.allclose(trained[k].numpy(), initial[k].numpy()) for k in actor)


@pytest.mark.parametrize("algo", list(RUNS))
def test_evaluate_reproduces_the_saved_evaluation(runs, algo, capsys):
    out = runs / algo
    saved = json.loads((out / "eval.json").read_text())["evaluation"]
    capsys.readouterr()
    assert evaluate.main(["--model", str(out), "--episodes", str(EVAL_EPISODES)]) == 0
    again = json.loads(capsys.readouterr().out)
    assert again["env"] == ENV and again["env_options"] == ENV_OPTIONS
    assert again["mean_return"] == pytest.approx(saved["mean_return"], rel=1e-9)
    assert again["mean_rms_tracking_error"] == pytest.approx(saved["mean_rms_tracking_error"], rel=1e-9)
