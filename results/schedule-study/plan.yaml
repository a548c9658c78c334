agents:
- CQL
- CQL+BC
- CQL-HS
- CQL-E
- CQL-AR
seeds: 5
variants:
- name: study-cpu
  note: 'study-cpu''s schedule: 1,600 updates, ramp over 40 % of the run (the method''s 200k of 510k)'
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
- name: ramp-83
  note: the BC ramp over 83 % of the run (quick's share); plain CQL has no ramp and is left out
  train:
    cql:
      bc_ramp_steps: 1328
  agents:
  - CQL+BC
  - CQL-HS
  - CQL-E
  - CQL-AR
  seeds: null
- name: steps-3200
  note: twice the updates, the ramp still 40 % of the run; plain CQL, flat by 1,600 updates, is left out
  train:
    cql:
      steps: 3200
      bc_ramp_steps: 1280
    validate_every: 320
    checkpoint_every: 320
  agents:
  - CQL+BC
  - CQL-HS
  - CQL-E
  - CQL-AR
  seeds: null
- name: batch-128
  note: half the batch, the same number of updates (half the transitions seen)
  train:
    cql:
      batch_size: 128
  agents: null
  seeds: null
- name: lr-half
  note: both learning rates halved
  train:
    cql:
      actor_lr: 0.00005
      critic_lr: 0.00015
  agents: null
  seeds: null
