"""Campaigns: the paper's fault experiments as a Monte Carlo co-simulation.

A composition root: it joins the simulator, the onboard agent and the planner in one process,
which ``gcs`` and ``onboard`` may not do themselves. No part imports it but its CLI hook
(``gcs campaign``) and the benchmarks (``bench``, the other composition root).
"""
