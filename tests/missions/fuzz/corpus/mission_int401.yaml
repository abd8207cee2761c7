# A hand-written mission: commands and frames by name or by number.
kind: mission
version: 1
flavour: ardupilot
home: {lat_deg: -35.3632621, lon_deg: 149.1652374, alt_amsl_m: 584.09}
cruise_speed_m_s: 10000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000
hover_speed_m_s: 4.0
items:
  - command: NAV_TAKEOFF
    params: [0, 0, 0, .nan]
    lat_deg: -35.3632621
    lon_deg: 149.1652374
    alt_m: 15
  - command: MAV_CMD_NAV_WAYPOINT      # the MAVLink prefix is accepted too
    frame: GLOBAL_RELATIVE_ALT
    params: [3, 0, 0, .nan]            # hold 3 s, keep heading
    lat_deg: -35.36255123
    lon_deg: 149.16432109
    alt_m: 30
  - command: 178                       # DO_CHANGE_SPEED by number
    frame: 2
    params: [1, 6.5, -1, 0]
    x: 0
    y: 0
    z: .nan
  - command: NAV_WAYPOINT
    lat_deg: -35.36398765
    lon_deg: 149.16598765
    alt_m: 30
    autocontinue: false
  - command: NAV_LAND
    params: [0, 0, 0, .nan]
    lat_deg: -35.3632621
    lon_deg: 149.1652374
    alt_m: 0
fence:
  circles:
    - {inclusion: true, lat_deg: -35.3632621, lon_deg: 149.1652374, radius_m: 300}
rally:
  - {lat_deg: -35.3625, lon_deg: 149.1655, alt_rel_m: 20}
