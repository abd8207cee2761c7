"""Hostile input for robustness checks: valid-CRC frames with mutated payloads, and garbage.

Frames are built from random payload bytes for the message types a vehicle handles, so they
pass the CRC (crc_extra included) and decode into random field values; most are then aimed at
the vehicle, and commands at the ones it implements. Mission-replacing messages are turned to
the fence type so that a fuzz run can check the active mission is never touched.
"""

from __future__ import annotations

import struct
from collections.abc import Iterator
from typing import Any

import numpy as np

from missions.commands import MavCmd
from missions.mavlink import uav_replan_dialect as mavlink
from missions.mavlink.identity import GCS_COMPONENT_ID, GCS_SYSTEM_ID

TYPES = ("COMMAND_LONG", "COMMAND_INT", "SET_MODE", "MISSION_SET_CURRENT", "MISSION_COUNT",
         "MISSION_ITEM_INT", "MISSION_REQUEST_LIST", "MISSION_REQUEST_INT", "MISSION_REQUEST",
         "MISSION_CLEAR_ALL", "MISSION_ACK", "PING", "HEARTBEAT", "REPLAN_REQUEST",
         "REPLAN_STATUS", "PARAM_REQUEST_LIST", "REQUEST_DATA_STREAM", "SET_POSITION_TARGET_GLOBAL_INT")
KNOWN_COMMANDS = (int(MavCmd.COMPONENT_ARM_DISARM), int(MavCmd.NAV_TAKEOFF),
                  int(MavCmd.DO_SET_MODE), int(MavCmd.MISSION_START),
                  int(MavCmd.NAV_RETURN_TO_LAUNCH), int(MavCmd.NAV_LAND),
                  int(MavCmd.DO_REPOSITION), int(MavCmd.SET_MESSAGE_INTERVAL),
                  int(MavCmd.REQUEST_MESSAGE), 410, 520, 224)
_REPLACING = ("MISSION_COUNT", "MISSION_CLEAR_ALL", "MISSION_ITEM_INT")
_IDS = {name: getattr(mavlink, f"MAVLINK_MSG_ID_{name}") for name in TYPES}


class _Sink:
    def __init__(self) -> None:
        self.buf = b""

    def write(self, buf: bytes) -> None:
        self.buf = bytes(buf)


def raw_frame(msg_id: int, payload: bytes, *, seq: int, system: int, component: int) -> bytes:
    """A MAVLink 2 frame with a correct CRC around an arbitrary payload."""
    header = struct.pack("<BBBBBBBHB", 0xFD, len(payload), 0, 0, seq & 0xFF, system, component,
                         msg_id & 0xFFFF, msg_id >> 16)
    crc = mavlink.x25crc(header[1:] + payload)
    crc.accumulate(struct.pack("B", mavlink.mavlink_map[msg_id].crc_extra))
    return header + payload + struct.pack("<H", crc.crc)


class Fuzzer:
    def __init__(self, rng: np.random.Generator, *, system: int = GCS_SYSTEM_ID,
                 component: int = GCS_COMPONENT_ID,
                 vehicle_system: int = 1) -> None:
        self._rng = rng
        self._sink = _Sink()
        self._mav = mavlink.MAVLink(self._sink, srcSystem=system, srcComponent=component)
        self._parser = mavlink.MAVLink(None, 0, 0)
        self._parser.robust_parsing = True
        self._vehicle = vehicle_system
        self._seq = 0

    def _decode(self, frame: bytes) -> Any:
        msgs = self._parser.parse_buffer(frame) or []
        return next((m for m in msgs if m.get_type() != "BAD_DATA"), None)

    def mutated(self) -> bytes:
        """One valid-CRC frame with random field values."""
        rng = self._rng
        name = TYPES[int(rng.integers(len(TYPES)))]
        msg_id = _IDS[name]
        size = mavlink.mavlink_map[msg_id].unpacker.size
        payload = rng.bytes(size)
        self._seq += 1
        frame = raw_frame(msg_id, payload, seq=self._seq, system=GCS_SYSTEM_ID,
                          component=GCS_COMPONENT_ID)
        msg = self._decode(frame)
        if msg is None:
            return frame
        dangerous = name in _REPLACING and msg.mission_type in (0, 255)
        if rng.random() < 0.25 and not dangerous:
            return frame  # as random as it comes: targets, enums, NaN/inf floats
        if hasattr(msg, "target_system"):
            msg.target_system = self._vehicle
            msg.target_component = int(rng.choice([0, 1]))
        if name in ("COMMAND_LONG", "COMMAND_INT") and rng.random() < 0.7:
            msg.command = int(rng.choice(KNOWN_COMMANDS))
        if name in _REPLACING and msg.mission_type in (0, 255):
            msg.mission_type = 1
        try:
            self._mav.send(msg)
        except Exception:  # some random values do not re-pack (e.g. char fields): send raw
            return frame
        return self._sink.buf

    def garbage(self) -> bytes:
        """Random bytes, now and then starting like a MAVLink frame."""
        rng = self._rng
        data = rng.bytes(int(rng.integers(1, 300)))
        if rng.random() < 0.5:
            data = bytes([0xFD if rng.random() < 0.7 else 0xFE]) + data
        return data

    def stream(self, count: int, *, garbage_share: float = 0.2) -> Iterator[bytes]:
        for _ in range(count):
            yield self.garbage() if self._rng.random() < garbage_share else self.mutated()
