"""Plumbing for the hardening tests: keys, signed/unsigned/forged pymavlink clients, captured
frames for replay, and a mission upload driven over a pymavlink connection."""

from __future__ import annotations

import dataclasses
import logging
import os
import time
from pathlib import Path
from typing import Any

os.environ.setdefault("MAVLINK20", "1")

from pymavlink import mavutil  # noqa: E402

from missions.items import Flavour, ItemRow, rows_crc32  # noqa: E402
from missions.mavlink.dialect import mavlink_for  # noqa: E402
from missions.mavlink.identity import GCS_COMPONENT_ID, GCS_SYSTEM_ID  # noqa: E402
from missions.mavlink.mission_client import UploadClient  # noqa: E402
from missions.mavlink.signing import SigningKey, secure_link  # noqa: E402
from missions.mavlink.transfer import ProtocolTimeouts, TransferResult  # noqa: E402
from tests.mavlink_sim.live import wait_for as wait_for  # noqa: E402 (re-exported for the tests here)

PASSPHRASE = "uav-replan hardening test key"
KEY = SigningKey.from_passphrase(PASSPHRASE, source="test")
WRONG_KEY = SigningKey.from_passphrase("not the fleet's key", source="test-wrong")
FORGERIES = ("unsigned", "wrong_key", "replayed")
MISSION_REPLIES = ["MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK", "MISSION_COUNT",
                   "MISSION_ITEM_INT"]
FAST = ProtocolTimeouts(transfer_timeout_s=5.0)


def key_file(tmp: Path) -> Path:
    """The test key as a passphrase file, mode 600 (what an operator provisions)."""
    path = tmp / "signing.key"
    path.write_text(PASSPHRASE + "\n", encoding="utf-8")
    path.chmod(0o600)
    return path


def client(url: str, *, key: SigningKey | None, link_id: int = 1, system: int = GCS_SYSTEM_ID,
           component: int = GCS_COMPONENT_ID, wait_for_peer: bool = True) -> Any:
    """A pymavlink connection on our dialect, signed with ``key`` (None: unsigned).

    A udpin one waits (up to 5 s) for its peer's first datagram unless ``wait_for_peer`` is
    False (until then it cannot send; receiving works)."""
    conn = mavutil.mavlink_connection(url, source_system=system, source_component=component)
    mavlink_for(conn, source_system=system, source_component=component)
    if key is not None:
        secure_link(conn, key, policy="require_signed", link_id=link_id)
    if url.startswith("udpin:") and wait_for_peer:
        # udpin can only answer: wait for the vehicle's first datagram (even one we refuse).
        deadline = time.monotonic() + 5.0
        while getattr(conn, "last_address", None) is None and time.monotonic() < deadline:
            conn.recv_msg()
            time.sleep(0.01)
    return conn


class Recorder:
    """Wraps a connection's ``write`` so every frame it sends is kept (for a replay later)."""

    def __init__(self, conn: Any) -> None:
        self.frames: list[bytes] = []
        self._write = conn.write
        conn.write = self._record

    def _record(self, buf: bytes) -> None:
        self.frames.append(bytes(buf))
        self._write(buf)


def packed(conn: Any, msg: Any) -> bytes:
    """``msg`` framed (and signed, with the current timestamp) by ``conn`` but not sent."""
    buf = bytes(msg.pack(conn.mav))
    conn.mav.seq = (conn.mav.seq + 1) % 256
    return buf


def collect(conn: Any, seconds: float) -> list[Any]:
    """Everything ``conn`` decodes in the next ``seconds`` (BAD_DATA left out)."""
    out: list[Any] = []
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        msg = conn.recv_match(blocking=True, timeout=0.05)
        if msg is not None and msg.get_type() != "BAD_DATA":
            out.append(msg)
    return out


def upload(conn: Any, rows: tuple[ItemRow, ...], *, timeouts: ProtocolTimeouts = FAST,
           target_system: int = 1, limit_s: float = 10.0) -> TransferResult | None:
    """Drive an UploadClient over ``conn``; the result (None if it never finished)."""
    src = conn.mav.srcSystem, conn.mav.srcComponent
    machine = UploadClient(rows, target_system=target_system, target_component=1,
                           source_system=src[0], source_component=src[1], timeouts=timeouts)
    for m in machine.start(time.monotonic()):
        conn.mav.send(m)
    deadline = time.monotonic() + limit_s
    while not machine.done and time.monotonic() < deadline:
        msg = conn.recv_match(type=MISSION_REPLIES, blocking=True, timeout=0.02)
        now = time.monotonic()
        out = [] if msg is None else machine.on_message(msg, now)
        for m in out + machine.on_tick(now):
            conn.mav.send(m)
    return machine.result


def renumbered(rows: tuple[ItemRow, ...]) -> tuple[ItemRow, ...]:
    return tuple(dataclasses.replace(r, seq=k, current=int(k == 0)) for k, r in enumerate(rows))


def crc(rows: tuple[ItemRow, ...] | list[ItemRow]) -> tuple[int, int]:
    """(count, CRC32) of rows: NaN-safe identity, what the agent checks before flying them."""
    return len(rows), rows_crc32(rows, Flavour.PX4)


def refusals(records: list[logging.LogRecord], name: str, reason: str | None = None) -> int:
    """How many signing refusals of message ``name`` were logged (optionally for ``reason``)."""
    return sum(1 for r in records if r.name == "missions.mavlink.signing"
               and f"refused {name} " in r.getMessage()
               and (reason is None or reason in r.getMessage()))


REASONS = {"unsigned": "unsigned", "wrong_key": "bad signature",
           "replayed": "replayed or stale timestamp"}


def leaks_key(text: str) -> bool:
    """True if ``text`` shows the test key: the passphrase or the key's hex (either case)."""
    return PASSPHRASE in text or KEY.secret.hex() in text.lower()
