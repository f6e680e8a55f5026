"""How much does unsteady aerodynamics change what a controller must do? Train, evaluate and plot.

One command regenerates the study's tables and figures from the shipped policies (``agents/policies``)::

    python agents/study.py report --out docs/study                  # ~15 min on 2 cores (20 episodes per cell)

and one retrains every policy of it first (PPO, three tasks, trained on the indicial and on the quasi-steady model
with three seeds each; seed 0 of each is shipped, the further indicial seeds go to ``policies/seeds``)::

    python agents/study.py train --runs runs/study --qs-seeds 0 1 2 # ~50 min on 2 cores
    python agents/study.py report --out docs/study

What ``report`` measures, for every task, Mach number of the task's range and flown model (``indicial`` /
``quasi_steady``), on the same seeded episodes (seeds 1000, 1001, ...; what ``agents/evaluate.py`` uses):

- ``ppo``: the shipped policy trained on the indicial model (``agents/policies/<task>-ppo``);
- ``ppo-qs``: the same algorithm, budget and seed trained on the quasi-steady model (``<task>-ppo-qs``);
- ``pid``: the built-in PID (fixed gains, no model behind them);
- ``lqr``: the built-in LQR designed on the model it flies;
- ``lqr-qs``: the LQR designed on the quasi-steady linearisation and flown on the indicial model
  (``design_model="quasi_steady"``; on the quasi-steady model it is ``lqr``).

Columns: mean RMS tracking error (deg for PitchTrack and AlphaTrack, m for PlungeTrack), terminations (episodes
that ended before the time limit), RMS elevator rate [deg/s], and the largest angle of attack flown [deg].
Outputs in ``--out``: ``study.json`` (every number), ``study.md`` (the tables), ``alpha_capture.png`` (one
high-alpha capture flown by both AlphaTrack policies on the indicial model) and ``learning_curves.png``
(training-episode return and RMS error against steps, mean and range over the seeds, from
``agents/policies/learning_curves.json``).
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

if __package__ in (None, ""):  # run as a script: make the checkout importable (agents.*, sdm_env)
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from agents.baselines import make_controller_policy
from agents.common import ConfigError, to_jsonable
from agents.evaluate import DEFAULT_EVAL_SEED, load_model, make_eval_env, run_episodes

POLICY_DIR = Path(__file__).resolve().parent / "policies"
CURVES_FILE = POLICY_DIR / "learning_curves.json"
SEED_DIR = POLICY_DIR / "seeds"  # the indicial-model policies of the further training seeds

@dataclass(frozen=True)
class Task:
    """One task of the study: environment id, the Mach numbers it is evaluated at, the PPO training budget and
    the environment options of training (besides ``aero_model``), recorded in each policy's ``config.yml``."""

    env_id: str
    machs: tuple[float, ...]
    steps: int
    train_options: Mapping[str, Any] = field(default_factory=dict)


TASKS: dict[str, Task] = {
    "pitchtrack": Task("SDM/PitchTrack-v0", (0.3, 0.5, 0.7), 500_000),
    "plungetrack": Task("SDM/PlungeTrack-v0", (0.3, 0.5, 0.7), 500_000, {"tracking_scale": 20.0}),
    "alphatrack": Task("SDM/AlphaTrack-v0", (0.3, 0.5), 1_000_000),
}
AERO = {"indicial": "", "quasi_steady": "-qs"}
FLOWN = ("indicial", "quasi_steady")
CURVE_BINS = 40


def policy_name(task: str, aero: str) -> str:
    """``<task>-ppo`` (trained on the indicial model) or ``<task>-ppo-qs`` (on the quasi-steady one)."""
    return f"{task}-ppo{AERO[aero]}"


# --------------------------------------------------------------------------------------------------------------
# training


def train_all(runs: Path, seeds: Sequence[int], tasks: Sequence[str], ship: bool = True,
              qs_seeds: Sequence[int] | None = None) -> None:
    """Train PPO on every task x training model x seed into ``runs`` (the quasi-steady model on ``qs_seeds``,
    default the first seed only); copy seed ``seeds[0]`` of each into ``agents/policies`` (``ship``) and write
    the binned learning curves of all seeds."""
    qs_seeds = list(qs_seeds) if qs_seeds else [seeds[0]]
    seed_sets = {"indicial": list(seeds), "quasi_steady": qs_seeds}
    from agents.train import build_parser, resolve_run, train

    for seed in dict.fromkeys([*seeds, *qs_seeds]):  # seed by seed: the shipped (first-seed) policies come first
        for task in tasks:
            t = TASKS[task]
            for aero in AERO:
                if seed not in seed_sets[aero]:
                    continue
                out = runs / f"{policy_name(task, aero)}-s{seed}"
                if (out / "model.zip").is_file():
                    print(f"{out}: trained already, kept", flush=True)
                else:
                    out.mkdir(parents=True, exist_ok=True)
                    options = [f"{k}={json.dumps(v)}" for k, v in {**t.train_options, "aero_model": aero}.items()]
                    argv = ["--env", t.env_id, "--algo", "ppo", "--seed", str(seed), "--out", str(out),
                            "--total-timesteps", str(t.steps)]
                    for o in options:
                        argv += ["--env-option", o]
                    t0 = time.perf_counter()
                    train(resolve_run(build_parser().parse_args(argv)), out)
                    print(f"{out}: {t.steps} steps in {time.perf_counter() - t0:.0f} s", flush=True)
                if ship and seed == seeds[0]:
                    ship_policy(out, POLICY_DIR / policy_name(task, aero))
                elif ship and aero == "indicial":  # the other seeds: to measure the spread of training
                    ship_policy(out, SEED_DIR / f"{policy_name(task, aero)}-s{seed}")
    if ship:
        write_curves(runs, seed_sets, tasks, CURVES_FILE)


SHIPPED_FILES = ("model.zip", "config.yml", "eval.json")


def ship_policy(run: Path, dest: Path) -> None:
    """Copy the files a user needs (model, its config, its training-end evaluation) into ``dest``."""
    dest.mkdir(parents=True, exist_ok=True)
    for name in SHIPPED_FILES:
        shutil.copy2(run / name, dest / name)
    print(f"shipped {run} -> {dest}", flush=True)


def read_curve(path: Path) -> dict[str, np.ndarray]:
    """A run's ``learning_curve.csv`` as arrays (timesteps, return, rms_error, rms_elevator_rate_deg_s)."""
    import csv

    with path.open() as fh:
        rows = list(csv.DictReader(fh))
    if not rows:
        raise ConfigError(f"{path}: no finished training episode")
    keys = ("timesteps", "return", "rms_error", "rms_elevator_rate_deg_s")
    return {k: np.array([float(r[k]) for r in rows]) for k in keys}


def bin_curve(curve: Mapping[str, np.ndarray], edges: np.ndarray) -> dict[str, list[float]]:
    """Means of the training episodes that ended inside each step bin (NaN where a bin has none)."""
    idx = np.clip(np.searchsorted(edges, curve["timesteps"], side="right") - 1, 0, edges.size - 2)
    out = {}
    for k in ("return", "rms_error", "rms_elevator_rate_deg_s"):
        sums = np.bincount(idx, weights=curve[k], minlength=edges.size - 1)
        counts = np.bincount(idx, minlength=edges.size - 1)
        with np.errstate(invalid="ignore", divide="ignore"):
            out[k] = [float(v) for v in sums / counts]
    return out


def write_curves(runs: Path, seed_sets: Mapping[str, Sequence[int]], tasks: Sequence[str], dest: Path) -> None:
    """Bin every run's learning curve on a common step grid and write them as JSON (kept with the policies,
    so that ``report`` can draw them without the run folders)."""
    data: dict[str, Any] = {"bins": CURVE_BINS, "curves": {}}
    if dest.is_file():
        data["curves"] = json.loads(dest.read_text()).get("curves", {})
    for task in tasks:
        edges = np.linspace(0.0, TASKS[task].steps, CURVE_BINS + 1)
        for aero in AERO:
            name = policy_name(task, aero)
            per_seed = {}
            wall = {}
            for seed in seed_sets[aero]:
                run = runs / f"{name}-s{seed}"
                per_seed[str(seed)] = bin_curve(read_curve(run / "learning_curve.csv"), edges)
                wall[str(seed)] = json.loads((run / "eval.json").read_text())["training"]["wall_time_s"]
            data["curves"][name] = {"steps": [float(e) for e in 0.5 * (edges[1:] + edges[:-1])],
                                    "per_seed": per_seed, "wall_time_s": wall}
    dest.write_text(json.dumps(data, indent=1) + "\n")
    print(f"wrote {dest}", flush=True)


# --------------------------------------------------------------------------------------------------------------
# evaluation


def cell_summary(result: Mapping[str, Any]) -> dict[str, Any]:
    """The study's numbers of one evaluation (see the module docstring)."""
    m = result["metrics"]
    reasons = dict(result["termination_reasons"])
    return {
        "rms_error": result["mean_rms_tracking_error"],
        "rms_error_std": m[result["rms_metric"]]["std"],
        "terminations": int(sum(v for k, v in reasons.items() if k != "truncated")),
        "termination_reasons": reasons,
        "rms_elevator_rate_deg_s": m["rms_elevator_rate_deg_s"]["mean"],
        "max_alpha_deg": max(r["metrics"]["max_alpha_deg"] for r in result["episodes"]),
        "mean_return": result["mean_return"],
        "episodes": result["episodes_run"],
    }


def evaluate_task(task: str, episodes: int, seed: int = DEFAULT_EVAL_SEED, machs: Sequence[float] | None = None,
                  policy_dir: Path = POLICY_DIR, progress: bool = True) -> dict[str, Any]:
    """Every policy and controller of the study on one task: ``{flown: {mach: {name: cell_summary}}}``."""
    env_id, task_machs = TASKS[task].env_id, TASKS[task].machs
    policies = {name: load_model(policy_dir / policy_name(task, aero))[0]
                for aero, name in (("indicial", "ppo"), ("quasi_steady", "ppo-qs"))}
    seed_policies = {f"ppo-{d.name.rsplit('-', 1)[1]}": load_model(d)[0]
                     for d in sorted((policy_dir / SEED_DIR.name).glob(f"{policy_name(task, 'indicial')}-s*"))}
    out: dict[str, Any] = {}
    for flown in FLOWN:
        out[flown] = {}
        for mach in machs or task_machs:
            venv = make_eval_env(env_id, {"mach": mach, "aero_model": flown})
            cells = {}
            try:
                candidates: dict[str, Any] = dict(policies)
                candidates["pid"] = make_controller_policy("pid", venv)
                candidates["lqr"] = make_controller_policy("lqr", venv)
                if flown == "indicial":
                    candidates["lqr-qs"] = make_controller_policy("lqr", venv, design_model="quasi_steady")
                    candidates.update(seed_policies)
                for name, pol in candidates.items():
                    t0 = time.perf_counter()
                    cells[name] = cell_summary(run_episodes(pol, venv, episodes, seed))
                    if progress:
                        c = cells[name]
                        print(f"{task} M{mach} flown {flown:12s} {name:7s} rms {c['rms_error']:.4g} "
                              f"term {c['terminations']} rate {c['rms_elevator_rate_deg_s']:.3g} "
                              f"({time.perf_counter() - t0:.0f} s)", file=sys.stderr, flush=True)
            finally:
                venv.close()
            out[flown][f"{mach:g}"] = cells
    return out


UNITS = {"pitchtrack": "deg", "plungetrack": "m", "alphatrack": "deg"}
ROWS = ("ppo", "ppo-qs", "pid", "lqr", "lqr-qs")


def markdown_tables(results: Mapping[str, Any]) -> str:
    """One table per task: rows = policies, column groups = Mach x flown model."""
    parts = []
    for task, res in results["tasks"].items():
        unit = UNITS[task]
        cols = [(flown, mach) for flown in FLOWN for mach in res[flown]]
        head = ["policy"] + [f"M {mach}, {'indicial' if flown == 'indicial' else 'QS'}" for flown, mach in cols]
        lines = [f"**{TASKS[task].env_id}** — RMS error [{unit}] / terminations / RMS elevator rate [deg/s], "
                 f"{results['episodes']} episodes (seeds {results['seed']}–{results['seed'] + results['episodes'] - 1})",
                 "", "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        extra = sorted({n for cells in res["indicial"].values() for n in cells if n not in ROWS})
        for row in (*ROWS, *extra):
            cells = [row]
            for flown, mach in cols:
                c = res[flown][mach].get(row)
                cells.append("—" if c is None else
                             f"{c['rms_error']:.3g} / {c['terminations']} / {c['rms_elevator_rate_deg_s']:.3g}")
            lines.append("| " + " | ".join(cells) + " |")
        if extra:
            spread = []
            for mach, cells in res["indicial"].items():
                rms = [cells[n]["rms_error"] for n in ("ppo", *extra)]
                spread.append(f"M {mach}: {min(rms):.3g}–{max(rms):.3g} {unit}")
            lines += ["", f"Spread of the indicial-trained PPO over its {1 + len(extra)} training seeds (flown on the "
                      f"indicial model): " + "; ".join(spread) + "."]
        parts.append("\n".join(lines))
    return "\n\n".join(parts) + "\n"


# --------------------------------------------------------------------------------------------------------------
# figures


def fly_history(make_policy, env_id: str, options: Mapping[str, Any], seed: int) -> dict[str, np.ndarray]:
    """One episode with the flight recorded every agent step (``flight_data()``); ``make_policy(venv)`` gives the
    policy (a controller policy is bound to the VecEnv it acts in)."""
    venv = make_eval_env(env_id, options)
    try:
        policy = make_policy(venv)
        venv.seed(seed)
        obs = venv.reset()
        env = venv.envs[0].unwrapped
        rows = [env.flight_data()]
        state, start = None, np.ones((1,), dtype=bool)
        while True:
            action, state = policy.predict(obs, state=state, episode_start=start, deterministic=True)
            obs, _, done, infos = venv.step(action)
            start[:] = False
            if done[0]:
                break
            rows.append(env.flight_data())
    finally:
        venv.close()
    return {k: np.array([r[k] for r in rows]) for k in ("t", "ref", "alpha", "de", "mach")}


def capture_figure(path: Path, mach: float = 0.5, seed: int = DEFAULT_EVAL_SEED, policy_dir: Path = POLICY_DIR) -> dict:
    """Time histories of one AlphaTrack episode flown on the indicial model by the indicial-trained and the
    quasi-steady-trained policies (and the PID); returns the largest alpha of each."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    env_id = TASKS["alphatrack"].env_id
    opts = {"mach": mach, "aero_model": "indicial"}
    flights = {}
    for label, name in (("PPO (trained on indicial)", "alphatrack-ppo"), ("PPO (trained on quasi-steady)",
                                                                          "alphatrack-ppo-qs")):
        policy = load_model(policy_dir / name)[0]
        flights[label] = fly_history(lambda venv, p=policy: p, env_id, opts, seed)
    flights["PID"] = fly_history(lambda venv: make_controller_policy("pid", venv), env_id, opts, seed)
    first = next(iter(flights.values()))
    fig, ax = plt.subplots(3, 1, figsize=(9, 7.5), sharex=True)
    ax[0].plot(first["t"], np.degrees(first["ref"]), "k--", lw=1.2, label="command")
    for (label, f), style in zip(flights.items(), ("C0-", "C3-", "C2:"), strict=True):
        ax[0].plot(f["t"], np.degrees(f["alpha"]), style, lw=1.2, label=label)
        ax[1].plot(f["t"], np.degrees(f["de"]), style, lw=1.0)
        ax[2].plot(f["t"], f["mach"], style, lw=1.0)
    ax[0].set_ylabel("angle of attack [deg]")
    ax[0].legend(fontsize=8, loc="upper right")
    ax[1].set_ylabel("elevator [deg]")
    ax[2].set_ylabel("Mach")
    ax[2].set_xlabel("time [s]")
    ax[0].set_title(f"SDM/AlphaTrack-v0 flown on the indicial model, M {mach:g}, episode seed {seed}")
    for a in ax:
        a.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return {label: float(np.degrees(f["alpha"].max())) for label, f in flights.items()}


def curves_figure(path: Path, curves_file: Path = CURVES_FILE) -> dict:
    """Training-episode return and RMS error against steps for every task and training model: the mean over the
    seeds and their range. Returns the training wall times (median over seeds, s)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    data = json.loads(curves_file.read_text())["curves"]
    tasks = [t for t in TASKS if policy_name(t, "indicial") in data]
    fig, ax = plt.subplots(2, len(tasks), figsize=(4.2 * len(tasks), 6.5), squeeze=False)
    walls = {}
    for j, task in enumerate(tasks):
        for aero, color in (("indicial", "C0"), ("quasi_steady", "C3")):
            name = policy_name(task, aero)
            if name not in data:
                continue
            d = data[name]
            steps = np.array(d["steps"]) / 1e3
            walls[name] = float(np.median(list(d["wall_time_s"].values())))
            for i, key in enumerate(("return", "rms_error")):
                y = np.array([s[key] for s in d["per_seed"].values()], dtype=float)
                label = f"trained on {aero.replace('_', '-')} ({y.shape[0]} seed{'s' if y.shape[0] > 1 else ''})"
                ax[i, j].plot(steps, np.nanmean(y, axis=0), color=color, lw=1.5, label=label)
                ax[i, j].fill_between(steps, np.nanmin(y, axis=0), np.nanmax(y, axis=0), color=color, alpha=0.2)
        ax[0, j].set_title(TASKS[task].env_id)
        ax[0, j].set_ylabel("training-episode return")
        ax[1, j].set_ylabel(f"RMS error [{UNITS[task]}]")
        ax[1, j].set_yscale("log")
        ax[1, j].set_xlabel("environment steps [thousands]")
        ax[0, j].legend(fontsize=8, loc="lower right")
        for i in range(2):
            ax[i, j].grid(alpha=0.3)
    fig.suptitle("PPO learning curves (exploration on; mean and range over seeds)", fontsize=11)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return walls


def report(out: Path, episodes: int, tasks: Sequence[str], seed: int = DEFAULT_EVAL_SEED,
           evaluate: bool = True) -> dict[str, Any]:
    """Evaluate (or, with ``evaluate=False``, reuse ``out/study.json``), write the tables, then the figures."""
    out.mkdir(parents=True, exist_ok=True)
    json_file = out / "study.json"
    if evaluate:
        results: dict[str, Any] = {"episodes": episodes, "seed": seed, "tasks": {}}
        for task in tasks:
            results["tasks"][task] = evaluate_task(task, episodes, seed)
    else:
        if not json_file.is_file():
            raise ConfigError(f"{json_file} not found: run report without --figures-only first")
        results = json.loads(json_file.read_text())
        seed = results["seed"]

    def save():
        json_file.write_text(json.dumps(to_jsonable(results), indent=1) + "\n")
        (out / "study.md").write_text(markdown_tables(results))

    save()  # the evaluation is kept even if a figure fails
    if "alphatrack" in results["tasks"]:
        results["capture_max_alpha_deg"] = capture_figure(out / "alpha_capture.png", seed=seed)
    if CURVES_FILE.is_file():
        results["training_wall_time_s"] = curves_figure(out / "learning_curves.png")
    save()
    print(f"wrote {json_file}, study.md and the figures", flush=True)
    return results


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="agents/study.py", description=__doc__.split("\n")[0])
    sub = p.add_subparsers(dest="command", required=True)
    t = sub.add_parser("train", help="train every policy of the study (PPO x task x training model x seed)")
    t.add_argument("--runs", required=True, help="folder of the run folders (created)")
    t.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2],
                   help="seeds of the indicial-model training (default 0 1 2; the first is shipped)")
    t.add_argument("--qs-seeds", type=int, nargs="+",
                   help="seeds of the quasi-steady-model training (default: the first of --seeds)")
    t.add_argument("--tasks", nargs="+", choices=list(TASKS), default=list(TASKS))
    t.add_argument("--no-ship", action="store_true", help="do not copy the policies into agents/policies")
    r = sub.add_parser("report", help="evaluate the shipped policies and controllers; write tables and figures")
    r.add_argument("--out", required=True, help="output folder (created)")
    r.add_argument("--episodes", type=int, default=20, help="episodes per cell (default 20)")
    r.add_argument("--seed", type=int, default=DEFAULT_EVAL_SEED, help=f"first episode seed ({DEFAULT_EVAL_SEED})")
    r.add_argument("--tasks", nargs="+", choices=list(TASKS), default=list(TASKS))
    r.add_argument("--figures-only", action="store_true",
                   help="redraw the figures from the folder's study.json (no evaluation)")
    return p


def main(argv: Sequence[str] | None = None) -> int:
    import torch

    torch.set_num_threads(1)
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        if args.command == "train":
            train_all(Path(args.runs).expanduser().resolve(), args.seeds, args.tasks, ship=not args.no_ship,
                      qs_seeds=args.qs_seeds)
        else:
            if args.episodes < 1:
                raise ConfigError("--episodes must be >= 1")
            report(Path(args.out).expanduser().resolve(), args.episodes, args.tasks, args.seed,
                   evaluate=not args.figures_only)
    except ConfigError as exc:
        parser.error(str(exc))
    return 0


if __name__ == "__main__":
    sys.exit(main())
