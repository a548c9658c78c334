agents:
- CQL
- CQL+BC
- CQL-HS
- CQL-E
- CQL-AR
seeds: 5
variants:
- name: steps-3200
  note: study-cpu's schedule (its runs are the suite's)
  train: null
  agents: null
  seeds: null
- name: batch-128
  note: study-cpu's schedule with half the batch (half the transitions seen)
  train:
    cql:
      batch_size: 128
  agents: null
  seeds: null
- name: lr-half
  note: study-cpu's schedule with both learning rates halved
  train:
    cql:
      actor_lr: 0.00005
      critic_lr: 0.00015
  agents: null
  seeds: null
