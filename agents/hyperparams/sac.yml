# SAC hyperparameters (stable-baselines3); layout and time-scale reasoning as in ppo.yml:
# 50 Hz control, 1000-step episodes, gamma 0.99 (2 s horizon) for pitch and 0.995 (4 s) for plunge.
# Off-policy: one copy of the env (n_envs 1), one gradient step per env step. On 2 CPU cores SAC runs at
# ~55-90 steps/s, so 50k steps (50 episodes) is 10-15 min; a replay buffer of 300k steps holds every step of
# such a run. learning_starts 2000 = two random-action episodes before the first update.
#
# action_smoothness: the CAPS terms (Mysore et al., ICRA 2021; agents/smoothness.py) in the actor loss,
# 1.0 * |mu(s_t) - mu(s_t+1)| + 0.5 * |mu(s) - mu(s + N(0, 0.05^2))|. Without them the deterministic policy
# chatters: PitchTrack M 0.5, sdm-f16, 30k steps, seed 0, 20 evaluation episodes (seeds 1000-1019):
#   plain SAC            RMS pitch error 0.518 deg, RMS elevator rate 27.8 deg/s, return 926.2
#   with these terms     RMS pitch error 0.264 deg, RMS elevator rate 0.99 deg/s, return 982.3
#   same, seed 1         RMS pitch error 0.327 deg, RMS elevator rate 1.29 deg/s, return 974.1
#   built-in PID         RMS pitch error 0.505 deg, RMS elevator rate 1.42 deg/s, return 944.0
# (the task's reward unchanged; one setting of the weights tried, not tuned; the 50k default length below was
# not measured with them). gSDE (use_sde, train_freq/gradient_steps 64) did not help at 30k steps (RMS error
# 2.0 deg, rate 25 deg/s); a 10x control-rate reward weight also works (0.29 deg, 0.90 deg/s) but changes the
# task, so it is not the default. Measurements: agents/README.md.

default:
  n_envs: 1
  n_timesteps: 50000
  policy: MlpPolicy
  vec_env: dummy
  learning_rate: 3.0e-4
  buffer_size: 300000
  learning_starts: 2000
  batch_size: 256
  tau: 0.005
  gamma: 0.99
  train_freq: 1
  gradient_steps: 1
  ent_coef: auto
  action_smoothness: {temporal: 1.0, spatial: 0.5, sigma: 0.05}
  policy_kwargs:
    net_arch: [256, 256]

SDM/PitchTrack-v0:
  gamma: 0.99

SDM/PlungeTrack-v0:
  n_timesteps: 100000
  gamma: 0.995

Pendulum-v1:
  n_timesteps: 20000
  learning_rate: 1.0e-3
  learning_starts: 1000
