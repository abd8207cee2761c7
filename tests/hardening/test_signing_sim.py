"""The simulator with a signing key: its GCS and companion links require signed frames, a link
marked ``policy=accept_unsigned`` serves MAVSDK. Forged mission uploads and commands are refused,
logged, and leave the vehicle as it was. In-thread simulator, real UDP on 127.0.0.1."""

from __future__ import annotations

import asyncio
import logging
import math
import time
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import pytest

from missions.items import Flavour
from missions.scenario import Scenario
from mavlink_sim.config import SimConfig
from mavlink_sim.endpoint.links import LinkSpec
from mavlink_sim.plan import original_rows
from mavlink_sim.vehicle.records import FlightMode
from missions.mavlink.signing import signing_counters
from missions.mavlink.transfer import Succeeded
from tests.hardening.signed import (FORGERIES, KEY, REASONS, WRONG_KEY, Recorder, client,
                                    crc, packed, refusals, renumbered, upload, wait_for)
from tests.mavlink_sim.live import SimThread, free_udp_port

pytestmark = [pytest.mark.integration, pytest.mark.timeout(60)]
NAN = math.nan
DO_SET_MODE = 176
HOLD = (1, 4, 3)  # base mode custom, PX4 AUTO.LOITER
MISSION = (1, 4, 4)  # PX4 AUTO.MISSION


@dataclass
class Rig:
    sim: SimThread
    gcs_port: int
    companion_port: int
    mavsdk_port: int

    def vehicle(self, fn: Any) -> Any:
        return self.sim.call(lambda: fn(self.sim.vehicle_endpoint))


@pytest.fixture
def rig(default_scenario: Scenario) -> Iterator[Rig]:
    ports = free_udp_port(), free_udp_port(), free_udp_port()
    config = SimConfig(
        scenario=default_scenario, speedup=5.0, autostart=True, signing_key=KEY,
        links=(f"udpout:127.0.0.1:{ports[0]}", f"udpout:127.0.0.1:{ports[1]}",
               f"udpout:127.0.0.1:{ports[2]},policy=accept_unsigned"))
    with SimThread(config) as sim:
        yield Rig(sim, *ports)


def test_link_policy_is_parsed_from_the_link_url() -> None:
    """``URL,policy=...`` sets the link's policy; require_signed is the default; a bad one is
    refused naming the value."""
    assert LinkSpec.parse("udpout:127.0.0.1:14550", name="a").policy == "require_signed"
    spec = LinkSpec.parse("udpin:127.0.0.1:14560,policy=accept_unsigned", name="b")
    assert (spec.mode, spec.port, spec.policy) == ("udpin", 14560, "accept_unsigned")
    with pytest.raises(ValueError, match="sometimes"):
        LinkSpec.parse("udpout:127.0.0.1:14550,policy=sometimes", name="c")
    with pytest.raises(ValueError, match="policy="):
        LinkSpec.parse("udpout:127.0.0.1:14550,colour=red", name="d")


def test_a_signed_upload_and_command_are_accepted(rig: Rig) -> None:
    """With the key: the upload completes, the vehicle holds the rows, DO_SET_MODE is acked."""
    gcs = client(f"udpin:127.0.0.1:{rig.gcs_port}", key=KEY)
    try:
        assert wait_for(gcs, "HEARTBEAT") is not None  # the vehicle's frames verify here
        rows = renumbered(original_rows(rig.sim.config.scenario, Flavour.PX4)[4:])
        assert isinstance(upload(gcs, rows), Succeeded)
        assert crc(rig.vehicle(lambda ep: ep.missions.stored(0))) == crc(rows)
        gcs.mav.command_long_send(1, 1, DO_SET_MODE, 0, *HOLD, NAN, NAN, NAN, NAN)
        ack = wait_for(gcs, "COMMAND_ACK", condition=lambda m: m.command == DO_SET_MODE)
        assert ack is not None and ack.result == 0
        assert rig.vehicle(lambda ep: ep.vehicle.mode) is FlightMode.HOLD
        assert signing_counters(gcs).good > 0
    finally:
        gcs.close()


def _forger(rig: Rig, kind: str) -> Any:
    return client(f"udpin:127.0.0.1:{rig.gcs_port}",
                  key={"unsigned": None, "wrong_key": WRONG_KEY, "replayed": KEY}[kind])


@pytest.mark.parametrize("kind", FORGERIES)
def test_a_forged_mission_upload_is_refused_and_logged(
        rig: Rig, kind: str, caplog: pytest.LogCaptureFixture) -> None:
    """Unsigned, wrongly signed, or a signed upload captured earlier and resent after a newer
    one: no MISSION_REQUEST comes back, the vehicle keeps its mission, the refusal is logged."""
    caplog.set_level(logging.WARNING, logger="missions.mavlink.signing")
    scenario = rig.sim.config.scenario
    conn = _forger(rig, kind)
    try:
        if kind == "replayed":
            captured, genuine = (renumbered(original_rows(scenario, Flavour.PX4)[k:])
                                 for k in (3, 5))
            recorder = Recorder(conn)
            assert isinstance(upload(conn, captured), Succeeded)
            frames = list(recorder.frames)
            assert isinstance(upload(conn, genuine), Succeeded)
            time.sleep(0.3)
            before = rig.vehicle(lambda ep: (ep.missions.stored(0), ep.received["MISSION_COUNT"]))
            assert crc(before[0]) == crc(genuine)
            for buf in frames:  # the attacker resends the whole captured exchange
                conn.write(buf)
                time.sleep(0.01)
            time.sleep(0.5)
        else:
            before = rig.vehicle(lambda ep: (ep.missions.stored(0), ep.received["MISSION_COUNT"]))
            forged = renumbered(original_rows(scenario, Flavour.PX4)[6:])
            result = upload(conn, forged, limit_s=2.5)
            assert not isinstance(result, Succeeded)
        after = rig.vehicle(lambda ep: (ep.missions.stored(0), ep.received["MISSION_COUNT"],
                                        ep.missions.busy, tuple(ep.vehicle.rows)))
        assert crc(after[0]) == crc(before[0]) and after[1] == before[1]  # nothing reached the handler
        assert not after[2]
        assert crc(after[3]) == crc(before[0])  # the vehicle flies what it held
        assert refusals(caplog.records, "MISSION_COUNT", REASONS[kind]) >= 1
    finally:
        conn.close()


@pytest.mark.parametrize("kind", FORGERIES)
def test_a_forged_set_mode_command_is_refused_and_logged(
        rig: Rig, kind: str, caplog: pytest.LogCaptureFixture) -> None:
    """COMMAND_LONG DO_SET_MODE (hold) unsigned, wrongly signed, or a captured signed one
    resent after a newer command: no ACK, the mode is unchanged, the refusal is logged."""
    caplog.set_level(logging.WARNING, logger="missions.mavlink.signing")
    conn = _forger(rig, kind)
    try:
        if kind == "replayed":
            hold = packed(conn, conn.mav.command_long_encode(1, 1, DO_SET_MODE, 0, *HOLD,
                                                             NAN, NAN, NAN, NAN))
            conn.write(hold)
            assert wait_for(conn, "COMMAND_ACK", condition=lambda m: m.command == DO_SET_MODE)
            assert rig.vehicle(lambda ep: ep.vehicle.mode) is FlightMode.HOLD
            conn.mav.command_long_send(1, 1, DO_SET_MODE, 0, *MISSION, NAN, NAN, NAN, NAN)
            assert wait_for(conn, "COMMAND_ACK", condition=lambda m: m.command == DO_SET_MODE)
            assert rig.vehicle(lambda ep: ep.vehicle.mode) is FlightMode.MISSION
            acks = rig.vehicle(lambda ep: ep.received["COMMAND_LONG"])
            conn.write(hold)  # the captured frame, resent later
        else:
            acks = rig.vehicle(lambda ep: ep.received["COMMAND_LONG"])
            for _ in range(3):
                conn.mav.command_long_send(1, 1, DO_SET_MODE, 0, *HOLD, NAN, NAN, NAN, NAN)
        assert wait_for(conn, "COMMAND_ACK", timeout_s=1.0,
                        condition=lambda m: m.command == DO_SET_MODE) is None
        assert rig.vehicle(lambda ep: ep.vehicle.mode) is FlightMode.MISSION
        assert rig.vehicle(lambda ep: ep.received["COMMAND_LONG"]) == acks
        assert refusals(caplog.records, "COMMAND_LONG", REASONS[kind]) >= 1
    finally:
        conn.close()


def test_the_mavsdk_link_accepts_unsigned_but_not_wrongly_signed(
        rig: Rig, caplog: pytest.LogCaptureFixture) -> None:
    """On the link marked accept_unsigned an unsigned DO_SET_MODE is obeyed; a wrongly signed
    one is still refused (no honest client sends one)."""
    caplog.set_level(logging.WARNING, logger="missions.mavlink.signing")
    bad = client(f"udpin:127.0.0.1:{rig.mavsdk_port}", key=WRONG_KEY, system=245)
    try:
        bad.mav.command_long_send(1, 1, DO_SET_MODE, 0, *HOLD, NAN, NAN, NAN, NAN)
        time.sleep(0.5)
        assert rig.vehicle(lambda ep: ep.vehicle.mode) is FlightMode.MISSION
        assert refusals(caplog.records, "COMMAND_LONG", "bad signature") >= 1
    finally:
        bad.close()
    plain = client(f"udpin:127.0.0.1:{rig.mavsdk_port}", key=None, system=246)
    try:
        plain.mav.command_long_send(1, 1, DO_SET_MODE, 0, *HOLD, NAN, NAN, NAN, NAN)
        ack = wait_for(plain, "COMMAND_ACK", condition=lambda m: m.command == DO_SET_MODE)
        assert ack is not None and ack.result == 0
        assert rig.vehicle(lambda ep: ep.vehicle.mode) is FlightMode.HOLD
    finally:
        plain.close()


def test_mavsdk_connects_and_commands_on_the_accept_unsigned_link(rig: Rig) -> None:
    """MAVSDK (which cannot sign) finds the signed vehicle, reads telemetry and holds it."""
    mavsdk = pytest.importorskip("mavsdk.asyncio")
    from mavsdk.asyncio.plugins import action, telemetry

    async def run() -> Any:
        config = mavsdk.Configuration.create_with_component_type(
            mavsdk.ComponentType.GROUND_STATION)
        async with mavsdk.Mavsdk(config) as sdk:
            await sdk.add_any_connection(f"udpin://127.0.0.1:{rig.mavsdk_port}")
            system = await sdk.first_autopilot(timeout_s=5.0)
            assert system is not None
            tel = telemetry.TelemetryAsync(system)

            async def first_hold() -> Any:
                async for mode in tel.subscribe_flight_mode():
                    if mode == telemetry.FlightMode.HOLD:
                        return mode
            await action.ActionAsync(system).hold()
            return await asyncio.wait_for(first_hold(), 10)

    assert asyncio.run(asyncio.wait_for(run(), 30)) is not None
    assert rig.vehicle(lambda ep: ep.vehicle.mode) is FlightMode.HOLD
