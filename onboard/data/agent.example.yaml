# uav-replan onboard agent settings: `onboard run --config FILE`.
# Every setting is listed with its default, so this file as it is changes nothing
# (`onboard run --scenario S` takes the pack and the margins from the scenario instead).
# Precedence: the defaults (or the scenario's) < this file < UAV_AGENT_* environment variables
# < flags. A variable names the section and the field: UAV_AGENT_POLICY__MAX_REPLANS=3,
# UAV_AGENT_LINK__CONNECT=/dev/ttyACM0,921600; top-level fields have no section:
# UAV_AGENT_PERIOD_S=5. The settings may also sit under an `agent:` key, so one file can hold
# the GCS's too. Every number has a range (docs/reliability.md); outside it: exit 2.

period_s: 10.0            # estimator and policy cadence, vehicle seconds (0.1..3600)
seed: 0                   # the random seed of the remaining-useful-life Monte Carlo
# Log lines on stderr: text (with a timestamp), journal (none, with a <priority> prefix for
# journald), or auto: journal when stderr is systemd's journal stream (JOURNAL_STREAM).
log_format: auto

link:
  connect: udpin:0.0.0.0:14540   # the vehicle: udpin/udpout/tcp HOST:PORT or DEVICE[,BAUD]
  gcs: ""                        # a direct GCS link; empty: through the vehicle's router
  system_id: 1                   # the vehicle's system id, which the agent shares, 1..255
  component_id: 191              # MAV_COMP_ID_ONBOARD_COMPUTER, 1..255
  gcs_system_id: 255             # the one GCS the agent trusts and asks: the daemon's
                                 # system_id and component_id, 1..255
  gcs_component_id: 195          # MAV_COMP_ID_PATHPLANNER, not QGroundControl's 190
  peers: []                      # HOST:PORT a listening link always answers
  trusted: []                    # SYSID:COMPID also answered unsigned (0: any); besides these,
                                 # an unsigned link answers its autopilot and its GCS only

battery:                         # the pack (the shipped scenarios' by default)
  series_cells: 4                # 1..14
  parallel_cells: 4              # 1..10
  cell_capacity_ah: 2.2          # Ah per cell, 0.1..50
  cell_cutoff_v: 2.5             # V per cell, 2..4
  voltage_noise_v: 0.01          # the filter's voltage measurement noise, V
  current_noise_a: 0.2           # the filter's current measurement noise, A
  current_fallback: model        # no measured current (PX4 SITL, no sensor): model, or none

policy:
  margin_frac: 0.05              # replan when the battery's low band falls this short, 0..0.5
  hysteresis_frac: 0.03          # re-arm the shortfall trigger only past margin + this
  max_replans: 2                 # per flight; then RTL (or LAND) instead, 0..20
  plan_timeout_s: 30.0           # wait for a plan, vehicle seconds; then RTL or LAND
  min_plan_wait_wall_s: 5.0      # ... and never less wall time (a sped-up simulator's clock)
  min_replan_interval_s: 60.0    # no shortfall replan sooner after a resume, vehicle seconds
  home_margin_frac: 0.15         # end a wait for a plan once home is this close to out of reach
  resume_seq: 0                  # the item to resume at (PX4 numbering; ArduPilot: +1)
