name: quick
seed: 0
seeds: 3
synth:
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
  background:
    car_park_share: 0.45
    car_park_rows:
    - 1
    - 3
    car_park_occupancy: 0.65
    pedestrians:
    - 6
    - 32
  max_attempts: 64
split:
  eval_fraction: 0.1
  max_eval: 200
  validation_fraction: 0.05
featurize:
  reward:
    w_progress: 1.0
    w_safety: -1.0
    w_accel: -0.1
    w_jerk: -0.2
    w_lane: -0.5
    w_red_light: -5.0
    progress_speed_mps: 20.0
    safety_radius_m: 3.0
    accel_norm_mps2: 8.0
    jerk_norm_mps3: 10.0
    lane_norm_m: 1.5
    red_light_decay_m: 10.0
    red_light_min_speed_mps: 1.0
  train_scenarios: null
  chunk_scenarios: 64
scoring:
  heuristic:
    weights:
      volatility: 0.4
      interaction: 0.05
      offroad: 0.05
      lane: 0.47
      density: 0.03
    jerk_norm_mps3: 8.0
    yaw_accel_norm_radps2: 3.0
    interaction_norm_m2ps: 200.0
    offroad_threshold_m: 2.0
    lane_norm_m: 1.5
    density_norm_agents: 20.0
    scenario_quantile: 0.99
    grid_cell_m: 5.0
  ensemble:
    mode: in_fold
    num_scouts: 5
    split_seed: 0
    train_fraction: 0.6
    subset_method: balanced
    min_voters: 2
    fallback: error
    normalise_quantile: 0.99
    scenario_quantile: 0.99
  rarity:
    smoothing: 1.0
    normalise_quantile: 0.99
    scenario_quantile: 0.95
  hybrid:
    method: mean
    weights:
      heuristic: 1.0
      ensemble: 1.0
      rarity: 1.0
scouts:
  net:
    embed_dim: 32
    heads: 4
    hidden:
    - 128
    - 64
    share_encoder: false
  lr: 0.0003
  weight_decay: 0.00001
  batch_size: 256
  epochs: 6
  samples_per_scenario: 4
train:
  cql:
    net:
      embed_dim: 32
      heads: 4
      hidden:
      - 128
      - 128
      share_encoder: false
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
    mixed_precision: true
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
  sensitivity_sim_agents: idm
eval_corpus:
  scenarios: 400
  seed: 1000
  event_share: 0.5
  min_event_scenarios: 150
analysis:
  baseline: CQL+BC
  primary_endpoint: collision_rate_pct
  primary_protocol: study
  alpha: 0.05
  power: 0.8
gallery:
  disagreements: 1
  failures: 1
  mcap_entries: 1
  panel_px: 320
  filmstrip_frames: 4
eval_sets:
- name: womd-real
  data:
  - ../shared/data/womd-real/
  optional: true
