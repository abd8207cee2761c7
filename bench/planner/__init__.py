"""The planner benchmarks behind ``gcs bench``: solvers measured against each other and against
proven optima (``commands`` holds the handlers gcs/cli/bench.py calls)."""
