"""The UDP impairment proxy (drop, duplicate, reorder, delay, corrupt, rate-limit datagrams on
loopback) and its command line, ``python -m mavlink_sim.impair``."""
