agents:
- CQL
- CQL+BC
- CQL-HS
- CQL-E
- CQL-AR
seeds: 5
variants:
- name: steps-1600
  note: 1,600 updates, ramp over 40 % of the run (the method's 200k of 510k); study-cpu's first schedule
  train:
    cql:
      steps: 1600
      bc_ramp_steps: 640
    validate_every: 160
    checkpoint_every: 160
  agents:
  - CQL
  - CQL+BC
  - CQL-H
  - CQL-HS
  - CQL-E
  - CQL-ES
  - CQL-AR
  - CQL-ARS
  seeds: 8
- name: ramp-83
  note: 1,600 updates, the BC ramp over 83 % of the run (quick's share); plain CQL has no ramp and is left out
  train:
    cql:
      steps: 1600
      bc_ramp_steps: 1328
    validate_every: 160
    checkpoint_every: 160
  agents:
  - CQL+BC
  - CQL-HS
  - CQL-E
  - CQL-AR
  seeds: null
- name: steps-3200
  note: 'twice the updates, the ramp still 40 % of the run: study-cpu''s schedule now (its runs are the suite''s)'
  train: null
  agents:
  - CQL
  - CQL+BC
  - CQL-H
  - CQL-HS
  - CQL-E
  - CQL-ES
  - CQL-AR
  - CQL-ARS
  seeds: 8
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
