# The shipped city scenario with a milder fault (3 A instead of 8 A, sensed, at 300 s): from
# the flight's hover point the 8 A load leaves no feasible plan, this one does; used by
# bench/bench_latency.py to time a city replan that has a plan.
kind: scenario
name: city-3a
description: the city with a 3 A (sensed) parasitic load at 300 s, for the replan latency benchmark
environment: ../../missions/data/environments/city.yaml
vehicle:
  past_flights: 80
  battery: {series_cells: 4, parallel_cells: 4, cell_capacity_ah: 2.2, cell_cutoff_v: 2.5}
trajectory: loop_a
direction: as_listed
wind: {force_n: 3.5, from_deg: 90.0}
fault: {type: parasitic_load, onset_s: 300.0, magnitude: 3.0, sensed: true}
replanning: {cutoff_m: 25.0, keep_originals_minus: 1, dwell_s: 85.0}
replan_point:
  east_m: 346.49
  north_m: 346.18
  alt_m: 30.0
  next_index: 8
  elapsed_s: 323
  limits: {distance_m: 9200.0, time_s: 767, energy_wh: 46.1}
