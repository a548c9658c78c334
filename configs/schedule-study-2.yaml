# The schedule study on the current synthetic corpus (with off-street background, #19),
# docs/schedule-study.md "Batch size and learning rate":
#   orchestrator schedule-study --preset study-cpu --plan configs/schedule-study-2.yaml --out results/schedule-study-2
# Each variant is a patch of the preset's train section (3,200 updates, BC ramp over 1,280).
# `steps-3200` is the preset's own schedule: its runs are results/study-cpu's training, not
# trained again. The two others change one value each, for plain CQL, CQL+BC and one curated
# agent per family, five seeds each.
agents: [CQL, CQL+BC, CQL-HS, CQL-E, CQL-AR]
seeds: 5
variants:
  - name: steps-3200
    note: "study-cpu's schedule (its runs are the suite's)"
  - name: batch-128
    note: "study-cpu's schedule with half the batch (half the transitions seen)"
    train: { cql: { batch_size: 128 } }
  - name: lr-half
    note: "study-cpu's schedule with both learning rates halved"
    train: { cql: { actor_lr: 0.00005, critic_lr: 0.00015 } }
