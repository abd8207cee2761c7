# Every setting of the onboard agent at its default: the seed the input fuzzing mutates.
period_s: 10.0
seed: 0
log_format: auto
link:
  connect: udpin:0.0.0.0:14540
  gcs: ''
  system_id: 1
  component_id: 191
  gcs_system_id: 255
  gcs_component_id: 195
battery:
  series_cells: 4
  parallel_cells: 4
  cell_capacity_ah: 2.2
  cell_cutoff_v: 2.5
  voltage_noise_v: 0.01
  current_noise_a: 0.2
policy:
  margin_frac: 0.05
  hysteresis_frac: 0.03
  max_replans: 2
  plan_timeout_s: 30.0
  min_replan_interval_s: 60.0
  home_margin_frac: 0.15
  resume_seq: 0
