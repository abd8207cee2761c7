"""Explicit operator actions before departure: arm and start the uploaded mission.

The GCS never changes flight mode while replanning; this is what the operator does by hand at
the start of a flight, so `gcs start` is a separate, explicit command.
"""

from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass

os.environ.setdefault("MAVLINK20", "1")

from missions.mavlink.connection import open_mavlink  # noqa: E402
from missions.mavlink.dialect import mavlink_for  # noqa: E402
from missions.mavlink.identity import GCS_COMPONENT_ID, GCS_SYSTEM_ID  # noqa: E402
from missions.mavlink.signing import SigningKey, secure_link  # noqa: E402

MAV_CMD_COMPONENT_ARM_DISARM = 400
MAV_CMD_MISSION_START = 300
MAV_RESULT_ACCEPTED = 0
# Signing link id of `gcs start`: not 1, the first link of `gcs serve`, which runs beside it as
# the same 255/195. One signing stream per (link id, sysid, compid): two senders sharing one
# interleave their timestamps, and receivers refuse the older frames as replays.
OPERATOR_LINK_ID = 200


class OperatorError(RuntimeError):
    """The vehicle did not answer, or refused."""


@dataclass(frozen=True, slots=True, kw_only=True)
class StartResult:
    system_id: int
    armed_s: float
    started_s: float


def _command(conn: object, mav: object, *, target: int, command: int, params: list[float],
             timeout_s: float) -> None:
    for _attempt in range(3):
        mav.command_long_send(target, 1, command, 0, *params)  # type: ignore[attr-defined]
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            msg = conn.recv_match(type="COMMAND_ACK", blocking=True,  # type: ignore[attr-defined]
                                  timeout=max(deadline - time.monotonic(), 0.01))
            if msg is not None and msg.command == command and msg.get_srcSystem() == target:
                if msg.result != MAV_RESULT_ACCEPTED:
                    raise OperatorError(f"vehicle {target} refused command {command}: "
                                        f"result {msg.result}")
                return
    raise OperatorError(f"vehicle {target} did not acknowledge command {command}")


def arm_and_start(url: str, *, system_id: int = 1, wait_s: float = 10.0,
                  source_system: int = GCS_SYSTEM_ID,
                  source_component: int = GCS_COMPONENT_ID,
                  signing_key: SigningKey | None = None) -> StartResult:
    """Arm vehicle ``system_id`` and start its mission; raises OperatorError on refusal."""
    t0 = time.monotonic()
    conn = open_mavlink(url, source_system=source_system, source_component=source_component)
    try:
        mav = mavlink_for(conn, source_system=source_system, source_component=source_component)
        # Without a key too: it warns that this link runs unsigned.
        secure_link(conn, signing_key, policy="require_signed", link_id=OPERATOR_LINK_ID,
                    label=url)
        deadline = t0 + wait_s
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                raise OperatorError(f"no heartbeat from vehicle {system_id} on {url} in {wait_s} s")
            mav.heartbeat_send(6, 8, 0, 0, 4)
            hb = conn.recv_match(type="HEARTBEAT", blocking=True, timeout=min(left, 1.0))
            if hb is not None and hb.get_srcSystem() == system_id and hb.get_srcComponent() == 1:
                break
        nan = math.nan
        _command(conn, mav, target=system_id, command=MAV_CMD_COMPONENT_ARM_DISARM,
                 params=[1.0, 0.0, nan, nan, nan, nan, nan], timeout_s=1.0)
        armed = time.monotonic() - t0
        _command(conn, mav, target=system_id, command=MAV_CMD_MISSION_START,
                 params=[0.0, 0.0, nan, nan, nan, nan, nan], timeout_s=1.0)
        return StartResult(system_id=system_id, armed_s=armed, started_s=time.monotonic() - t0)
    finally:
        conn.close()
