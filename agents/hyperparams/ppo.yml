# PPO hyperparameters (stable-baselines3), one section per environment id, `default` for the rest.
# A section updates `default` key by key (a key replaces the default's value as a whole).
# Keys besides the PPO constructor's: n_envs, n_timesteps, policy, normalize, vec_env (see agents/common.py).
# Environment options (Mach, altitude, ...) do not belong here: give them with --env-option.
#
# Time scales behind the numbers (both SDM tasks):
#   - the agent acts at 50 Hz (dt = 0.02 s); an episode is 20 s = 1000 steps (env option episode_duration);
#   - pitch attitude answers the elevator through the short-period mode (time constant ~0.3-1 s) plus one
#     integration q -> theta; the reference changes every 2.5-5 s, smoothed with 0.4 s, previewed 0.5 s;
#   - altitude answers through the flight-path angle, one more integration: seconds, not tenths.
#   The discount sets the planning horizon H = dt / (1 - gamma):
#     gamma 0.99  -> 100 steps = 2 s   (PitchTrack: covers the short period and the preview, not the phugoid)
#     gamma 0.995 -> 200 steps = 4 s   (PlungeTrack: covers the climb-rate build-up of a height change)
#   Longer horizons only add variance here: the reward is dense (exp(-(e/2 deg)^2) every step).
#   Rollout: n_envs * n_steps = 8 * 512 = 4096 steps per update (~4 episodes, >1 reference segment per
#   copy), batch 256 -> 16 minibatches x 10 epochs. log_std_init -1 starts the exploration noise at
#   std 0.37 of full elevator travel: wide enough to explore, small enough not to stall the aircraft at once.

default:
  n_envs: 8
  n_timesteps: 200000
  policy: MlpPolicy
  vec_env: dummy
  normalize: false
  n_steps: 512
  batch_size: 256
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: 3.0e-4
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs:
    net_arch: [64, 64]
    activation_fn: tanh
    log_std_init: -1.0

SDM/PitchTrack-v0:
  # vec_env: native (the env's batched vector env) gives the same trajectories and parameters as dummy; PPO
  # steps/s measured 0.8x, 1.0x and 1.2x of dummy in three runs (noise: the env is ~10-15 % of PPO's time),
  # so the default stays dummy (one monitor file per copy). Use --vec-env native for many copies.
  n_timesteps: 200000
  gamma: 0.99

SDM/PlungeTrack-v0:
  n_timesteps: 500000
  gamma: 0.995

SDM/AlphaTrack-v0:
  # angle-of-attack captures to 25 deg: the same short-period time scale as PitchTrack (gamma 0.99, a 2 s horizon
  # over the 0.5 s preview), but a larger state space to cover (alpha -10..30 deg, vortex breakdown, Mach bleeding
  # in the pulls), so a longer budget
  n_timesteps: 1000000
  gamma: 0.99

# the rl-zoo tuned values, kept to check the pipeline against a known result
Pendulum-v1:
  n_envs: 4
  n_timesteps: 100000
  n_steps: 1024
  batch_size: 64
  gamma: 0.9
  learning_rate: 1.0e-3
  use_sde: true
  sde_sample_freq: 4
  policy_kwargs:
    net_arch: [64, 64]
    activation_fn: tanh
