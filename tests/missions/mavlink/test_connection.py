"""missions/mavlink/connection.py: the URL check, the open with our dialect, the read loop."""

from __future__ import annotations

import asyncio
import socket
from typing import Any

import pytest

from missions.mavlink import uav_replan_dialect as mavlink
from missions.mavlink.connection import MavConnection, check_url
from missions.mavlink.identity import AGENT_COMPONENT_ID, GCS_COMPONENT_ID, GCS_SYSTEM_ID

AGENT = (1, AGENT_COMPONENT_ID)
GCS = (GCS_SYSTEM_ID, GCS_COMPONENT_ID)


def _ignore(_: Any) -> None:
    return None


def _free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@pytest.mark.parametrize("url", ["udpin:0.0.0.0:14550", "udpout:127.0.0.1:14540",
                                 "udp:127.0.0.1:14540", "tcp:127.0.0.1:5760",
                                 "tcpin:0.0.0.0:5760"])
def test_supported_urls_pass_unchanged(url: str) -> None:
    """Every transport both links accept comes back as given."""
    assert check_url(url) == url


@pytest.mark.parametrize("url", ["serial:/dev/ttyUSB0", "udpin:14550", "udpin:0.0.0.0:99999",
                                 "udpin:0.0.0.0:0", "udpout:127.0.0.1:port"])
def test_unsupported_urls_raise_naming_the_value(url: str) -> None:
    """A typo is a ValueError that quotes the URL, never a hang in pymavlink."""
    with pytest.raises(ValueError, match="connect URL") as info:
        check_url(url)
    assert repr(url) in str(info.value)


def test_a_bad_url_raises_before_any_socket_is_opened() -> None:
    """The constructor checks the URL first (no socket is left behind by a typo)."""
    with pytest.raises(ValueError, match="connect URL"):
        MavConnection("udpin:14550", on_message=_ignore, source_system=1,
                      source_component=AGENT_COMPONENT_ID)


def test_the_connection_speaks_our_dialect() -> None:
    """``mav`` is our dialect's MAVLink with the given source ids (REPLAN_* can be encoded)."""
    port = _free_udp_port()
    link = MavConnection(f"udpin:127.0.0.1:{port}", on_message=_ignore, source_system=AGENT[0],
                         source_component=AGENT[1])
    try:
        assert isinstance(link.mav, mavlink.MAVLink)
        assert (link.mav.srcSystem, link.mav.srcComponent) == AGENT
        assert link.local_port == port
        assert link.signed is False
    finally:
        link.close()


def test_run_hands_each_message_to_the_sink_and_counts_both_ways() -> None:
    """A message sent from one connection reaches the other's sink through ``run``."""
    got: list[Any] = []

    async def scenario() -> None:
        port = _free_udp_port()
        listener = MavConnection(f"udpin:127.0.0.1:{port}", on_message=got.append,
                                 source_system=GCS[0], source_component=GCS[1])
        sender = MavConnection(f"udpout:127.0.0.1:{port}", on_message=_ignore,
                               source_system=AGENT[0], source_component=AGENT[1])
        task = asyncio.create_task(listener.run())
        try:
            for _ in range(200):
                sender.send(sender.mav.heartbeat_encode(18, 8, 0, 0, 4))
                await asyncio.sleep(0.01)
                if got:
                    break
        finally:
            task.cancel()
            with pytest.raises(asyncio.CancelledError):
                await task
            sender.close()
            listener.close()
        assert sender.sent >= 1
        assert listener.received == len(got)

    asyncio.run(scenario())
    assert got, "no message reached the sink"
    assert got[0].get_type() == "HEARTBEAT"
    assert got[0].get_srcSystem() == AGENT[0]
