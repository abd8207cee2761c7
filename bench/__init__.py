"""Every benchmark of uav-replan, in one package.

- ``bench.planner``: the planner benchmarks behind ``gcs bench ablation|anytime|sweep|op``;
- ``bench.onboard``: the onboard benchmark behind ``onboard bench`` (the flight driver,
  ``flights``, and its scoring, ``score``);
- ``bench/bench_*.py``: scripts, run from a checkout as ``.venv/bin/python bench/bench_X.py``;
  each prints a table or a summary and writes JSON. Each puts the repository first on
  ``sys.path`` before it imports the project, so that ``bench/onboard/`` beside it never
  stands in for the ``onboard`` package.

A composition root like ``campaigns``: it may import every other package, and none imports it
but the two command-line hooks (``gcs bench`` and ``onboard bench``), inside their handlers
(tests/test_architecture.py).
"""
