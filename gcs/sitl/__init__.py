"""Flying the replanning loop beside a real autopilot in software-in-the-loop (ArduCopter).

``autopilot`` starts the user's own SITL build at the scenario's origin with a vehicle and pack
that match the scenario; ``flight`` flies one mission beside it with the real tools (``gcs
upload``, ``onboard run``, ``gcs start``, ``gcs serve``), injects the scenario's fault through
the autopilot's own parameters and reads the outcome from what the autopilot reports.
"""
