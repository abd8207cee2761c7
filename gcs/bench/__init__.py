"""Benchmarks: solvers measured against each other and against proven optima."""
