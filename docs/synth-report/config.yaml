scenarios: 2000
seed: 0
shard_size: 250
events:
  lead_hard_brake: 0.02
  cut_in: 0.015
  merge_conflict: 0.01
  pedestrian_step_out: 0.012
  red_light_runner: 0.01
  stalled_vehicle: 0.013
families:
  straight: 0.25
  curved: 0.25
  merge: 0.2
  intersection: 0.3
sdc:
  parked: 0.15
  waiting: 0.25
  congested: 0.35
  depart_after_s:
  - 1.0
  - 8.0
  congested_speed_factor:
  - 0.08
  - 0.35
  intersection_green: 0.2
max_attempts: 64
