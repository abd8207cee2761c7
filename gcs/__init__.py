"""gcs: the ground-station side: the planners, the replan daemon and the ``gcs`` command line."""
