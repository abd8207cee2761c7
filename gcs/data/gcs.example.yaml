# uav-replan GCS settings: `gcs serve`, `gcs upload` and `gcs start` (--config FILE).
# Every setting is listed with its default, so this file as it is changes nothing.
# Precedence: these defaults < this file < UAV_GCS_<NAME> environment variables < flags
# (UAV_GCS_WORKERS=4 overrides `workers:` here; --workers 4 overrides both).
# The settings may also sit under a `gcs:` key, so one file can hold the agent's too.

# Links, one per vehicle (or one for the vehicles and one for the agents' direct links):
# udpin:HOST:PORT, udpout:HOST:PORT, tcp:HOST:PORT or a serial DEVICE[,BAUD].
# In the environment: comma-separated (UAV_GCS_CONNECT=udpin:0.0.0.0:14550,/dev/ttyUSB0,57600).
connect:
  - udpin:0.0.0.0:14550
system_id: 255            # MAVLink system id this GCS sends as, 1..255
component_id: 195         # 1..255; MAV_COMP_ID_PATHPLANNER, not QGroundControl's 190;
                          # the agents trust exactly this identity (link.gcs_* in theirs)

# Planning
scenario: default         # the environment and vehicle planned for: a shipped name or a file
solver: beam+ga           # beam+ga, wide+ga, ga, ga+ls, exact or greedy
mods: ABCD                # the GA's modifications (ABCDE, AB, ..., vanilla)
seed: 0                   # the planner's random seed
deadline_s: null          # wall-clock planning deadline, s; null: the scenario's (1.5)
margin_frac: null         # safety margin in [0, 1), never below the agent's; null: the scenario's
round_trip_s: null        # hover until a new mission can start, s; null: the scenario's
flavour: null             # px4 or ardupilot mission numbering; null: from the heartbeat
workers: 2                # planner processes (or threads), at least 1
executor: process         # process (a spawned pool, warmed at start) or thread

# Where `gcs upload` records each vehicle's mission (vehicle-N.json) and `gcs serve` reads it.
# Empty: $XDG_STATE_HOME/uav-replan/gcs (~/.local/state/uav-replan/gcs; under the systemd unit
# /var/lib/uav-replan/gcs). A relative path here is taken from this file's folder; in
# UAV_GCS_STATE_DIR it must be absolute; --state-dir takes it from the working directory.
state_dir: ""

# Log lines on stderr: text (with a timestamp), journal (none, with a <priority> prefix for
# journald), or auto: journal when stderr is systemd's journal stream (JOURNAL_STREAM).
log_format: auto

# Links and the mission protocol, wall-clock seconds
heartbeat_period_s: 1.0   # this GCS's heartbeat
vehicle_timeout_s: 3.0    # heartbeat silence before a vehicle shows as lost
# Each wait for an answer is the retransmission timeout measured on the vehicle's link
# (smoothed round trip plus four deviations), doubled (at most twice) on timeouts; retries
# end at the replan's service deadline, or after upload_timeout_s for `gcs upload`.
initial_rto_s: 1.0        # the wait until the first round trip is measured
min_rto_s: 0.01           # the shortest wait
max_rto_s: 3.0            # the longest wait, doubled or not
upload_timeout_s: 120.0   # `gcs upload`: give up an unverified upload after this long

# Whom a listening (udpin) link answers: the senders of correctly signed frames on a signed link;
# on an unsigned one, frames from autopilots (x:1), agents (x:191) and ground stations (x:190).
# Each learnt peer is forgotten after 10 s of silence. These add to that:
peers: []                 # HOST:PORT addresses always answered, e.g. [192.168.1.20:14550]
trusted: []               # SYSID:COMPID identities also answered unsigned (0: any), e.g. ["0:158"]
