# paper: the study's full schedule (method.md §8 `paper` preset, appendix values) for a GPU.
# Point --data at a WOMD copy (Scenario shards) to reproduce the study; with the built-in
# corpus it uses 10,000 synthetic scenarios.
name: paper
seed: 0
seeds: 5
synth:
  scenarios: 10000
  seed: 0
  shard_size: 250
split:
  eval_fraction: 0.1
  max_eval: 1000
  validation_fraction: 0.05
featurize: {}
scoring: {}
scouts:
  net: { embed_dim: 128, heads: 4, hidden: [256, 128], share_encoder: false }
  lr: 0.0001
  weight_decay: 0.00001
  batch_size: 256
  epochs: 20
  samples_per_scenario: 2
train:
  cql:
    net: { embed_dim: 64, heads: 4, hidden: [128, 128], share_encoder: false }
    steps: 510000
    batch_size: 512
    actor_lr: 0.00001
    critic_lr: 0.00003
    weight_decay: 0.0
    gamma: 0.9
    tau: 0.005
    alpha: 2.0
    num_sampled_actions: 10
    policy_noise: 0.1
    grad_clip_norm: 1.0
    bc: true
    bc_lambda_start: 0.01
    bc_ramp_steps: 200000
  log_every: 500
  validate_every: 10000
  checkpoint_every: 10000
  validation_transitions: 4096
  device: cuda
eval:
  sim_agents: log_replay
  batch_size: 128
  bootstrap_resamples: 2000
  log_episodes: 5
