algo: ppo
env: SDM/PitchTrack-v0
env_options:
  aero_model: indicial
seed: 2
total_timesteps: 500000
n_envs: 8
vec_env: dummy
policy: MlpPolicy
normalize: false
hyperparams:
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
  learning_rate: 0.0003
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs:
    net_arch:
    - 64
    - 64
    activation_fn: tanh
    log_std_init: -1.0
hyperparams_source:
  file: /work/main/agents/hyperparams/ppo.yml
  sections:
  - default
  - SDM/PitchTrack-v0
  overrides: {}
eval:
  episodes: 10
  seed: 1000
device: cpu
out_dir: /work/runs/study/pitchtrack-ppo-s2
command:
- /root/.pyenv/versions/3.11.7/bin/python
- agents/study.py
- train
- --runs
- /work/runs/study
- --tasks
- pitchtrack
- alphatrack
- plungetrack
versions:
  python: 3.11.7
  platform: Linux-6.18.44-fc-v3296-x86_64-with-glibc2.36
  sdm_env: 0.1.0
  gymnasium: 1.4.0
  stable_baselines3: 2.9.2
  torch: 2.13.0+cpu
  numpy: 2.4.6
