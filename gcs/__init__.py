"""gcs: the ground-station side: planner, benchmarks, campaigns and the replan daemon."""
