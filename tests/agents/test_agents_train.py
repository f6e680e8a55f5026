"""agents/train.py end to end on SDM/PitchTrack-v0: the run folder, same-seed reproducibility, bad options."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("torch")
pytest.importorskip("stable_baselines3")
yaml = pytest.importorskip("yaml")

from agents import evaluate, train  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
ENV = "SDM/PitchTrack-v0"
# 2 s episodes (100 steps) so that a few thousand steps hold many episode ends and autoresets
ENV_OPTIONS = ["--env-option", "mach=0.5", "--env-option", "episode_duration=2.0"]
SMALL_PPO = ["--hyperparam", "n_envs=4", "--hyperparam", "n_steps=256", "--hyperparam", "batch_size=256",
             "--hyperparam", "n_epochs=2"]


def _train_argv(out, seed=0, steps=4096, extra=()):
    return ["--env", ENV, "--algo", "ppo", "--out", str(out), "--total-timesteps", str(steps), "--seed", str(seed),
            "--eval-episodes", "2", "--no-progress", *ENV_OPTIONS, *SMALL_PPO, *extra]


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    """One short PPO run (4096 steps, 4 copies), given a *relative* --out inside a temporary folder."""
    base = tmp_path_factory.mktemp("train")
    mp = pytest.MonkeyPatch()
    mp.chdir(base)
    try:
        assert train.main(_train_argv("run")) == 0
    finally:
        mp.undo()
    return base / "run"


def test_run_folder_holds_model_config_monitor_log_and_evaluation(run_dir):
    for name in ("model.zip", "config.yml", "progress.csv", "eval.json"):
        assert (run_dir / name).is_file(), name
    config = yaml.safe_load((run_dir / "config.yml").read_text())
    assert config["out_dir"] == str(run_dir) and run_dir.is_absolute()  # relative --out resolved
    assert config["env"] == ENV and config["algo"] == "ppo" and config["seed"] == 0
    assert config["env_options"] == {"mach": 0.5, "episode_duration": 2.0}
    assert config["hyperparams_source"]["sections"] == ["default", ENV]
    hp = config["hyperparams"]
    assert hp["n_steps"] == 256 and hp["n_envs"] == 4 and hp["gamma"] == 0.99  # override and YAML section
    assert config["vec_env"] == "dummy" and config["total_timesteps"] == 4096

    # monitor: every episode of every copy; 4096 steps / 100-step episodes -> ~40 ends (fewer if some terminate)
    files = sorted((run_dir / "monitor").glob("*.monitor.csv"))
    assert [f.name for f in files] == [f"{i}.monitor.csv" for i in range(4)]  # one per copy
    rows = [r for f in files for r in csv.DictReader(
        line for line in f.read_text().splitlines() if not line.startswith("#"))]
    assert 36 <= len(rows) <= 160, len(rows)
    assert all(int(r["l"]) <= 100 for r in rows) and sum(int(r["l"]) == 100 for r in rows) >= 1

    # the learning curve: one row per finished training episode, the same episodes as the monitor files
    curve = list(csv.DictReader((run_dir / "learning_curve.csv").read_text().splitlines()))
    assert len(curve) == len(rows)
    # (6 significant digits against the monitor's 6 decimals)
    assert sorted(float(c["return"]) for c in curve) == pytest.approx(sorted(float(r["r"]) for r in rows),
                                                                       rel=1e-5, abs=1e-5)
    steps = [int(c["timesteps"]) for c in curve]
    assert steps == sorted(steps) and 0 < steps[-1] <= 4096
    assert all(0.0 < float(c["rms_error"]) < 90.0 and float(c["rms_elevator_rate_deg_s"]) >= 0.0 for c in curve)
    assert {c["end"] for c in curve} <= {"truncated", "alpha", "mach_low", "mach_high", "altitude_low",
                                         "altitude_high", "non_finite"}

    progress = list(csv.DictReader((run_dir / "progress.csv").read_text().splitlines()))
    assert len(progress) == 4 and int(progress[-1]["time/total_timesteps"]) == 4096  # 4 updates of 4 x 256

    result = json.loads((run_dir / "eval.json").read_text())
    ev = result["evaluation"]
    assert result["training"]["total_timesteps"] == 4096
    assert ev["episodes_run"] == 2 and ev["rms_metric"] == "rms_error_deg"
    assert 0.0 < ev["mean_rms_tracking_error"] < 30.0
    assert sum(ev["termination_reasons"].values()) == 2
    assert -300.0 <= ev["mean_return"] <= 100.0 + 1e-9  # 100 steps, reward in [-1.6, 1] plus -100 at a termination


def test_evaluate_reproduces_the_final_evaluation_and_compares_with_baselines(run_dir, capsys):
    saved = json.loads((run_dir / "eval.json").read_text())["evaluation"]
    capsys.readouterr()
    assert evaluate.main(["--model", str(run_dir), "--episodes", "2", "--compare", "--json",
                          "--baselines", "pid", "zero"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert list(out) == ["ppo (run)", "pid", "zero"]
    model = out["ppo (run)"]
    assert model["env_options"] == {"mach": 0.5, "episode_duration": 2.0}  # taken from the run folder
    assert model["mean_return"] == pytest.approx(saved["mean_return"], rel=1e-9)  # same seeds, saved/loaded model
    assert model["mean_rms_tracking_error"] == pytest.approx(saved["mean_rms_tracking_error"], rel=1e-9)
    assert out["pid"]["mean_return"] != out["zero"]["mean_return"]


def _policy_params(run):
    from stable_baselines3 import PPO

    return {k: v.numpy().copy() for k, v in PPO.load(str(run / "model.zip"), device="cpu").policy.state_dict().items()}


def test_same_seed_gives_identical_parameters_and_another_seed_does_not(tmp_path):
    """Bit-identical parameters for the same seed, also across vec_env native/dummy (same trajectories)."""
    runs = (("a", 7, "native"), ("b", 7, "native"), ("c", 8, "native"), ("d", 7, "dummy"))
    for name, seed, vec in runs:
        extra = ["--eval-episodes", "0", "--vec-env", vec]
        assert train.main(_train_argv(tmp_path / name, seed=seed, steps=2048, extra=extra)) == 0
    a, b, c, d = (_policy_params(tmp_path / n) for n in "abcd")
    assert a.keys() == b.keys() == d.keys()
    for k in a:
        np.testing.assert_array_equal(a[k], b[k], err_msg=k)
        np.testing.assert_array_equal(a[k], d[k], err_msg=k)
    assert any(not np.array_equal(a[k], c[k]) for k in a)
    init = {k: v for k, v in a.items() if k.endswith("log_std")}
    assert init and all(not np.allclose(v, -1.0) for v in init.values())  # training moved the parameters at all


def test_misspelt_env_option_fails_naming_it_before_writing_anything(tmp_path, capsys):
    out = tmp_path / "never"
    with pytest.raises(SystemExit) as exc:
        train.main(_train_argv(out, extra=["--env-option", "machh=0.5"]))
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert "machh" in err and ENV in err
    assert not out.exists()
    with pytest.raises(SystemExit):
        evaluate.main(["--env", ENV, "--controller", "pid", "--env-option", "altitudee=3000"])
    assert "altitudee" in capsys.readouterr().err


def test_out_of_range_env_option_value_fails_naming_the_option(tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        train.main(_train_argv(tmp_path / "never", extra=["--env-option", "x_cg=0.9"]))
    assert exc.value.code == 2 and "x_cg" in capsys.readouterr().err


def test_command_line_script_reports_a_bad_option_in_one_line():
    proc = subprocess.run(
        [sys.executable, str(ROOT / "agents" / "train.py"), "--env", ENV, "--algo", "ppo", "--out", "unused",
         "--env-option", "aero_modle=\"quasi_steady\""],
        capture_output=True, text=True, timeout=120, cwd=ROOT, check=False,
    )
    assert proc.returncode == 2
    last = proc.stderr.strip().splitlines()[-1]
    assert last.startswith("agents/train.py: error:") and "aero_modle" in last
    assert "Traceback" not in proc.stderr
    assert not (ROOT / "unused").exists()


@pytest.mark.parametrize("algo", ["sac", "td3"])
def test_off_policy_algorithms_run_through_the_same_pipeline(algo, tmp_path):
    out = tmp_path / algo
    argv = ["--env", ENV, "--algo", algo, "--out", str(out), "--total-timesteps", "300", "--eval-episodes", "1",
            "--no-progress", "--hyperparam", "learning_starts=100", "--hyperparam", "batch_size=64", *ENV_OPTIONS]
    assert train.main(argv) == 0
    config = yaml.safe_load((out / "config.yml").read_text())
    assert config["algo"] == algo and config["vec_env"] == "dummy" and config["n_envs"] == 1
    assert config["hyperparams"]["gamma"] == 0.99 and config["hyperparams"]["learning_starts"] == 100
    ev = json.loads((out / "eval.json").read_text())
    assert ev["training"]["total_timesteps"] == 300 and ev["evaluation"]["episodes_run"] == 1
    assert list((out / "monitor").glob("0.monitor.csv"))


def test_observation_normalisation_is_saved_and_applied_at_evaluation(tmp_path, capsys):
    out = tmp_path / "norm"
    assert train.main(_train_argv(out, steps=2048, extra=["--hyperparam", "normalize=true"])) == 0
    assert (out / "vecnormalize.pkl").is_file()
    saved = json.loads((out / "eval.json").read_text())["evaluation"]["mean_return"]
    capsys.readouterr()
    assert evaluate.main(["--model", str(out), "--episodes", "2"]) == 0
    assert json.loads(capsys.readouterr().out)["mean_return"] == pytest.approx(saved, rel=1e-9)
    # without the statistics the same weights act differently: the normalisation is really applied
    policy, _ = evaluate.load_model(out)
    policy.obs_rms = None
    venv = evaluate.make_eval_env(ENV, {"mach": 0.5, "episode_duration": 2.0})
    raw = evaluate.run_episodes(policy, venv, n_episodes=2)["mean_return"]
    venv.close()
    assert raw != pytest.approx(saved, rel=1e-6)
