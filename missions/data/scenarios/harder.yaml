# A harder replan: a parasitic load early in a long zig-zag loop leaves too little energy for the
# originals; the optimum drops several of them and a greedy plan falls short of it.
kind: scenario
name: harder
description: parasitic load (8 A, sensed) at 120 s on the long loop; the optimum drops originals
environment: ../environments/urban.yaml
vehicle:
  # 4S4P of 2.2 Ah cells, 2.5 V cell cut-off (the datasheet floor): progpy's cell sags ~1 V at
  # 300 W headwind legs, so 4S3P or a 3.0 V cut-off fail mid-flight even without a fault.
  past_flights: 80
  battery: {series_cells: 4, parallel_cells: 4, cell_capacity_ah: 2.2, cell_cutoff_v: 2.5}
trajectory: loop_b
direction: counter_clockwise
wind: {force_n: 3.5, from_deg: 90.0}
fault: {type: parasitic_load, onset_s: 120.0, magnitude: 8.0, sensed: true}
replanning:
  cutoff_m: 25.0
  keep_originals_minus: 1
  dwell_s: 85.0  # default hold where a waypoint names none
replan_point:
  east_m: 110.3
  north_m: 108.84
  alt_m: 30.0
  next_index: 2
  elapsed_s: 130.0
  limits: {distance_m: 2000.0, time_s: 858.0, energy_wh: 45.0}
