"""The shipped reference policies (agents/policies) load and still fly better than the built-in PID.

Each policy is flown on the model it was trained on (the ``aero_model`` of its ``config.yml``) at the middle of
its task's Mach range, on three seeded episodes that are also the first three of the README's evaluation (seeds
1000-1002), next to the PID on the same episodes. The checks are the acceptance of the shipped policies: a lower
mean RMS tracking error than the PID, no termination, and an RMS elevator rate at most 3x the PID's. A change in
the environment, the database or the ROM that the policies no longer fit fails here (then retrain:
``python agents/study.py train``).
"""

from __future__ import annotations

import json

import pytest

pytest.importorskip("stable_baselines3")
pytest.importorskip("yaml")

from agents.baselines import make_controller_policy  # noqa: E402
from agents.evaluate import load_model, main, make_eval_env, run_episodes  # noqa: E402
from agents.study import POLICY_DIR, SHIPPED_FILES, TASKS, policy_name  # noqa: E402

EPISODES = 3
SEED = 1000
POLICIES = [(task, aero) for task in TASKS for aero in ("indicial", "quasi_steady")]


@pytest.mark.parametrize("task,aero", POLICIES)
def test_shipped_policy_beats_pid(task, aero):
    folder = POLICY_DIR / policy_name(task, aero)
    for name in SHIPPED_FILES:
        assert (folder / name).is_file(), f"{folder / name} missing"
    assert not list(folder.glob("*.pkl")), "normalisation statistics must not ship as a pickle"
    policy, config = load_model(folder)
    env_id, machs = TASKS[task].env_id, TASKS[task].machs
    assert config["env"] == env_id
    assert config["env_options"].get("aero_model", "indicial") == aero
    mach = machs[len(machs) // 2]
    venv = make_eval_env(env_id, {**config["env_options"], "mach": mach})
    try:
        agent = run_episodes(policy, venv, EPISODES, SEED)
        pid = run_episodes(make_controller_policy("pid", venv), venv, EPISODES, SEED)
    finally:
        venv.close()
    assert agent["termination_reasons"] == {"truncated": EPISODES}, agent["termination_reasons"]
    assert agent["mean_rms_tracking_error"] < pid["mean_rms_tracking_error"], (
        agent["mean_rms_tracking_error"], pid["mean_rms_tracking_error"])
    rate, rate_pid = (r["metrics"]["rms_elevator_rate_deg_s"]["mean"] for r in (agent, pid))
    assert rate <= 3.0 * rate_pid, (rate, rate_pid)


def test_evaluate_cli_prints_the_acceptance_numbers(capsys):
    folder = POLICY_DIR / policy_name("pitchtrack", "indicial")
    assert main(["--model", str(folder), "--episodes", "1", "--json", "--env-option", "mach=0.5"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["mean_rms_tracking_error"] > 0.0
    assert out["termination_reasons"] == {"truncated": 1}
    assert out["env_options"]["mach"] == 0.5
