"""Who is who on the link: the MAVLink system and component ids uav-replan uses by default.

The GCS daemon is component MAV_COMP_ID_PATHPLANNER (195), "a component that finds an optimal
path between points", which no common ground station takes: QGroundControl and Mission Planner
both run as 255/190 (MAV_COMP_ID_MISSIONPLANNER), and a vehicle answers the mission protocol by
system and component id, so sharing theirs would hand one station's replies to the other. The
onboard agent is the vehicle's MAV_COMP_ID_ONBOARD_COMPUTER (191) on the vehicle's system id.
"""

from __future__ import annotations

import argparse

GCS_SYSTEM_ID = 255  # the conventional ground-station system id
GCS_COMPONENT_ID = 195  # MAV_COMP_ID_PATHPLANNER
AGENT_COMPONENT_ID = 191  # MAV_COMP_ID_ONBOARD_COMPUTER
QGC_COMPONENT_ID = 190  # MAV_COMP_ID_MISSIONPLANNER: QGroundControl's and Mission Planner's
MIN_ID, MAX_ID = 1, 255  # valid as a sender's system or component id


def check_id(value: object) -> int:
    """``value`` if it is an integer 1..255; ValueError saying what is wrong otherwise."""
    if isinstance(value, bool) or not isinstance(value, int) or not MIN_ID <= value <= MAX_ID:
        raise ValueError(f"must be an integer {MIN_ID}..{MAX_ID} (got {value!r})")
    return value


def parse_id(text: str) -> int:
    """A system or component id on the command line (argparse ``type=``; its error names the
    flag, so ``--system-id 300`` exits 2 with "argument --system-id: must be ... (got '300')")."""
    try:
        return check_id(int(text))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"must be an integer {MIN_ID}..{MAX_ID} (got {text!r})") from None
