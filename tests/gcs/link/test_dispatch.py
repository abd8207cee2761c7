"""The dispatch table: handlers by type, ANY for all, a failing handler isolated."""

from __future__ import annotations

from typing import Any

from gcs.link.dispatch import ANY, Dispatcher
from missions.mavlink import uav_replan_dialect as d


def _hb() -> Any:
    return d.MAVLink_heartbeat_message(2, 12, 0, 0, 4, 3)


def test_handlers_get_their_type_only() -> None:
    """A HEARTBEAT reaches HEARTBEAT and ANY handlers, not others."""
    seen: list[str] = []
    disp = Dispatcher()
    disp.subscribe("HEARTBEAT", lambda m, link: seen.append("hb@" + link))
    disp.subscribe("MISSION_ACK", lambda m, link: seen.append("ack"))
    disp.subscribe(ANY, lambda m, link: seen.append("any"))
    disp.dispatch(_hb(), "udp")
    assert sorted(seen) == ["any", "hb@udp"]


def test_unsubscribe_and_context() -> None:
    """A finished transfer stops receiving."""
    seen: list[int] = []
    disp = Dispatcher()
    with disp.subscribed(["HEARTBEAT"], lambda m, link: seen.append(1)):
        disp.dispatch(_hb(), "x")
    disp.dispatch(_hb(), "x")
    assert seen == [1]


def test_a_failing_handler_does_not_stop_the_others() -> None:
    """One faulty consumer must not take every vehicle's messages down."""
    seen: list[int] = []
    disp = Dispatcher()

    def boom(m: Any, link: str) -> None:
        raise RuntimeError("boom")

    disp.subscribe("HEARTBEAT", boom)
    disp.subscribe("HEARTBEAT", lambda m, link: seen.append(1))
    disp.dispatch(_hb(), "x")
    assert seen == [1]
