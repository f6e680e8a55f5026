"""Shared pieces of the agent scripts: command-line values, environment construction and hyperparameters.

Environment configuration and algorithm hyperparameters are kept apart (the rl-zoo habit):

- *environment options* are the keyword arguments of ``gym.make(env_id, **options)`` and come from the
  command line (``--env-option key=value``); they are checked against the environment's constructor
  signature before the environment is built, so a misspelt key fails with a message that names it;
- *hyperparameters* come from a declarative YAML file per algorithm (``agents/hyperparams/<algo>.yml``)
  with a ``default`` section and one section per environment id; nothing in it is evaluated as Python.

Nothing here prints; the scripts do.
"""

from __future__ import annotations

import importlib
import inspect
import json
import math
import os
import platform
import sys
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

AGENTS_DIR = Path(__file__).resolve().parent
HYPERPARAMS_DIR = AGENTS_DIR / "hyperparams"
ALGOS = ("ppo", "sac", "td3")

#: Keys of a hyperparameter section that the training script consumes itself (not passed to the algorithm).
SCRIPT_KEYS = {
    "n_envs": "number of parallel environment copies (int >= 1)",
    "n_timesteps": "total environment steps when --total-timesteps is not given (int)",
    "policy": "SB3 policy name, e.g. MlpPolicy",
    "normalize": "VecNormalize: false, true, or a mapping of VecNormalize arguments (norm_obs, norm_reward, ...)",
    "vec_env": "'dummy' (SB3 DummyVecEnv over gym.make copies) or 'native' (the env's own vector entry point)",
    "action_smoothness": "SAC/TD3 only: CAPS action-smoothness terms {temporal, spatial, sigma} (agents/smoothness.py)",
}

#: ``gym.make`` keywords that are not constructor arguments of the environment but are valid options.
_MAKE_KEYWORDS = ("max_episode_steps", "disable_env_checker")

#: Names accepted for ``policy_kwargs.activation_fn`` (declarative: a name, never Python code).
_ACTIVATIONS = {
    "tanh": "Tanh",
    "relu": "ReLU",
    "elu": "ELU",
    "leaky_relu": "LeakyReLU",
    "gelu": "GELU",
    "silu": "SiLU",
}


class ConfigError(ValueError):
    """A user error in a command-line value, an environment option or a hyperparameter file."""


# --------------------------------------------------------------------------------------------------------------
# command-line values


def parse_value(text: str) -> Any:
    """Parse one command-line value: JSON when it parses (``0.5``, ``true``, ``[1, 2]``, ``'"name"'``),
    otherwise the text itself (so ``aero_model=quasi_steady`` also works)."""
    try:
        return json.loads(text)
    except json.JSONDecodeError:
        return text


def parse_key_values(items: Iterable[str] | None, what: str = "--env-option") -> dict[str, Any]:
    """Turn ``["mach=0.5", "aero_model=\"quasi_steady\""]`` into ``{"mach": 0.5, "aero_model": "quasi_steady"}``.

    Raises:
        ConfigError: an item without ``=``, with an empty key, or a key given twice.
    """
    out: dict[str, Any] = {}
    for item in items or ():
        key, sep, value = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise ConfigError(f"{what} {item!r}: expected KEY=VALUE (the value is parsed as JSON when it can be)")
        if key in out:
            raise ConfigError(f"{what} {key!r} given twice")
        out[key] = parse_value(value)
    return out


def resolve_out_dir(path: str | os.PathLike[str]) -> Path:
    """The output folder as an absolute path (``~`` expanded); created with its parents."""
    out = Path(path).expanduser().resolve()
    out.mkdir(parents=True, exist_ok=True)
    return out


# --------------------------------------------------------------------------------------------------------------
# environments


def canonical_env_id(env_id: str) -> str:
    """Import what the id needs and return it without a ``module:`` prefix.

    ``"sdm_env:SDM/PitchTrack-v0"`` imports ``sdm_env`` (which registers the ids) and returns
    ``"SDM/PitchTrack-v0"``; an ``SDM/...`` id without a prefix imports ``sdm_env`` too.
    """
    import gymnasium as gym

    module, sep, name = env_id.partition(":")
    if sep:
        importlib.import_module(module)
        env_id = name
    elif env_id.startswith("SDM/"):
        importlib.import_module("sdm_env")
    try:
        gym.spec(env_id)
    except gym.error.Error as exc:
        raise ConfigError(f"unknown environment id {env_id!r}: {exc}") from None
    return env_id


def env_option_names(env_id: str) -> tuple[list[str], bool]:
    """The environment options ``gym.make(env_id, **options)`` accepts.

    Returns:
        (names, open_ended): the constructor's keyword parameters plus the ``gym.make`` keywords, and whether
        the constructor also takes ``**kwargs`` (then unknown names are left to the environment to reject).
    """
    import gymnasium as gym
    from gymnasium.envs.registration import load_env_creator

    spec = gym.spec(env_id)
    creator = spec.entry_point
    if isinstance(creator, str):
        creator = load_env_creator(creator)
    target = creator.__init__ if inspect.isclass(creator) else creator
    names: list[str] = []
    open_ended = False
    for p in inspect.signature(target).parameters.values():
        if p.name == "self" or p.kind is inspect.Parameter.POSITIONAL_ONLY:
            continue
        if p.kind is inspect.Parameter.VAR_KEYWORD:
            open_ended = True
        elif p.kind is not inspect.Parameter.VAR_POSITIONAL:
            names.append(p.name)
    return names + [k for k in _MAKE_KEYWORDS if k not in names], open_ended


def check_env_options(env_id: str, options: Mapping[str, Any]) -> None:
    """Raise :class:`ConfigError` naming every option the environment's constructor does not accept."""
    names, open_ended = env_option_names(env_id)
    unknown = [k for k in options if k not in names]
    if unknown and not open_ended:
        listed = ", ".join(repr(k) for k in unknown)
        raise ConfigError(
            f"unknown env option{'s' if len(unknown) > 1 else ''} {listed} for {env_id}; "
            f"valid options: {', '.join(sorted(names))}"
        )


def make_env(env_id: str, options: Mapping[str, Any] | None = None, **make_kwargs: Any):
    """``gym.make(env_id, **options)`` with the options checked first and the environment's own
    rejection of a value (a ``TypeError`` or ``ValueError``) re-raised as :class:`ConfigError` naming the
    environment and the options."""
    import gymnasium as gym

    options = dict(options or {})
    env_id = canonical_env_id(env_id)
    check_env_options(env_id, options)
    try:
        return gym.make(env_id, **options, **make_kwargs)
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"{env_id} rejected env options {json.dumps(options, default=str)}: {exc}") from exc


# --------------------------------------------------------------------------------------------------------------
# hyperparameters


def default_hyperparams_path(algo: str) -> Path:
    return HYPERPARAMS_DIR / f"{algo}.yml"


def algo_class(algo: str):
    """The stable-baselines3 class for ``ppo`` / ``sac`` / ``td3``."""
    import stable_baselines3 as sb3

    try:
        return {"ppo": sb3.PPO, "sac": sb3.SAC, "td3": sb3.TD3}[algo]
    except KeyError:
        raise ConfigError(f"unknown algorithm {algo!r}; choose one of {', '.join(ALGOS)}") from None


def load_hyperparams(algo: str, env_id: str, path: str | os.PathLike[str] | None = None) -> tuple[dict, dict]:
    """Read the hyperparameters of ``algo`` for ``env_id``.

    The file is a YAML mapping with an optional ``default`` section and sections named by environment id;
    the result is ``default`` updated by the environment's section (a shallow update: a key in the
    environment's section replaces the default's value as a whole, ``policy_kwargs`` included).

    Returns:
        (hyperparams, source): the merged section and ``{"file": ..., "sections": [...]}``.

    Raises:
        ConfigError: missing file, not a mapping, or neither ``default`` nor a section for ``env_id``.
    """
    import yaml

    file = Path(path).expanduser().resolve() if path is not None else default_hyperparams_path(algo)
    if not file.is_file():
        raise ConfigError(f"hyperparameter file not found: {file}")
    with file.open() as fh:
        data = yaml.safe_load(fh) or {}
    if not isinstance(data, dict):
        raise ConfigError(f"{file}: expected a mapping of sections (default, <env id>, ...)")
    sections = [s for s in ("default", env_id) if s in data]
    if not sections:
        raise ConfigError(f"{file}: no section for {env_id!r} and no 'default' section")
    merged: dict[str, Any] = {}
    for s in sections:
        section = data[s] or {}
        if not isinstance(section, dict):
            raise ConfigError(f"{file}: section {s!r} must be a mapping")
        merged.update(section)
    return merged, {"file": str(file), "sections": sections}


def _schedule(value: Any, key: str):
    """A constant, or ``{schedule: linear, start: a, end: b[, end_fraction: f]}`` over the training progress."""
    if not isinstance(value, Mapping):
        return value
    from stable_baselines3.common.utils import LinearSchedule

    spec = dict(value)
    kind = spec.pop("schedule", None)
    if kind != "linear":
        raise ConfigError(f"hyperparameter {key}: unknown schedule {kind!r} (supported: linear)")
    try:
        start, end = float(spec.pop("start")), float(spec.pop("end"))
    except KeyError as exc:
        raise ConfigError(f"hyperparameter {key}: linear schedule needs {exc.args[0]!r}") from None
    fraction = float(spec.pop("end_fraction", 1.0))
    if spec:
        raise ConfigError(f"hyperparameter {key}: unknown schedule keys {sorted(spec)}")
    return LinearSchedule(start, end, fraction)


def _policy_kwargs(value: Mapping[str, Any]) -> dict[str, Any]:
    from torch import nn

    out = dict(value)
    if "activation_fn" in out:
        name = out["activation_fn"]
        if name not in _ACTIVATIONS:
            raise ConfigError(f"policy_kwargs.activation_fn {name!r}: choose one of {', '.join(_ACTIVATIONS)}")
        out["activation_fn"] = getattr(nn, _ACTIVATIONS[name])
    return out


def _action_noise(value: Mapping[str, Any], action_dim: int):
    from stable_baselines3.common.noise import NormalActionNoise, OrnsteinUhlenbeckActionNoise

    spec = dict(value)
    kind = spec.pop("type", "normal")
    sigma = float(spec.pop("sigma", 0.1))
    classes = {"normal": NormalActionNoise, "ornstein_uhlenbeck": OrnsteinUhlenbeckActionNoise}
    if kind not in classes:
        raise ConfigError(f"action_noise.type {kind!r}: choose one of {', '.join(classes)}")
    if spec:
        raise ConfigError(f"action_noise: unknown keys {sorted(spec)}")
    return classes[kind](mean=np.zeros(action_dim), sigma=sigma * np.ones(action_dim))


#: Constructor arguments that the command line sets (or that are internal), not the YAML.
_NOT_HYPERPARAMS = {"self", "policy", "env", "seed", "verbose", "device", "tensorboard_log", "_init_setup_model",
                    "rollout_buffer_class", "replay_buffer_class"}


def check_hyperparam_names(algo: str, hyperparams: Mapping[str, Any]) -> None:
    """Raise :class:`ConfigError` listing the names that are neither :data:`SCRIPT_KEYS` nor arguments of
    the stable-baselines3 class."""
    valid = set(inspect.signature(algo_class(algo).__init__).parameters) - _NOT_HYPERPARAMS
    unknown = sorted(set(hyperparams) - valid - set(SCRIPT_KEYS))
    if unknown:
        raise ConfigError(
            f"unknown {algo} hyperparameter(s) {', '.join(map(repr, unknown))}; "
            f"valid: {', '.join(sorted(valid | set(SCRIPT_KEYS)))}"
        )


def algo_kwargs(algo: str, hyperparams: Mapping[str, Any], action_dim: int) -> dict[str, Any]:
    """Turn the declarative hyperparameters (less :data:`SCRIPT_KEYS`) into keyword arguments of the
    stable-baselines3 class; unknown names are an error that lists them."""
    check_hyperparam_names(algo, hyperparams)
    kwargs = {k: v for k, v in hyperparams.items() if k not in SCRIPT_KEYS}
    for key in ("learning_rate", "clip_range", "clip_range_vf"):
        if key in kwargs:
            kwargs[key] = _schedule(kwargs[key], key)
    if "policy_kwargs" in kwargs:
        kwargs["policy_kwargs"] = _policy_kwargs(kwargs["policy_kwargs"] or {})
    if kwargs.get("action_noise") is not None:
        kwargs["action_noise"] = _action_noise(kwargs["action_noise"], action_dim)
    if isinstance(kwargs.get("train_freq"), list):  # YAML has no tuples: [4, "step"]
        kwargs["train_freq"] = tuple(kwargs["train_freq"])
    return kwargs


# --------------------------------------------------------------------------------------------------------------
# output


def to_jsonable(value: Any) -> Any:
    """Plain Python types for JSON/YAML output (numpy scalars and arrays, paths, tuples, non-finite floats
    as None)."""
    if isinstance(value, Mapping):
        return {str(k): to_jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return to_jsonable(value.tolist())
    if isinstance(value, np.generic):
        return to_jsonable(value.item())
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, (str, int, bool)) or value is None:
        return value
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    return repr(value)


def versions() -> dict[str, str]:
    """Versions of the packages a run depends on (recorded in the resolved config)."""
    out = {"python": platform.python_version(), "platform": platform.platform()}
    for name in ("sdm_env", "gymnasium", "stable_baselines3", "torch", "numpy"):
        try:
            out[name] = str(importlib.import_module(name).__version__)
        except Exception:  # noqa: BLE001 - a missing optional package is recorded, not fatal
            out[name] = "unavailable"
    return out


def command_line() -> list[str]:
    return [sys.executable, *sys.argv]
