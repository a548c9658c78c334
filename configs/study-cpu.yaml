# study-cpu: the study on 2 CPU cores in about two hours. Eight seeds, because with Holm's
# correction over the six curated agents at alpha 0.05 the exact sign-flip test over seeds
# can reject only when 2 / 2^S <= 0.05 / 6, i.e. S >= 8 (docs/evaluation.md, Statistics).
# The data, scores and networks are quick's (the same cached stages); training runs 3,200
# updates, the length the schedule study (docs/schedule-study.md) found the agents with a BC
# term need to settle (at 1,600 they were still improving), with the method's ramp share (40 %
# of the run, as 200k of 510k); every run is validated in closed loop on all 100 validation
# scenarios every 10 % of training. The evaluation corpus holds ~300 event scenarios. Both
# checkpoints are evaluated: the final weights (the method) and, as a sensitivity run, each
# run's best closed-loop validation.
name: study-cpu
seed: 0
seeds: 8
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
    steps: 3200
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
    bc_ramp_steps: 1280
  log_every: 20
  validate_every: 320
  checkpoint_every: 320
  validation_transitions: 2048
  device: auto
  validation_rollouts: 100
eval:
  sim_agents: log_replay
  batch_size: 64
  bootstrap_resamples: 2000
  log_episodes: 2
  # The same agents again with IDM traffic (rear-end exposure under log replay).
  sensitivity_sim_agents: idm
  # Each run's weights at its best closed-loop validation, beside the final ones.
  sensitivity_checkpoint: best_validation
# The evaluation corpus: 600 scenarios from their own seed, half of them holding an event, so
# the long-tail stratum has ~300 episodes per seed; totals are weighted back to the training
# corpus' event share.
eval_corpus:
  scenarios: 600
  seed: 1000
  event_share: 0.5
  min_event_scenarios: 280
# Real WOMD scenes (../shared/, never copied into the repository): every run and reference
# row evaluated on them too, under results/<name>/womd-real/; skipped, with a line in the
# report, where the folder is absent.
eval_sets:
  - name: womd-real
    data: ["../shared/data/womd-real/"]
    optional: true
