# uav-replan simulator settings: `mavlink-sim run` (--config FILE).
# Every setting is listed with its default, so this file as it is changes nothing.
# Precedence: these defaults < this file < UAV_SIM_<NAME> environment variables < flags
# (UAV_SIM_SPEEDUP=10 overrides `speedup:` here; --speedup 10 overrides both).
# The settings may also sit under a `sim:` key, so one file can hold the GCS's and the agent's.

scenario: default         # the scenario flown: a shipped name or a YAML file
speedup: 1.0              # vehicle clock / wall clock, 0.01..10000 (real time while holding)
start_at_s: null          # fly the mission headless to this flight time, then go live; null: no
stagger_s: 0.0            # with vehicles > 1 and start_at_s: vehicle N starts (N-1) x this earlier
seed: 0                   # seed of the gusts (vehicle N uses seed + N - 1)
flavour: px4              # px4 or ardupilot: mission numbering and flight modes
autostart: false          # upload the scenario's mission to itself, arm, take off and fly it
vehicles: 1               # sysids 1..N in one process, 1..50

# Links: a ground-station and a companion (agent) link per vehicle, udpout to 127.0.0.1 on
# these ports (vehicle N on port + 2 (N - 1)), or, for one vehicle, the URLs in `links`
# (udpout:HOST:PORT or udpin:HOST:PORT, optionally ,policy=require_signed|accept_unsigned).
gcs_port: 14550           # 1..65535
companion_port: 14540     # 1..65535
links: []                 # replace the default links (one vehicle); in the environment comma-separated

until_s: null             # stop at this vehicle time, s; null: run until stopped
exit_on_end: false        # stop once every vehicle has landed or failed
gust_sigma_m_s: 0.3       # gust strength, m/s, 0..20
log_format: auto          # text (timestamped), journal (for journald) or auto (journal under systemd)
