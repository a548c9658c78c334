# quick: a meaningful comparison on a CPU in about 40 minutes (3 seeds, small networks).
name: quick
seed: 0
seeds: 3
synth:
  scenarios: 2000
  seed: 0
  shard_size: 250
split:
  eval_fraction: 0.1
  max_eval: 200
  validation_fraction: 0.05
featurize: {}
scoring: {}
scouts:
  net: { embed_dim: 32, heads: 4, hidden: [128, 64], share_encoder: false }
  lr: 0.0003
  weight_decay: 0.00001
  batch_size: 256
  epochs: 6
  samples_per_scenario: 4
train:
  cql:
    net: { embed_dim: 32, heads: 4, hidden: [128, 128], share_encoder: false }
    steps: 1200
    batch_size: 256
    actor_lr: 0.0001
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
    bc_ramp_steps: 1000
  log_every: 25
  validate_every: 250
  checkpoint_every: 250
  validation_transitions: 2048
  device: auto
eval:
  sim_agents: log_replay
  batch_size: 64
  bootstrap_resamples: 2000
  log_episodes: 2
  # The same agents again with IDM traffic (rear-end exposure under log replay).
  sensitivity_sim_agents: idm
# The evaluation corpus: 400 scenarios generated from their own seed with half of them
# holding an event, so the long-tail stratum has ~200 episodes per seed; totals are weighted
# back to the training corpus' event share. The split's evaluation share then trains.
eval_corpus:
  scenarios: 400
  seed: 1000
  event_share: 0.5
  min_event_scenarios: 150
# Real WOMD scenes (../shared/, never copied into the repository): every run and reference
# row evaluated on them too, under results/<name>/womd-real/; skipped, with a line in the
# report, where the folder is absent.
eval_sets:
  - name: womd-real
    data: ["../shared/data/womd-real/"]
    optional: true
