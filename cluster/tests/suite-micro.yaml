# micro: the cluster tests' suite (cluster/tests), smaller than tiny so a one-process run and
# two cluster runs fit in a few minutes of CI; too small for any comparison of agents.
name: micro
seed: 0
seeds: 1
synth:
  scenarios: 30
  seed: 0
  shard_size: 10
split:
  eval_fraction: 0.2
  max_eval: 4
  validation_fraction: 0.1
featurize: {}
scoring: {}
scouts:
  net: { embed_dim: 16, heads: 4, hidden: [64, 32], share_encoder: false }
  lr: 0.001
  weight_decay: 0.00001
  batch_size: 128
  epochs: 1
  samples_per_scenario: 4
train:
  cql:
    net: { embed_dim: 16, heads: 4, hidden: [64, 64], share_encoder: false }
    steps: 6
    batch_size: 64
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
    bc_ramp_steps: 4
  log_every: 3
  validate_every: 3
  checkpoint_every: 3
  validation_transitions: 64
  device: auto
eval:
  sim_agents: log_replay
  batch_size: 8
  bootstrap_resamples: 200
  log_episodes: 1
