# tiny: the end-to-end tests' suite (tests/run_suite.rs), smaller than smoke so the
# kill-and-resume test can run it three times in CI.
name: tiny
seed: 0
seeds: 1
synth:
  scenarios: 60
  seed: 0
  shard_size: 30
split:
  eval_fraction: 0.2
  max_eval: 12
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
    steps: 40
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
    bc_ramp_steps: 30
  log_every: 5
  validate_every: 20
  checkpoint_every: 10
  validation_transitions: 128
  device: auto
eval:
  sim_agents: log_replay
  batch_size: 32
  bootstrap_resamples: 2000
  log_episodes: 1
  sensitivity_sim_agents: idm
  sensitivity_checkpoint: best_validation
  backend: native
# A separate evaluation corpus with its events over-sampled (the long-tail strata).
eval_corpus:
  scenarios: 16
  seed: 1000
  event_share: 0.5
  min_event_scenarios: 4
