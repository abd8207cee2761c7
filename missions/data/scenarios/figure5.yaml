# The paper's Figure 5/6 scenario for the GA ablation: a series cell loss at 135 s, clockwise.
kind: scenario
name: figure5
description: Figure 5 - series cell loss at 135 s, clockwise (the ablation's scenario)
environment: ../environments/urban.yaml
vehicle:
  # 4S4P of 2.2 Ah cells, 2.5 V cell cut-off (the datasheet floor): progpy's cell sags ~1 V at
  # 300 W headwind legs, so 4S3P or a 3.0 V cut-off fail mid-flight even without a fault.
  past_flights: 75
  battery: {series_cells: 4, parallel_cells: 4, cell_capacity_ah: 2.2, cell_cutoff_v: 2.5}
trajectory: loop_a
direction: clockwise
wind: {force_n: 3.0, from_deg: 200.0}
fault: {type: cell_loss, onset_s: 135.0, magnitude: 1, arrangement: series}
replanning:
  cutoff_m: 25.0
  keep_originals_minus: 1
  dwell_s: 85.0  # default hold where a waypoint names none
replan_point:
  east_m: 150.14
  north_m: 157.33
  alt_m: 30.0
  next_index: 2
  elapsed_s: 145.0
  limits: {distance_m: 2500.0, time_s: 949.0, energy_wh: 50.0}
