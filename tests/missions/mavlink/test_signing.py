"""MAVLink 2 signing: key loading, per-link policy, refusals (unsigned, wrong key, replay)."""

from __future__ import annotations

import asyncio
import hashlib
import logging
import socket
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from bench.bench_lossy import (
    GCS,
    VEHICLE,
    UdpLink,
    VehicleEndpoint,
    mission_rows,
    same_rows,
    upload_with_retries,
)
from missions.mavlink import uav_replan_dialect as mavlink
from missions.mavlink.dialect import mavlink_for
from missions.mavlink.identity import GCS_COMPONENT_ID, GCS_SYSTEM_ID
from missions.mavlink.mission_server import MissionServer, ServerConfig
from missions.mavlink.signing import (
    ENV_KEY,
    ENV_KEY_FILE,
    InsecureKeyFile,
    LinkPolicy,
    SigningKey,
    SigningMode,
    apply_signing,
    is_guarded,
    load_signing_key,
    secure_link,
    signing_counters,
    wall_ticks,
)

PASSPHRASE = "correct horse battery staple"
KEY = SigningKey.from_passphrase(PASSPHRASE)
OTHER_KEY = SigningKey.from_passphrase("another passphrase entirely")


# --- keys -----------------------------------------------------------------------------------
def test_passphrase_key_is_sha256_of_utf8_as_mavproxy_derives_it() -> None:
    """A passphrase gives SHA-256(UTF-8 bytes), MAVProxy's ``signing setup`` derivation."""
    assert KEY.secret == hashlib.sha256(PASSPHRASE.encode("utf-8")).digest()


@pytest.mark.parametrize("fmt", ["raw", "hex", "passphrase"])
def test_key_files_in_each_format_give_the_same_key(tmp_path: Path, fmt: str) -> None:
    """Raw 32 bytes, 64 hex digits and a passphrase file are each recognised automatically."""
    secret = KEY.secret
    content = {"raw": secret, "hex": (secret.hex() + "\n").encode(),
               "passphrase": (PASSPHRASE + "\n").encode()}[fmt]
    path = tmp_path / "key"
    path.write_bytes(content)
    path.chmod(0o600)
    assert SigningKey.from_file(path) == KEY


def test_environment_names_the_key_or_its_file(tmp_path: Path) -> None:
    """UAV_REPLAN_SIGNING_KEY holds hex or a passphrase; ..._FILE names a key file."""
    path = tmp_path / "key"
    path.write_text(KEY.secret.hex())
    path.chmod(0o600)
    assert SigningKey.from_env({ENV_KEY: PASSPHRASE}) == KEY
    assert SigningKey.from_env({ENV_KEY: "hex:" + KEY.secret.hex()}) == KEY
    assert SigningKey.from_env({ENV_KEY_FILE: str(path)}) == KEY
    assert SigningKey.from_env({}) is None
    with pytest.raises(ValueError, match="only one"):
        SigningKey.from_env({ENV_KEY: PASSPHRASE, ENV_KEY_FILE: str(path)})


def test_repr_and_errors_never_show_the_key(tmp_path: Path) -> None:
    """repr/str are redacted and a malformed hex key's error gives only its length."""
    text = repr(KEY) + str(KEY) + f"{KEY}"
    assert KEY.secret.hex() not in text and PASSPHRASE not in text and "redacted" in text
    bad = KEY.secret.hex()[:-1]
    with pytest.raises(ValueError) as info:
        SigningKey.from_text("hex:" + bad)
    assert bad not in str(info.value)


@pytest.mark.parametrize("mode", [0o644, 0o640, 0o604, 0o620])
def test_a_key_file_group_or_others_may_use_is_refused_naming_file_and_mode(
        tmp_path: Path, mode: int) -> None:
    """Read (or write) permission for group or others: InsecureKeyFile, never the key."""
    path = tmp_path / "key"
    path.write_text(PASSPHRASE)
    path.chmod(mode)
    with pytest.raises(InsecureKeyFile) as info:
        SigningKey.from_file(path)
    assert str(path) in str(info.value) and f"{mode:04o}" in str(info.value)
    assert PASSPHRASE not in str(info.value)


def test_a_key_file_named_by_the_environment_is_checked_too(tmp_path: Path) -> None:
    path = tmp_path / "key"
    path.write_text(PASSPHRASE)
    path.chmod(0o644)
    with pytest.raises(InsecureKeyFile):
        load_signing_key(None, environ={ENV_KEY_FILE: str(path)})


def test_an_insecure_key_file_allowed_explicitly_loads_with_a_warning(
        tmp_path: Path, caplog: pytest.LogCaptureFixture) -> None:
    """allow_insecure (--allow-insecure-key): the key, and a warning naming file and mode."""
    path = tmp_path / "key"
    path.write_text(PASSPHRASE)
    path.chmod(0o644)
    with caplog.at_level(logging.WARNING, logger="missions.mavlink.signing"):
        assert load_signing_key(path, allow_insecure=True) == KEY
    assert f"{path} has mode 0644" in caplog.text and PASSPHRASE not in caplog.text


def test_secure_link_without_a_key_warns_that_the_link_runs_unsigned(
        caplog: pytest.LogCaptureFixture) -> None:
    plain = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    with caplog.at_level(logging.WARNING, logger="missions.mavlink.signing"):
        secure_link(plain, None, link_id=3, label="udpin:0.0.0.0:14550")
    (record,) = caplog.records
    assert record.levelno == logging.WARNING
    assert "link 3 (udpin:0.0.0.0:14550)" in record.getMessage()
    assert "running unsigned" in record.getMessage()


def test_policy_parses_the_config_form() -> None:
    """``require_signed:HEARTBEAT,RADIO_STATUS`` allows those two ids unsigned, no others."""
    policy = LinkPolicy.parse("require_signed:HEARTBEAT,RADIO_STATUS")
    assert policy.mode is SigningMode.REQUIRE_SIGNED
    assert policy.unsigned_message_ids == {mavlink.MAVLINK_MSG_ID_HEARTBEAT,
                                           mavlink.MAVLINK_MSG_ID_RADIO_STATUS}
    assert not policy.allows_unsigned(mavlink.MAVLINK_MSG_ID_REPLAN_REQUEST)
    mavsdk_link = LinkPolicy.parse("accept_unsigned")
    assert mavsdk_link.allows_unsigned(mavlink.MAVLINK_MSG_ID_REPLAN_REQUEST)
    with pytest.raises(ValueError):
        LinkPolicy.parse("sign_sometimes")


# --- frames over real UDP -------------------------------------------------------------------
def replan_request(request_id: int = 7) -> mavlink.MAVLink_message:
    return mavlink.MAVLink_replan_request_message(
        GCS_SYSTEM_ID, GCS_COMPONENT_ID, request_id, 207_000, 473_977_419, 85_455_938, 520.0, 3,
        1200.0, 30.0, 400.0, 12.0, 40.0, 1.5, 1, 0.25, 1.0, -0.5, 1.0, 12.0)


class Pair:
    """A vehicle-like receiver (udpin) and a GCS-like sender (udpout), both on our dialect."""

    def __init__(self) -> None:
        self.rx: Any = _connection("udpin:127.0.0.1:0", VEHICLE)
        port = self.rx.port.getsockname()[1]
        self.port = int(port)
        self.tx: Any = _connection(f"udpout:127.0.0.1:{port}", GCS)

    def receive(self, kind: str, *, wait_s: float = 0.3) -> list[Any]:
        """Everything of ``kind`` the receiver decodes within ``wait_s`` (bounded polling)."""
        got: list[Any] = []
        end = time.monotonic() + wait_s
        while time.monotonic() < end:
            msg = self.rx.recv_msg()
            if msg is None:
                time.sleep(0.002)
            elif msg.get_type() == kind:
                got.append(msg)
        return got

    def close(self) -> None:
        self.rx.close()
        self.tx.close()


def _connection(url: str, ids: tuple[int, int]) -> Any:
    from pymavlink import mavutil

    conn = mavutil.mavlink_connection(url, source_system=ids[0], source_component=ids[1])
    mavlink_for(conn, source_system=ids[0], source_component=ids[1])
    return conn


@pytest.fixture
def pair() -> Iterator[Pair]:
    p = Pair()
    yield p
    p.close()


def signed_frame(msg: mavlink.MAVLink_message, key: SigningKey, *, link_id: int = 3,
                 clock: Any = time.time) -> bytes:
    """The bytes a signing sender puts on the wire, captured for replay."""
    mav = mavlink.MAVLink(None, srcSystem=GCS[0], srcComponent=GCS[1])
    apply_signing(mav, key, policy=LinkPolicy.require_signed(), link_id=link_id, clock=clock)
    return bytes(msg.pack(mav))


def inject(port: int, frame: bytes) -> None:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.sendto(frame, ("127.0.0.1", port))


@pytest.mark.integration
def test_signed_replan_request_is_accepted(pair: Pair) -> None:
    """Both ends with the same key: the REPLAN_REQUEST arrives and counts as good."""
    apply_signing(pair.rx, KEY, policy=LinkPolicy.require_signed(), link_id=1)
    apply_signing(pair.tx, KEY, policy=LinkPolicy.require_signed(), link_id=2)
    pair.tx.mav.send(replan_request())
    got = pair.receive("REPLAN_REQUEST")
    assert len(got) == 1 and got[0].request_id == 7 and got[0].get_signed()
    assert signing_counters(pair.rx).good == 1


@pytest.mark.integration
def test_unsigned_replan_request_is_refused_counted_and_logged(
        pair: Pair, caplog: pytest.LogCaptureFixture) -> None:
    """A require_signed link drops an unsigned frame, counts it and logs why."""
    apply_signing(pair.rx, KEY, policy=LinkPolicy.require_signed(), link_id=1)
    with caplog.at_level(logging.WARNING, logger="missions.mavlink.signing"):
        pair.tx.mav.send(replan_request())
        assert pair.receive("REPLAN_REQUEST") == []
    c = signing_counters(pair.rx)
    assert (c.rejected, c.unsigned, c.good) == (1, 0, 0)
    assert "refused REPLAN_REQUEST" in caplog.text and "unsigned" in caplog.text


@pytest.mark.integration
def test_wrongly_signed_replan_request_is_refused(pair: Pair) -> None:
    """A frame signed with another key fails verification and is counted as bad."""
    apply_signing(pair.rx, KEY, policy=LinkPolicy.require_signed(), link_id=1)
    apply_signing(pair.tx, OTHER_KEY, policy=LinkPolicy.require_signed(), link_id=2)
    pair.tx.mav.send(replan_request())
    assert pair.receive("REPLAN_REQUEST") == []
    c = signing_counters(pair.rx)
    assert (c.bad, c.rejected, c.good) == (1, 1, 0)


@pytest.mark.integration
def test_replayed_frame_is_refused(pair: Pair) -> None:
    """A captured signed frame sent again later has an old timestamp: refused as replay."""
    apply_signing(pair.rx, KEY, policy=LinkPolicy.require_signed(), link_id=1)
    frame = signed_frame(replan_request(), KEY)
    inject(pair.port, frame)
    assert len(pair.receive("REPLAN_REQUEST", wait_s=0.15)) == 1
    time.sleep(0.05)
    inject(pair.port, frame)
    assert pair.receive("REPLAN_REQUEST", wait_s=0.15) == []
    c = signing_counters(pair.rx)
    assert (c.good, c.replay, c.rejected) == (1, 1, 1)


@pytest.mark.integration
def test_frame_older_than_a_minute_is_refused_on_a_new_stream(pair: Pair) -> None:
    """A frame recorded 61 s ago, replayed to a receiver that never saw its stream: refused."""
    apply_signing(pair.rx, KEY, policy=LinkPolicy.require_signed(), link_id=1)
    recorded_at = time.time() - 61.0
    inject(pair.port, signed_frame(replan_request(), KEY, clock=lambda: recorded_at))
    assert pair.receive("REPLAN_REQUEST", wait_s=0.15) == []
    assert signing_counters(pair.rx).replay == 1


@pytest.mark.integration
def test_forged_future_timestamp_cannot_lock_a_stream_out(pair: Pair) -> None:
    """A forged frame claiming a far-future timestamp for the GCS's stream changes nothing.

    Stock pymavlink records the timestamp before checking the signature, so this one frame
    would make it refuse every later genuine frame of that stream.
    """
    apply_signing(pair.rx, KEY, policy=LinkPolicy.require_signed(), link_id=1)
    future = time.time() + 365 * 86400.0
    inject(pair.port, signed_frame(replan_request(1), OTHER_KEY, clock=lambda: future))
    inject(pair.port, signed_frame(replan_request(2), KEY))
    got = pair.receive("REPLAN_REQUEST")
    assert [m.request_id for m in got] == [2]


@pytest.mark.integration
def test_unsigned_is_accepted_on_a_link_marked_for_mavsdk(pair: Pair) -> None:
    """accept_unsigned (MAVSDK cannot sign): the unsigned frame arrives, counted as unsigned."""
    apply_signing(pair.rx, KEY, policy=LinkPolicy.accept_unsigned(), link_id=1)
    pair.tx.mav.send(replan_request())
    assert len(pair.receive("REPLAN_REQUEST")) == 1
    assert signing_counters(pair.rx).unsigned == 1


@pytest.mark.integration
def test_wrong_signature_is_refused_even_on_an_accept_unsigned_link(pair: Pair) -> None:
    """A frame that carries a signature must verify, even where unsigned ones are welcome."""
    apply_signing(pair.rx, KEY, policy=LinkPolicy.accept_unsigned(), link_id=1)
    apply_signing(pair.tx, OTHER_KEY, policy=LinkPolicy.require_signed(), link_id=2)
    pair.tx.mav.send(replan_request())
    assert pair.receive("REPLAN_REQUEST") == []


@pytest.mark.integration
def test_allow_listed_message_passes_unsigned_others_do_not(pair: Pair) -> None:
    """require_signed:HEARTBEAT lets an unsigned HEARTBEAT in but not a REPLAN_REQUEST."""
    apply_signing(pair.rx, KEY, policy=LinkPolicy.parse("require_signed:HEARTBEAT"), link_id=1)
    pair.tx.mav.heartbeat_send(6, 8, 0, 0, 0)
    pair.tx.mav.send(replan_request())
    assert len(pair.receive("HEARTBEAT", wait_s=0.15)) == 1
    assert pair.receive("REPLAN_REQUEST", wait_s=0.1) == []


def test_outgoing_timestamp_follows_the_wall_clock() -> None:
    """Hours after setup the sender still stamps wall time, so a fresh receiver accepts it."""
    now = [time.time()]
    tx = mavlink.MAVLink(None, srcSystem=GCS[0], srcComponent=GCS[1])
    apply_signing(tx, KEY, policy=LinkPolicy.require_signed(), link_id=4, clock=lambda: now[0])
    replan_request().pack(tx)
    now[0] += 3 * 3600.0
    assert tx.signing.timestamp >= wall_ticks(now[0])
    rx = mavlink.MAVLink(None, srcSystem=VEHICLE[0], srcComponent=VEHICLE[1])
    apply_signing(rx, KEY, policy=LinkPolicy.require_signed(), link_id=1, clock=lambda: now[0])
    assert rx.parse_buffer(bytearray(replan_request().pack(tx)))[0].get_type() == "REPLAN_REQUEST"


def test_a_later_dialect_swap_drops_the_guard() -> None:
    """apply_signing must come after mavlink_for: is_guarded tells when the order was wrong."""

    class Conn:
        mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)

    conn = Conn()
    apply_signing(conn, KEY, policy=LinkPolicy.require_signed(), link_id=1)
    assert is_guarded(conn)
    mavlink_for(conn, source_system=1, source_component=1)
    assert not is_guarded(conn)


# --- mission uploads over real sockets ------------------------------------------------------
async def _upload(*, vehicle_key: SigningKey, client_key: SigningKey | None,
                  budget_s: float) -> tuple[bool, MissionServer, tuple[Any, ...]]:
    old, new = mission_rows(12, variant=0), mission_rows(12, variant=1)
    server = MissionServer(ServerConfig(system_id=VEHICLE[0], component_id=VEHICLE[1]))
    server.load(0, old)
    async with VehicleEndpoint(server, key=vehicle_key, policy=LinkPolicy.require_signed()) as ep:
        client = UdpLink(f"udpout:127.0.0.1:{ep.port}", source_system=GCS[0],
                         source_component=GCS[1], key=client_key, link_id=2).start()
        try:
            outcome = await upload_with_retries(client, new, budget_s=budget_s, max_attempts=2)
        finally:
            client.close()
    return outcome.ok, server, (old, new)


@pytest.mark.integration
def test_signed_mission_upload_completes() -> None:
    """UploadClient against MissionServer, both signed over UDP: the new mission is stored."""
    ok, server, (_, new) = asyncio.run(_upload(vehicle_key=KEY, client_key=KEY, budget_s=5.0))
    assert ok and same_rows(server.stored(0), new)


@pytest.mark.integration
def test_unsigned_upload_leaves_the_vehicles_mission_untouched() -> None:
    """An unsigned client gets no answer from a require_signed vehicle; the old mission stays."""
    ok, server, (old, _) = asyncio.run(_upload(vehicle_key=KEY, client_key=None, budget_s=1.5))
    assert not ok and same_rows(server.stored(0), old) and not server.busy


@pytest.mark.integration
def test_key_material_never_reaches_the_logs(pair: Pair, tmp_path: Path,
                                             caplog: pytest.LogCaptureFixture) -> None:
    """Loading, applying, accepting and refusing, all at DEBUG: no form of the key is logged."""
    path = tmp_path / "key"
    path.write_text(PASSPHRASE)
    path.chmod(0o644)  # allowed explicitly, so the insecure-file warning is checked too
    with caplog.at_level(logging.DEBUG):
        key = SigningKey.from_file(path, allow_insecure=True)
        apply_signing(pair.rx, key, policy=LinkPolicy.require_signed(), link_id=1)
        apply_signing(pair.tx, key, policy=LinkPolicy.require_signed(), link_id=2)
        pair.tx.mav.send(replan_request())
        inject(pair.port, signed_frame(replan_request(), OTHER_KEY))
        inject(pair.port, bytes(replan_request().pack(
            mavlink.MAVLink(None, srcSystem=GCS[0], srcComponent=GCS[1]))))
        pair.receive("REPLAN_REQUEST")
    text = caplog.text + "".join(repr(r.args) for r in caplog.records)
    for form in (PASSPHRASE, key.secret.hex(), repr(key.secret), key.secret.hex().upper()):
        assert form not in text
    assert "refused" in caplog.text


def test_secure_link_signs_only_when_a_key_is_configured(tmp_path: Path) -> None:
    """The adopters' call: no key leaves the link unsigned; a key file and a policy string sign."""
    path = tmp_path / "key"
    path.write_bytes(KEY.secret)
    path.chmod(0o600)
    plain = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    assert not secure_link(plain, load_signing_key(None, environ={}), link_id=1)
    assert plain.signing.secret_key is None
    signed = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    assert secure_link(signed, load_signing_key(path), policy="accept_unsigned", link_id=9)
    assert signed.signing.secret_key == KEY.secret and is_guarded(signed)
    assert signed.signing.allow_unsigned_callback(signed, mavlink.MAVLINK_MSG_ID_COMMAND_LONG)
