"""`gcs demo`'s implementation: the simulator, agent and daemon as processes on loopback, the two
flights without and with replanning, their records and the three-panel figure (the command's
arguments are in gcs.cli.demo)."""
