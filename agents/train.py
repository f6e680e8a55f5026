"""Train a stable-baselines3 agent (PPO, SAC or TD3) on an sdm-env task.

Example (from the repository root)::

    python agents/train.py --env SDM/PitchTrack-v0 --algo ppo --env-option mach=0.5 --out runs/ppo_pitch

Hyperparameters come from ``agents/hyperparams/<algo>.yml`` (or ``--config PATH``): its ``default`` section
updated by the section named after the environment id; ``--hyperparam KEY=VALUE`` overrides single entries
(the value parsed as YAML/JSON). Environment options (``--env-option KEY=VALUE``, value parsed with
``json.loads`` when it parses) go to ``gym.make`` and are checked against the environment's constructor
first, so a misspelt key fails with a message naming it.

``--out DIR`` (required; resolved to an absolute path and printed) receives

- ``model.zip``          the trained model (``PPO.load`` / ``SAC.load`` / ``TD3.load``, or evaluate.py)
- ``config.yml``         the resolved run: algorithm, env id and options, seed, steps, merged hyperparameters,
                         their source file and sections, the command line and package versions
- ``monitor/``           one ``*.monitor.csv`` per environment copy (return, length, time of every episode)
- ``progress.csv``       the SB3 training log (losses, rollout statistics)
- ``vecnormalize.pkl``   the observation/reward normalisation statistics, when ``normalize`` is on
- ``eval.json``          the final deterministic evaluation (see evaluate.py) and the training wall time
- ``learning_curve.csv`` one row per training episode: steps so far, return, length, RMS tracking error, RMS
                         elevator rate and how it ended (exploration noise on)
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

if __package__ in (None, ""):  # run as a script: make the checkout importable (agents.*, sdm_env)
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from agents import smoothness
from agents.common import (
    ALGOS,
    ConfigError,
    algo_class,
    algo_kwargs,
    canonical_env_id,
    command_line,
    load_hyperparams,
    make_env,
    parse_key_values,
    resolve_out_dir,
    to_jsonable,
    versions,
)
from agents.evaluate import (
    DEFAULT_EVAL_SEED,
    SB3Policy,
    episode_metrics,
    make_eval_env,
    rms_metric,
    run_episodes,
    termination_reason,
)

VEC_ENV_KINDS = ("dummy", "native")


def build_vec_env(
    env_id: str,
    env_options: Mapping[str, Any],
    n_envs: int,
    monitor_dir: Path | None,
    kind: str = "dummy",
):
    """The training vector environment, with episode statistics logged to ``monitor_dir``.

    ``dummy``: ``n_envs`` copies of ``gym.make(env_id, **env_options)``, each in a ``Monitor``, stepped in
    turn by SB3's ``DummyVecEnv``. ``native``: ``gym.make_vec(..., vectorization_mode="vector_entry_point")``
    (the environment's own batched implementation) behind :class:`agents.vec_adapter.GymnasiumVecEnv`, with
    one ``VecMonitor``.
    """
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.vec_env import DummyVecEnv, VecMonitor

    if n_envs < 1:
        raise ConfigError(f"n_envs must be >= 1, got {n_envs}")
    if monitor_dir is not None:
        monitor_dir.mkdir(parents=True, exist_ok=True)
    if kind == "dummy":

        def factory(i: int):
            def _make():
                env = make_env(env_id, env_options)
                return Monitor(env, filename=None if monitor_dir is None else str(monitor_dir / str(i)))

            return _make

        return DummyVecEnv([factory(i) for i in range(n_envs)])
    if kind == "native":
        from agents.vec_adapter import make_native_vec_env

        venv = make_native_vec_env(env_id, env_options, n_envs)
        return VecMonitor(venv, filename=None if monitor_dir is None else str(monitor_dir / "vec"))
    raise ConfigError(f"vec_env {kind!r}: choose one of {', '.join(VEC_ENV_KINDS)}")


CURVE_FIELDS = ("timesteps", "return", "length", "rms_error", "rms_elevator_rate_deg_s", "end")


class _CurveCallback:
    """Writes ``learning_curve.csv``: one row per finished training episode (exploration on) with the step count
    at its end, its return and length (the Monitor's ``info["episode"]``), the task's RMS tracking error and RMS
    elevator rate (the env's final ``info["episode_metrics"]``) and how it ended. Constructed lazily (SB3)."""

    @staticmethod
    def create(path: Path):
        import csv

        from stable_baselines3.common.callbacks import BaseCallback

        class CurveCallback(BaseCallback):
            def _on_training_start(self) -> None:
                self._file = path.open("w", newline="")
                self._writer = csv.writer(self._file)
                self._writer.writerow(CURVE_FIELDS)

            def _on_step(self) -> bool:
                for info in self.locals.get("infos", ()):
                    ep = info.get("episode")
                    if ep is None:
                        continue
                    m = episode_metrics(info)
                    rms_key = rms_metric(m)
                    rms = m[rms_key] if rms_key else float("nan")
                    truncated = bool(info.get("TimeLimit.truncated", False))
                    end = termination_reason(info, not truncated, truncated)
                    self._writer.writerow([self.num_timesteps, f"{ep['r']:.6g}", int(ep["l"]), f"{rms:.6g}",
                                           f"{m.get('rms_elevator_rate_deg_s', float('nan')):.6g}", end])
                return True

            def _on_training_end(self) -> None:
                self._file.close()

        return CurveCallback()


class _TqdmCallback:
    """A tqdm progress bar over the environment steps (stderr); constructed lazily so that SB3's
    ``BaseCallback`` is imported only when training."""

    @staticmethod
    def create(total: int):
        from stable_baselines3.common.callbacks import BaseCallback
        from tqdm.auto import tqdm

        class TqdmCallback(BaseCallback):
            def _on_training_start(self) -> None:
                self.bar = tqdm(total=total, unit="step", dynamic_ncols=True, file=sys.stderr)

            def _on_step(self) -> bool:
                self.bar.update(self.training_env.num_envs)
                return True

            def _on_training_end(self) -> None:
                self.bar.close()

        return TqdmCallback()


def resolve_run(args: argparse.Namespace) -> dict[str, Any]:
    """Everything a run is defined by, as plain data (what ``config.yml`` records)."""
    import yaml

    env_id = canonical_env_id(args.env)
    env_options = parse_key_values(args.env_option, "--env-option")
    make_env(env_id, env_options).close()  # every option checked (names and values) before anything is written
    hyperparams, source = load_hyperparams(args.algo, env_id, args.config)
    overrides = parse_key_values(args.hyperparam, "--hyperparam")
    for key, value in overrides.items():  # YAML so that e.g. 1e-3 and [64, 64] read as numbers and lists
        hyperparams[key] = yaml.safe_load(value) if isinstance(value, str) else value
    algo_kwargs(args.algo, hyperparams, action_dim=1)  # names, schedules, activations checked before writing
    smoothness.parse(hyperparams.get("action_smoothness"), args.algo)
    total = args.total_timesteps if args.total_timesteps is not None else hyperparams.get("n_timesteps")
    if total is None:
        raise ConfigError("give --total-timesteps: the hyperparameters have no n_timesteps")
    n_envs = int(hyperparams.get("n_envs", 1))
    vec_env = args.vec_env or hyperparams.get("vec_env", "dummy")
    if vec_env not in VEC_ENV_KINDS:
        raise ConfigError(f"vec_env {vec_env!r}: choose one of {', '.join(VEC_ENV_KINDS)}")
    return {
        "algo": args.algo,
        "env": env_id,
        "env_options": env_options,
        "seed": args.seed,
        "total_timesteps": int(float(total)),
        "n_envs": n_envs,
        "vec_env": vec_env,
        "policy": hyperparams.get("policy", "MlpPolicy"),
        "normalize": hyperparams.get("normalize", False),
        "hyperparams": hyperparams,
        "hyperparams_source": {**source, "overrides": overrides},
        "eval": {"episodes": args.eval_episodes, "seed": args.eval_seed},
        "device": args.device,
    }


def train(run: Mapping[str, Any], out_dir: Path, progress: bool = False, verbose: int = 0) -> dict[str, Any]:
    """Train as ``run`` (from :func:`resolve_run`) says and write the run folder; returns eval.json's content."""
    import torch
    import yaml
    from stable_baselines3.common.logger import configure
    from stable_baselines3.common.vec_env import VecNormalize

    torch.set_num_threads(1)
    config = {**run, "out_dir": str(out_dir), "command": command_line(), "versions": versions()}
    (out_dir / "config.yml").write_text(yaml.safe_dump(to_jsonable(config), sort_keys=False))

    venv = build_vec_env(run["env"], run["env_options"], run["n_envs"], out_dir / "monitor", run["vec_env"])
    kwargs = algo_kwargs(run["algo"], run["hyperparams"], int(venv.action_space.shape[0]))
    normalize = run["normalize"]
    if normalize:
        norm_kwargs = dict(normalize) if isinstance(normalize, Mapping) else {}
        norm_kwargs.setdefault("gamma", kwargs.get("gamma", 0.99))
        try:
            venv = VecNormalize(venv, **norm_kwargs)
        except TypeError as exc:
            raise ConfigError(f"normalize: {exc}") from None
    try:
        model = algo_class(run["algo"])(
            run["policy"], venv, seed=run["seed"], device=run["device"], verbose=verbose, **kwargs
        )
    except TypeError as exc:  # a hyperparameter of the wrong type or shape
        raise ConfigError(f"{run['algo']} hyperparameters: {exc}") from None
    smooth = smoothness.parse(run["hyperparams"].get("action_smoothness"), run["algo"])
    if smooth is not None:
        smoothness.attach(model, smooth)
    logger = configure(str(out_dir), ["csv"] + (["stdout"] if verbose else []))
    model.set_logger(logger)
    from stable_baselines3.common.callbacks import CallbackList

    callbacks = [_CurveCallback.create(out_dir / "learning_curve.csv")]
    if progress:
        callbacks.append(_TqdmCallback.create(run["total_timesteps"]))
    callback = CallbackList(callbacks)

    t0 = time.perf_counter()
    try:
        model.learn(total_timesteps=run["total_timesteps"], callback=callback, progress_bar=False)
    finally:
        logger.close()
    wall = time.perf_counter() - t0
    model.save(str(out_dir / "model.zip"))
    obs_rms = None
    if isinstance(venv, VecNormalize):
        venv.save(str(out_dir / "vecnormalize.pkl"))
        obs_rms = venv.obs_rms if venv.norm_obs else None
    venv.close()

    result: dict[str, Any] = {
        "training": {
            "total_timesteps": int(model.num_timesteps),
            "wall_time_s": wall,
            "steps_per_s": model.num_timesteps / wall if wall > 0 else None,
        }
    }
    if run["eval"]["episodes"] > 0:
        eps = 1e-8 if obs_rms is None else venv.epsilon
        clip = 10.0 if obs_rms is None else venv.clip_obs
        policy = SB3Policy(model, obs_rms, clip_obs=clip, epsilon=eps)
        eval_env = make_eval_env(run["env"], run["env_options"])
        try:
            result["evaluation"] = run_episodes(policy, eval_env, run["eval"]["episodes"], run["eval"]["seed"])
        finally:
            eval_env.close()
    (out_dir / "eval.json").write_text(json.dumps(to_jsonable(result), indent=2) + "\n")
    return result


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="agents/train.py",
        description="Train PPO/SAC/TD3 (stable-baselines3) on an sdm-env task; writes a self-describing run folder.",
    )
    p.add_argument("--env", required=True, help="environment id, e.g. SDM/PitchTrack-v0")
    p.add_argument("--algo", required=True, choices=ALGOS)
    p.add_argument("--out", required=True, help="output folder (created; printed as an absolute path)")
    p.add_argument("--config", help="hyperparameter YAML (default: agents/hyperparams/<algo>.yml)")
    p.add_argument("--hyperparam", action="append", default=[], metavar="KEY=VALUE",
                   help="override one hyperparameter, e.g. --hyperparam n_steps=128; repeatable")
    p.add_argument("--env-option", action="append", default=[], metavar="KEY=VALUE",
                   help="environment option for gym.make (JSON value when it parses), e.g. mach=0.5; repeatable")
    p.add_argument("--total-timesteps", type=int, help="environment steps (default: n_timesteps of the YAML)")
    p.add_argument("--seed", type=int, default=0, help="seed of the model, the environments and torch (default 0)")
    p.add_argument("--vec-env", choices=VEC_ENV_KINDS, help="override the YAML's vec_env")
    p.add_argument("--eval-episodes", type=int, default=10, help="final evaluation episodes (0: none; default 10)")
    p.add_argument("--eval-seed", type=int, default=DEFAULT_EVAL_SEED,
                   help=f"seed of the first evaluation episode (default {DEFAULT_EVAL_SEED})")
    p.add_argument("--device", default="cpu", help="torch device (default cpu)")
    p.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                   help="tqdm progress bar on stderr (default: when stderr is a terminal)")
    p.add_argument("--verbose", type=int, default=0, help="SB3 verbosity (default 0: only the CSV log)")
    return p


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        run = resolve_run(args)
        out_dir = resolve_out_dir(args.out)
        print(f"output folder: {out_dir}", flush=True)
        progress = sys.stderr.isatty() if args.progress is None else args.progress
        result = train(run, out_dir, progress=progress, verbose=args.verbose)
    except ConfigError as exc:
        parser.error(str(exc))  # exit status 2, message on stderr
    t = result["training"]
    print(f"trained {t['total_timesteps']} steps in {t['wall_time_s']:.1f} s ({t['steps_per_s']:.0f} steps/s)")
    if "evaluation" in result:
        e = result["evaluation"]
        rms = e["mean_rms_tracking_error"]
        print(
            f"evaluation over {e['episodes_run']} episodes: return {e['mean_return']:.2f} ± {e['std_return']:.2f}"
            + ("" if rms is None else f", {e['rms_metric']} {rms:.4g}")
        )
    print(f"wrote {out_dir / 'model.zip'}, config.yml, monitor/, progress.csv, learning_curve.csv, eval.json")
    return 0


if __name__ == "__main__":
    sys.exit(main())
