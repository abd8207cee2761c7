# The paper's Figure 4: a series cell loss 207 s into the flight, just after the 3rd waypoint,
# flying counter-clockwise. Without replanning the UAV reaches all 12 waypoints and fails short of
# base; with replanning it drops an original, adds alternates and lands at base.
kind: scenario
name: default
description: Figure 4 - series cell loss at 207 s after the 3rd waypoint, counter-clockwise
environment: ../../../../missions/data/environments/urban.yaml
vehicle:
  # 4S4P of 2.2 Ah cells, 2.5 V cell cut-off (the datasheet floor): progpy's cell sags ~1 V at
  # 300 W headwind legs, so 4S3P or a 3.0 V cut-off fail mid-flight even without a fault.
  past_flights: 65
  battery: {series_cells: 4, parallel_cells: 4, cell_capacity_ah: 2.2, cell_cutoff_v: 2.5}
trajectory: loop_c
direction: counter_clockwise
wind: {force_n: 2.5, from_deg: 250.0}
fault: {type: cell_loss, onset_s: 207.0, magnitude: 1, arrangement: series}
replanning:
  reward_original: 5
  reward_alternate: 1
  cutoff_m: 25.0
  keep_originals_minus: 1
  dwell_s: 85.0  # default hold where a waypoint names none
  agent_margin_frac: 0.05
  gcs_margin_frac: 0.08  # the risk study (README): smallest margin as safe as rtl (200 draws; 1,000 checked)
# One-shot planning (gcs plan): hovering at the 3rd waypoint once the fault is detected, with the
# onboard estimate of what the degraded pack has left.
replan_point:
  east_m: 1e12
  north_m: 42.5
  alt_m: 30.0
  next_index: 3
  elapsed_s: 217.0
  limits: {distance_m: 2500.0, time_s: 956.0, energy_wh: 51.0}
