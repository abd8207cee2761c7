"""The flight's watcher: when the vehicle counts as resumed after a replan."""

from __future__ import annotations

from pathlib import Path

from gcs.services.store import MissionStore
from gcs.sitl.autopilot import Sitl
from gcs.sitl.link import Watch, _observe
from gcs.sitl.px4 import PX4_AUTO_LOITER, PX4_AUTO_MISSION
from missions.mavlink import uav_replan_dialect as dialect

MISSION, HOLD = PX4_AUTO_MISSION, PX4_AUTO_LOITER


def _sitl(tmp_path: Path) -> Sitl:
    return Sitl(autopilot="px4", gcs_url="", companion_url="", spare_url="", workdir=tmp_path,
                log=tmp_path / "px4.log", mission_modes=frozenset({MISSION}),
                hold_modes=frozenset({HOLD}), fault=())


def _heartbeat(custom_mode: int) -> dialect.MAVLink_heartbeat_message:
    msg = dialect.MAVLink_heartbeat_message(2, 12, 128 | 1, custom_mode, 4, 3)
    msg._header = dialect.MAVLink_header(0, srcSystem=1, srcComponent=1)  # noqa: SLF001
    return msg


def _text(text: str) -> dialect.MAVLink_statustext_message:
    return dialect.MAVLink_statustext_message(5, text.encode())


def _fly(messages: list[object], tmp_path: Path) -> Watch:
    watch, held = Watch(), False
    store, sitl = MissionStore(tmp_path / "gcs"), _sitl(tmp_path)
    for msg in messages:
        held = _observe(watch, msg, store, held, sitl)
    return watch


def test_a_mission_heartbeat_after_a_hold_heartbeat_is_a_resume(tmp_path: Path) -> None:
    watch = _fly([_heartbeat(MISSION), _heartbeat(HOLD), _heartbeat(MISSION)], tmp_path)
    assert len(watch.resumed_at) == 1


def test_a_hold_too_short_for_any_heartbeat_still_resumes_on_the_agents_text(
        tmp_path: Path) -> None:
    """A replan faster than the heartbeat period: no HOLD heartbeat, but the agent's "Resume:"
    text and the next mission heartbeat count as the resume."""
    watch = _fly([_heartbeat(MISSION), _text("Hold: fault cell loss, replan 3 requested"),
                  _text("Resume: new plan 3, 22 items"), _heartbeat(MISSION)], tmp_path)
    assert len(watch.resumed_at) == 1


def test_mission_heartbeats_alone_are_no_resume(tmp_path: Path) -> None:
    watch = _fly([_heartbeat(MISSION), _text("Hold: fault cell loss, replan 3 requested"),
                  _heartbeat(MISSION)], tmp_path)
    assert watch.resumed_at == []
