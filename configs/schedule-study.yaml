# The schedule study of study-cpu (docs/schedule-study.md):
#   orchestrator schedule-study --preset study-cpu --plan configs/schedule-study.yaml --out results/schedule-study
# Every variant keeps the method's structure (BC weight from 0.01 to 1 over a ramp, then a
# purely Q-driven actor; one schedule for all agents) and changes values. The first variant is
# study-cpu's own schedule, so its runs are the suite's (trained once).
agents: [CQL, CQL+BC, CQL-HS, CQL-E, CQL-AR]
seeds: 5
variants:
  - name: study-cpu
    note: "study-cpu's schedule: 1,600 updates, ramp over 40 % of the run (the method's 200k of 510k)"
    agents: [CQL, CQL+BC, CQL-H, CQL-HS, CQL-E, CQL-ES, CQL-AR, CQL-ARS]
    seeds: 8
  - name: ramp-83
    note: "the BC ramp over 83 % of the run (quick's share); plain CQL has no ramp and is left out"
    agents: [CQL+BC, CQL-HS, CQL-E, CQL-AR]
    train: { cql: { bc_ramp_steps: 1328 } }
  - name: steps-3200
    note: "twice the updates, the ramp still 40 % of the run; plain CQL, flat by 1,600 updates, is left out"
    agents: [CQL+BC, CQL-HS, CQL-E, CQL-AR]
    train: { cql: { steps: 3200, bc_ramp_steps: 1280 }, validate_every: 320, checkpoint_every: 320 }
  - name: batch-128
    note: "half the batch, the same number of updates (half the transitions seen)"
    train: { cql: { batch_size: 128 } }
  - name: lr-half
    note: "both learning rates halved"
    train: { cql: { actor_lr: 0.00005, critic_lr: 0.00015 } }
