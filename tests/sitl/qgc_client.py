"""A second ground station on the autopilot's GCS port, acting as QGroundControl does.

It runs as 255/190 (QGroundControl's and Mission Planner's identity), speaks plain common.xml
through pymavlink and nothing of our code: a heartbeat each second, the vehicle's mission
downloaded every few seconds, a rally point uploaded and read back now and then, and a record of
what the vehicle tells it (MISSION_CURRENT, MISSION_COUNT it did not ask for, STATUSTEXT).

pymavlink 2.4.50's common.xml predates MISSION_CURRENT.mission_id, MISSION_COUNT.opaque_id and
MISSION_ACK.opaque_id. Being MAVLink 2 extension fields they do not change CRC_EXTRA, so the
messages decode and the fields are read from the payload at their offsets in the current
common.xml (extension fields follow the base fields, in declaration order; a MAVLink 2 sender
truncates trailing zero bytes).
"""

from __future__ import annotations

import struct
import threading
import time
from dataclasses import dataclass, field
from typing import Any

GCS_SYSTEM_ID, QGC_COMPONENT_ID = 255, 190
MAV_TYPE_GCS, MAV_AUTOPILOT_INVALID = 6, 8
MISSION, RALLY = 0, 2  # MAV_MISSION_TYPE
MAV_MISSION_ACCEPTED = 0
MAV_MISSION_OPERATION_CANCELLED = 15  # ends a transfer the client gives up on
MAV_CMD_NAV_RALLY_POINT = 5100
MAV_FRAME_GLOBAL_RELATIVE_ALT = 3  # QGroundControl's rally frame; PX4's return reads 0 or 3
MAVLINK2_HEADER_BYTES = 10
# Byte offsets of the extension fields in the payload (current common.xml).
MISSION_CURRENT_MISSION_ID = 6  # seq u16, total u16, mission_state u8, mission_mode u8, id u32
MISSION_COUNT_OPAQUE_ID = 5  # count u16, target sys u8, comp u8, mission_type u8, id u32
MISSION_ACK_OPAQUE_ID = 4  # target sys u8, comp u8, type u8, mission_type u8, id u32
REQUEST_TIMEOUT_S = 1.5  # as QGroundControl: a request repeated after this, at most 5 times
REQUEST_TRIES = 5


def payload_u32(msg: Any, offset: int) -> int:
    """The little-endian uint32 at ``offset`` of a MAVLink 2 message's payload (0 if truncated)."""
    buf = bytes(msg.get_msgbuf())
    payload = buf[MAVLINK2_HEADER_BYTES:MAVLINK2_HEADER_BYTES + buf[1]] + bytes(8)
    return int(struct.unpack_from("<I", payload, offset)[0])


@dataclass(frozen=True, slots=True, kw_only=True)
class Item:
    command: int
    frame: int
    x: int
    y: int
    z: float
    params: tuple[float, float, float, float]
    autocontinue: int


@dataclass(frozen=True, slots=True, kw_only=True)
class Download:
    mission_type: int
    started_s: float  # time.time()
    finished_s: float
    count: int
    opaque_id: int  # MISSION_COUNT.opaque_id as the vehicle answered the request
    items: tuple[Item, ...]
    repeats: int  # requests sent again after a timeout
    restarts: int  # begun again because the vehicle announced another mission meanwhile
    error: str = ""  # empty: complete


@dataclass(frozen=True, slots=True, kw_only=True)
class Upload:
    mission_type: int
    started_s: float
    finished_s: float
    ack_type: int  # MISSION_ACK.type (-1: none came)
    opaque_id: int
    repeats: int


@dataclass(frozen=True, slots=True, kw_only=True)
class Text:
    at_s: float
    system_id: int
    component_id: int
    severity: int
    text: str


@dataclass(slots=True, kw_only=True)
class Seen:
    """Everything the client saw, appended as it happened (times from ``time.time()``)."""

    mission_ids: list[tuple[float, int, int]] = field(default_factory=list)  # (t, id, total)
    announced: list[tuple[float, int, int]] = field(default_factory=list)  # (t, count, id)
    downloads: list[Download] = field(default_factory=list)
    uploads: list[Upload] = field(default_factory=list)
    texts: list[Text] = field(default_factory=list)
    track: list[tuple[float, int, int, int]] = field(default_factory=list)  # t, lat, lon, rel mm


class _Restart(Exception):
    """The vehicle announced another mission in the middle of a download."""


class QgcClient:
    """The QGroundControl-like client, in a thread of its own until ``stop``."""

    def __init__(self, url: str, *, download_every_s: float = 5.0,
                 rally_every_s: float = 20.0, rally_lat_lon_e7: tuple[int, int]) -> None:
        from pymavlink import mavutil

        self.conn = mavutil.mavlink_connection(url, source_system=GCS_SYSTEM_ID,
                                               source_component=QGC_COMPONENT_ID)
        self.seen = Seen()
        self.download_every_s = download_every_s
        self.rally_every_s = rally_every_s
        self.rally = rally_lat_lon_e7
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="qgc-client", daemon=True)
        self._last_heartbeat_s = 0.0
        self._download_id: int | None = None  # the opaque id of the download under way
        self._asking_count = False  # a MISSION_COUNT now is the answer to our request
        self.failure: BaseException | None = None

    def start(self, *, heartbeat_timeout_s: float = 30.0) -> None:
        if self.conn.wait_heartbeat(timeout=heartbeat_timeout_s) is None:
            raise RuntimeError("the QGC-like client heard no heartbeat")
        # Position once a second, as QGroundControl asks for its map (SET_MESSAGE_INTERVAL).
        self.conn.mav.command_long_send(1, 1, 511, 0, 33, 1_000_000, 0, 0, 0, 0, 0)
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(timeout=30)

    def close(self) -> None:
        self.stop()
        self.conn.close()

    def download_now(self, mission_type: int = MISSION) -> Download:
        """One download from the calling thread, once the client's thread has stopped."""
        if self._thread.is_alive():
            raise RuntimeError("stop the client's thread first")
        done = self._download(mission_type)
        self.seen.downloads.append(done)
        return done

    # -- the thread ------------------------------------------------------------------------

    def _run(self) -> None:
        next_download = time.monotonic()
        next_rally = time.monotonic() + 2.0
        try:
            while not self._stop.is_set():
                now = time.monotonic()
                if now >= next_rally:
                    self.seen.uploads.append(self._upload_rally())
                    self.seen.downloads.append(self._download(RALLY))
                    next_rally = time.monotonic() + self.rally_every_s
                elif now >= next_download:
                    self.seen.downloads.append(self._download(MISSION))
                    next_download = time.monotonic() + self.download_every_s
                else:
                    self._pump(0.2)
        except BaseException as exc:  # noqa: BLE001 - reported by the test that reads it
            self.failure = exc

    def _beat(self) -> None:
        now = time.monotonic()
        if now - self._last_heartbeat_s >= 1.0:
            self.conn.mav.heartbeat_send(MAV_TYPE_GCS, MAV_AUTOPILOT_INVALID, 0, 0, 0)
            self._last_heartbeat_s = now

    def _pump(self, timeout_s: float) -> Any:
        """Receive one message (or none within ``timeout_s``), recording what the client notes."""
        self._beat()
        msg = self.conn.recv_match(blocking=True, timeout=timeout_s)
        if msg is None:
            return None
        kind, now = msg.get_type(), time.time()
        if msg.get_srcSystem() == 1 and msg.get_srcComponent() == 1:
            if kind == "MISSION_CURRENT":
                mission_id = payload_u32(msg, MISSION_CURRENT_MISSION_ID)
                if not self.seen.mission_ids or self.seen.mission_ids[-1][1:] != (
                        mission_id, msg.total):
                    self.seen.mission_ids.append((now, mission_id, int(msg.total)))
            elif kind == "GLOBAL_POSITION_INT" and (
                    not self.seen.track or now - self.seen.track[-1][0] >= 5.0):
                self.seen.track.append((now, int(msg.lat), int(msg.lon), int(msg.relative_alt)))
            elif kind == "MISSION_COUNT" and self._addressed(msg):
                opaque = payload_u32(msg, MISSION_COUNT_OPAQUE_ID)
                if self._asking_count:
                    pass
                elif self._download_id is None:
                    self.seen.announced.append((now, int(msg.count), opaque))
                elif opaque != self._download_id and msg.mission_type == MISSION:
                    self.seen.announced.append((now, int(msg.count), opaque))
                    raise _Restart()
        if kind == "STATUSTEXT":
            self.seen.texts.append(Text(at_s=now, system_id=msg.get_srcSystem(),
                                        component_id=msg.get_srcComponent(),
                                        severity=int(msg.severity), text=str(msg.text)))
        return msg

    @staticmethod
    def _addressed(msg: Any) -> bool:
        return (msg.target_system, msg.target_component) in (
            (GCS_SYSTEM_ID, QGC_COMPONENT_ID), (GCS_SYSTEM_ID, 0), (0, 0))

    def _expect(self, kinds: tuple[str, ...], timeout_s: float, *, mission_type: int,
                seq: int | None = None) -> Any:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            msg = self._pump(max(deadline - time.monotonic(), 0.01))
            if (msg is None or msg.get_type() not in kinds or msg.get_srcComponent() != 1
                    or not self._addressed(msg)):
                continue
            if getattr(msg, "mission_type", MISSION) != mission_type:
                continue
            if seq is not None and getattr(msg, "seq", None) != seq:
                continue
            return msg
        return None

    def _download(self, mission_type: int) -> Download:
        started, restarts, repeats = time.time(), 0, 0
        while True:
            try:
                return self._download_once(mission_type, started, restarts, repeats)
            except _Restart:
                restarts += 1
                self._download_id = None

    def _download_once(self, mission_type: int, started: float, restarts: int,
                       repeats: int) -> Download:
        mav = self.conn.mav

        def failed(error: str, count: int = -1) -> Download:
            self._download_id = None
            mav.mission_ack_send(1, 1, MAV_MISSION_OPERATION_CANCELLED, mission_type)
            return Download(mission_type=mission_type, started_s=started,
                            finished_s=time.time(), count=count, opaque_id=0, items=(),
                            repeats=repeats, restarts=restarts, error=error)

        count_msg = None
        for attempt in range(REQUEST_TRIES):
            repeats += attempt > 0
            mav.mission_request_list_send(1, 1, mission_type)
            self._asking_count = True
            try:
                count_msg = self._expect(("MISSION_COUNT",), REQUEST_TIMEOUT_S,
                                         mission_type=mission_type)
            finally:
                self._asking_count = False
            if count_msg is not None:
                break
        if count_msg is None:
            return failed("no MISSION_COUNT")
        count = int(count_msg.count)
        opaque = payload_u32(count_msg, MISSION_COUNT_OPAQUE_ID)
        if mission_type == MISSION:
            self._download_id = opaque
        items: list[Item] = []
        for seq in range(count):
            got = None
            for attempt in range(REQUEST_TRIES):
                repeats += attempt > 0
                mav.mission_request_int_send(1, 1, seq, mission_type)
                got = self._expect(("MISSION_ITEM_INT",), REQUEST_TIMEOUT_S,
                                   mission_type=mission_type, seq=seq)
                if got is not None:
                    break
            if got is None:
                return failed(f"no item {seq}", count)
            items.append(Item(command=int(got.command), frame=int(got.frame), x=int(got.x),
                              y=int(got.y), z=float(got.z),
                              params=(float(got.param1), float(got.param2),
                                      float(got.param3), float(got.param4)),
                              autocontinue=int(got.autocontinue)))
        mav.mission_ack_send(1, 1, MAV_MISSION_ACCEPTED, mission_type)
        self._download_id = None
        return Download(mission_type=mission_type, started_s=started, finished_s=time.time(),
                        count=count, opaque_id=opaque, items=tuple(items), repeats=repeats,
                        restarts=restarts)

    def _upload_rally(self) -> Upload:
        """One rally point (at the base, so a return is unchanged) as QGroundControl sends it."""
        mav, started, repeats = self.conn.mav, time.time(), 0
        lat, lon = self.rally
        ack = None
        for attempt in range(REQUEST_TRIES):
            repeats += attempt > 0
            mav.mission_count_send(1, 1, 1, RALLY)
            reply = self._expect(("MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"),
                                 REQUEST_TIMEOUT_S, mission_type=RALLY)
            if reply is None:
                continue
            if reply.get_type() == "MISSION_ACK":
                ack = reply
                break
            for item_try in range(REQUEST_TRIES):
                repeats += item_try > 0
                mav.mission_item_int_send(1, 1, 0, MAV_FRAME_GLOBAL_RELATIVE_ALT,
                                          MAV_CMD_NAV_RALLY_POINT, 0, 1, 0, 0, 0, 0, lat, lon,
                                          30.0, RALLY)
                ack = self._expect(("MISSION_ACK",), REQUEST_TIMEOUT_S, mission_type=RALLY)
                if ack is not None:
                    break
            break
        return Upload(mission_type=RALLY, started_s=started, finished_s=time.time(),
                      ack_type=-1 if ack is None else int(ack.type),
                      opaque_id=0 if ack is None else payload_u32(ack, MISSION_ACK_OPAQUE_ID),
                      repeats=repeats)
