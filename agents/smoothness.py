"""Action-smoothness regularisation of an off-policy actor (SAC, TD3): the CAPS terms.

Mysore, Mabsout, Mancuso & Saenko, "Regularizing action policies for smooth control with reinforcement learning"
(ICRA 2021) add two terms to the actor's loss,

    L_T = lambda_T * E || mu(s_t) - mu(s_t+1) ||      temporal: consecutive states of the replay buffer
    L_S = lambda_S * E || mu(s)   - mu(s~)    ||      spatial:  s~ ~ N(s, sigma^2), nearby states

with mu the deterministic action (SAC: tanh of the Gaussian mean; TD3: the actor's output) and ||.|| the
Euclidean norm over the action dimensions. Without them an off-policy actor on a dense tracking reward can end
up near bang-bang: the critic is almost flat in the action near the optimum, so its approximation errors set the
greedy action, which then jumps from one control step to the next (chatter) although a smooth action tracks as
well. The terms price exactly that jump, inside the learner: the task, its reward and the evaluation are
unchanged, and the saved model is a plain SB3 model (loaded with ``SAC.load`` / ``TD3.load``).

Hyperparameter (a script key of the YAML files)::

    action_smoothness: {temporal: 1.0, spatial: 0.0, sigma: 0.05}

``sigma`` is in the units of the observation that the actor sees (the SDM tasks scale every entry to [-1, 1]).

How it is attached: SB3's ``SAC.train`` / ``TD3.train`` draw one replay batch per gradient step, back-propagate
the actor loss and call ``actor.optimizer.step()``. :func:`attach` wraps the buffer's ``sample`` (to keep the
batch just drawn) and the actor optimiser's ``step`` (to back-propagate ``L_T + L_S`` on that batch into the
gradients already there, before the step), which is the gradient of the sum of the losses on the same batch
without a copy of SB3's training loop. The wrappers are attributes of this model's instances only.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from agents.common import ConfigError

#: Algorithms whose actor update the regulariser can join (a replay buffer and an actor optimiser).
SUPPORTED = ("sac", "td3")
_KEYS = {"temporal": 0.0, "spatial": 0.0, "sigma": 0.05}


def parse(spec: Any, algo: str) -> dict[str, float] | None:
    """Validate the ``action_smoothness`` hyperparameter; ``None`` / ``false`` / all-zero weights mean off.

    Raises:
        ConfigError: naming ``action_smoothness`` for an unsupported algorithm, an unknown key or a bad value.
    """
    if spec is None or spec is False:
        return None
    if not isinstance(spec, Mapping):
        raise ConfigError(f"action_smoothness must be a mapping {{temporal, spatial, sigma}} or false, got {spec!r}")
    unknown = sorted(set(spec) - set(_KEYS))
    if unknown:
        raise ConfigError(f"action_smoothness: unknown key(s) {unknown}; valid: {sorted(_KEYS)}")
    out = dict(_KEYS)
    for key, value in spec.items():
        if isinstance(value, bool) or not isinstance(value, int | float) or not value >= 0.0:
            raise ConfigError(f"action_smoothness.{key} must be a number >= 0, got {value!r}")
        out[key] = float(value)
    if out["spatial"] > 0.0 and out["sigma"] <= 0.0:
        raise ConfigError("action_smoothness.sigma must be > 0 when action_smoothness.spatial > 0")
    if out["temporal"] == 0.0 and out["spatial"] == 0.0:
        return None
    if algo not in SUPPORTED:
        raise ConfigError(f"action_smoothness is for the off-policy algorithms {', '.join(SUPPORTED)}, not {algo}")
    return out


def smoothness_loss(model, observations, next_observations, weights: Mapping[str, float]):
    """``L_T + L_S`` (a torch scalar) of ``model``'s deterministic actor on a batch (tensors (B, obs_dim))."""
    import torch as th

    mu = model.policy._predict(observations, deterministic=True)
    loss = th.zeros((), device=mu.device)
    if weights["temporal"] > 0.0:
        mu_next = model.policy._predict(next_observations, deterministic=True)
        loss = loss + weights["temporal"] * th.linalg.vector_norm(mu - mu_next, dim=-1).mean()
    if weights["spatial"] > 0.0:
        nearby = observations + weights["sigma"] * th.randn_like(observations)
        mu_near = model.policy._predict(nearby, deterministic=True)
        loss = loss + weights["spatial"] * th.linalg.vector_norm(mu - mu_near, dim=-1).mean()
    return loss


def attach(model, weights: Mapping[str, float]) -> None:
    """Make every actor update of ``model`` (an SB3 SAC or TD3 with its replay buffer) include the CAPS terms.

    The last smoothness loss is logged as ``train/smoothness_loss``.
    """
    buffer = model.replay_buffer
    optimizer = model.actor.optimizer
    if buffer is None or optimizer is None:
        raise ConfigError("action_smoothness needs a model with a replay buffer and an actor optimiser")
    sample, step = buffer.sample, optimizer.step
    last: dict[str, Any] = {}

    def sample_and_keep(*args, **kwargs):
        batch = sample(*args, **kwargs)
        last["batch"] = batch
        return batch

    def step_with_smoothness(*args, **kwargs):
        batch = last.get("batch")
        if batch is not None:
            loss = smoothness_loss(model, batch.observations, batch.next_observations, weights)
            loss.backward()  # adds to the actor loss's gradients (zeroed by SB3 before its backward)
            model.logger.record("train/smoothness_loss", float(loss.item()))
        return step(*args, **kwargs)

    buffer.sample = sample_and_keep
    optimizer.step = step_with_smoothness
