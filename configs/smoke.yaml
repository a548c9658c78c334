# smoke: the whole pipeline in a few minutes on 2 CPU cores (what CI runs). Too small to
# compare agents; it proves every stage runs and writes well-formed outputs.
name: smoke
seed: 0
seeds: 1
synth:
  scenarios: 200
  seed: 0
  shard_size: 100
split:
  eval_fraction: 0.15
  max_eval: 30
  validation_fraction: 0.1
featurize: {}
scoring: {}
scouts:
  net: { embed_dim: 16, heads: 4, hidden: [64, 32], share_encoder: false }
  lr: 0.001
  weight_decay: 0.00001
  batch_size: 128
  epochs: 2
  samples_per_scenario: 8
train:
  cql:
    net: { embed_dim: 16, heads: 4, hidden: [64, 64], share_encoder: false }
    steps: 150
    batch_size: 128
    actor_lr: 0.0003
    critic_lr: 0.0003
    weight_decay: 0.0
    gamma: 0.9
    tau: 0.005
    alpha: 2.0
    num_sampled_actions: 10
    policy_noise: 0.1
    grad_clip_norm: 1.0
    bc: true
    bc_lambda_start: 0.01
    bc_ramp_steps: 100
  log_every: 10
  validate_every: 50
  checkpoint_every: 50
  validation_transitions: 512
  device: auto
eval:
  sim_agents: log_replay
  batch_size: 32
  bootstrap_resamples: 2000
  log_episodes: 1
