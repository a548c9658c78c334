# The schedule study of study-cpu (docs/schedule-study.md):
#   orchestrator schedule-study --preset study-cpu --plan configs/schedule-study.yaml --out results/schedule-study
# Every variant keeps the method's structure (BC weight from 0.01 to 1 over a ramp, then a
# purely Q-driven actor; one schedule for all agents) and changes values. Each variant is a
# patch of the preset's train section, which is now the 3,200-update schedule this study chose;
# the first two variants pin the earlier 1,600-update schedule, so their runs are those of
# results/schedule-study as committed (the earlier study-cpu run's training).
agents: [CQL, CQL+BC, CQL-HS, CQL-E, CQL-AR]
seeds: 5
variants:
  - name: steps-1600
    note: "1,600 updates, ramp over 40 % of the run (the method's 200k of 510k); study-cpu's first schedule"
    agents: [CQL, CQL+BC, CQL-H, CQL-HS, CQL-E, CQL-ES, CQL-AR, CQL-ARS]
    seeds: 8
    train: { cql: { steps: 1600, bc_ramp_steps: 640 }, validate_every: 160, checkpoint_every: 160 }
  - name: ramp-83
    note: "1,600 updates, the BC ramp over 83 % of the run (quick's share); plain CQL has no ramp and is left out"
    agents: [CQL+BC, CQL-HS, CQL-E, CQL-AR]
    train: { cql: { steps: 1600, bc_ramp_steps: 1328 }, validate_every: 160, checkpoint_every: 160 }
  - name: steps-3200
    note: "twice the updates, the ramp still 40 % of the run: study-cpu's schedule now (its runs are the suite's)"
    agents: [CQL, CQL+BC, CQL-H, CQL-HS, CQL-E, CQL-ES, CQL-AR, CQL-ARS]
    seeds: 8
  - name: batch-128
    note: "study-cpu's schedule with half the batch (half the transitions seen)"
    train: { cql: { batch_size: 128 } }
  - name: lr-half
    note: "study-cpu's schedule with both learning rates halved"
    train: { cql: { actor_lr: 0.00005, critic_lr: 0.00015 } }
