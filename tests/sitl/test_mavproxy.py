"""The agent's link to the GCS through MAVProxy.

MAVProxy forwards what comes in on a ``--master`` to every ``--out``, and what comes in on an
``--out`` to a master; it does not forward from one ``--out`` to another. pymavlink hands it a
message of an id its dialect lacks as the frame's own bytes (``UNKNOWN_<id>``), which it forwards
like any other. The first tests show both on 127.0.0.1 with a stand-in agent and GCS; the
last flies the replanning loop beside PX4 SITL with the agent's link through MAVProxy.
"""

from __future__ import annotations

import contextlib
import json
import re
import subprocess
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from gcs.demo.processes import ProcessGroup, free_udp_ports
from gcs.sitl.autopilot import stop_group
from missions.mavlink.dialect import mavlink_for
from tests.sitl import docs_commands, mavproxy
from tests.sitl.px4_flight import AgentRoute, fly, px4_binary, replan_crcs

AGENT, GCS, AUTOPILOT = (1, 191), (255, 195), (1, 1)
MAV_TYPE_ONBOARD_CONTROLLER, MAV_TYPE_GCS, MAV_TYPE_QUADROTOR = 18, 6, 2
MAV_AUTOPILOT_INVALID, MAV_AUTOPILOT_PX4 = 8, 12


@pytest.fixture(scope="module")
def overlay(tmp_path_factory: pytest.TempPathFactory) -> Path:
    mavproxy.mavproxy_or_skip()
    return mavproxy.dialect_overlay(tmp_path_factory.mktemp("mavproxy-dialect"))


@contextlib.contextmanager
def _running(command: list[str], log: Path) -> Iterator[subprocess.Popen[bytes]]:
    proc = mavproxy.start(command, log)
    try:
        yield proc
    finally:
        stop_group(proc)


def _endpoint(url: str, who: tuple[int, int]) -> Any:
    from pymavlink import mavutil

    conn = mavutil.mavlink_connection(url, source_system=who[0], source_component=who[1])
    mavlink_for(conn, source_system=who[0], source_component=who[1])
    return conn


def _request(mav: Any) -> None:
    mav.replan_request_send(*GCS, 7, 1000, 473977420, 85455940, 520.0, 3, 1000.0, 10.0, 300.0,
                            5.0, 50.0, 1.0, 1, 1.0, 0.0, 0.0, 1.0, 0.0)


def _drain(conn: Any, into: dict[str, list[Any]]) -> None:
    msg = conn.recv_match(blocking=False)
    while msg is not None:
        into.setdefault(msg.get_type(), []).append(msg)
        msg = conn.recv_match(blocking=False)


@pytest.mark.integration
@pytest.mark.slow
@pytest.mark.parametrize("dialect", [True, False], ids=["dialect", "no-dialect"])
def test_mavproxy_relays_the_agent_and_the_gcs(dialect: bool, overlay: Path,
                                               tmp_path: Path) -> None:
    """Agent on MAVProxy's master, GCS on its output: REPLAN_REQUEST reaches the GCS intact and
    REPLAN_STATUS the agent, with our dialect loaded into MAVProxy and without it."""
    master, out = free_udp_ports(2)
    gcs = _endpoint(f"udpin:127.0.0.1:{out}", GCS)
    agent = _endpoint(f"udpout:127.0.0.1:{master}", AGENT)
    at_gcs: dict[str, list[Any]] = {}
    at_agent: dict[str, list[Any]] = {}
    command = mavproxy.argv(masters=[f"udpin:127.0.0.1:{master}"],
                            outs=[f"udpout:127.0.0.1:{out}"], dialect=dialect, overlay=overlay)
    started = time.monotonic()
    with _running(command, tmp_path / "mavproxy.log"):
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline and not (at_gcs.get("REPLAN_REQUEST")
                                                   and at_agent.get("REPLAN_STATUS")):
            agent.mav.heartbeat_send(MAV_TYPE_ONBOARD_CONTROLLER, MAV_AUTOPILOT_INVALID, 0, 0, 4)
            _request(agent.mav)
            gcs.mav.replan_status_send(*AGENT, 7, 1, 0, 0, 0.0, 0)
            time.sleep(0.3)
            _drain(gcs, at_gcs)
            _drain(agent, at_agent)
    print(f"dialect={dialect}: relayed after {time.monotonic() - started:.1f} s: "
          f"at GCS {sorted(at_gcs)}, at agent {sorted(at_agent)}")
    request = at_gcs["REPLAN_REQUEST"][0]
    assert (request.get_srcSystem(), request.get_srcComponent()) == AGENT
    assert (request.request_id, request.next_seq, request.lat_deg_e7) == (7, 3, 473977420)
    status = at_agent["REPLAN_STATUS"][0]
    assert (status.get_srcSystem(), status.get_srcComponent()) == GCS
    assert (status.request_id, status.state) == (7, 1)


@pytest.mark.integration
@pytest.mark.slow
def test_mavproxy_does_not_relay_from_one_output_to_another(overlay: Path,
                                                            tmp_path: Path) -> None:
    """Autopilot on the master, agent and GCS each on an output (MAVProxy as the companion's
    only router): the agent's REPLAN_REQUEST goes to the autopilot, never to the GCS, though
    the GCS hears the autopilot."""
    master, to_agent, to_gcs = free_udp_ports(3)
    autopilot = _endpoint(f"udpout:127.0.0.1:{master}", AUTOPILOT)
    agent = _endpoint(f"udpin:127.0.0.1:{to_agent}", AGENT)
    gcs = _endpoint(f"udpin:127.0.0.1:{to_gcs}", GCS)
    at_gcs: dict[str, list[Any]] = {}
    at_autopilot: dict[str, list[Any]] = {}
    command = mavproxy.argv(masters=[f"udpin:127.0.0.1:{master}"],
                            outs=[f"udpout:127.0.0.1:{to_agent}",
                                  f"udpout:127.0.0.1:{to_gcs}"], dialect=True, overlay=overlay)
    with _running(command, tmp_path / "mavproxy.log"):
        agent_talked = False
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline and len(at_autopilot.get("REPLAN_REQUEST", [])) < 5:
            autopilot.mav.heartbeat_send(MAV_TYPE_QUADROTOR, MAV_AUTOPILOT_PX4, 0, 0, 4)
            # udpin answers whoever sent to it last: the agent says something first.
            if agent.recv_match(blocking=False) is not None or agent_talked:
                agent_talked = True
                agent.mav.heartbeat_send(MAV_TYPE_ONBOARD_CONTROLLER, MAV_AUTOPILOT_INVALID,
                                         0, 0, 4)
                _request(agent.mav)
            time.sleep(0.3)
            _drain(gcs, at_gcs)
            _drain(autopilot, at_autopilot)
    print(f"at GCS {sorted(at_gcs)}, at autopilot {sorted(at_autopilot)}")
    assert len(at_autopilot.get("REPLAN_REQUEST", [])) >= 5
    assert at_gcs.get("HEARTBEAT"), "the GCS heard nothing through MAVProxy"
    assert "REPLAN_REQUEST" not in at_gcs


@pytest.mark.sitl
@pytest.mark.integration
@pytest.mark.timeout(1800)
def test_the_loop_replans_beside_px4_with_the_agent_link_through_mavproxy(
        overlay: Path, tmp_path: Path) -> None:
    """PX4 SITL, the agent's ``--gcs`` to MAVProxy's master and the GCS on its output (our
    dialect loaded): the request and the plan cross MAVProxy and the vehicle lands at base."""
    px4_binary()
    command = docs_commands.one(docs_commands.section("How REPLAN_* reaches the GCS"),
                                "mavproxy.py")
    master, out = (int(p) for p in re.findall(r"--(?:master|out)=udp\w+:[\d.]+:(\d+)", command))

    def through_mavproxy(group: ProcessGroup) -> AgentRoute:
        """MAVProxy as docs/sitl.md runs it, with the dialect from the overlay."""
        argv = docs_commands.argv(command)
        argv[0] = str(mavproxy.mavproxy_or_skip())
        # Its telemetry log in the test's folder, not the working directory.
        group.start("mavproxy", ["env", f"PYTHONPATH={overlay}", *argv,
                                 f"--state-basedir={tmp_path}"])
        return AgentRoute(agent_gcs_url=f"udpout:127.0.0.1:{master}",
                          gcs_agent_url=f"udpin:127.0.0.1:{out}")

    flight = fly(tmp_path, gcs_vehicle_url="udpin:127.0.0.1:14550", route=through_mavproxy)
    record = flight.record
    print(json.dumps({k: v for k, v in record.items() if k != "autopilot_texts"}, indent=1))
    print(f"wall {flight.wall_s} s")
    assert record["outcome"] == "landed_at_base" and record["replans"] >= 1, record
    assert replan_crcs(flight.serve_log)
    # The agent's only route to the GCS is MAVProxy (PX4 drops REPLAN_*): the GCS heard the
    # agent on MAVProxy's output.
    heard = [ln for ln in flight.serve_log.splitlines() if "event=peer_added" in ln
             and f"link=udpin:127.0.0.1:{out}" in ln and "sender=1/191" in ln]
    assert heard, flight.serve_log[-3000:]
