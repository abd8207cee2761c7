"""Link URLs and datagram parsing."""

from __future__ import annotations

import pytest

from missions.mavlink import uav_replan_dialect as mavlink
from missions.mavlink.identity import GCS_COMPONENT_ID, GCS_SYSTEM_ID
from mavlink_sim.endpoint_links import LinkSpec, new_parser, parse_datagram


@pytest.mark.parametrize(("url", "mode", "port"), [("udpout:127.0.0.1:14550", "udpout", 14550),
                                                    ("udpin://0.0.0.0:14560", "udpin", 14560)])
def test_link_urls_parse(url: str, mode: str, port: int) -> None:
    """udpout and udpin URLs, with or without //."""
    spec = LinkSpec.parse(url, name="x")
    assert (spec.mode, spec.port) == (mode, port)


@pytest.mark.parametrize("url", ["tcp:127.0.0.1:5760", "udpout:127.0.0.1", "udpin:h:port",
                                 "udpout:127.0.0.1:0", "udpin:127.0.0.1:70000"])
def test_bad_link_urls_name_the_problem(url: str) -> None:
    """Anything else is a ValueError that quotes the URL."""
    with pytest.raises(ValueError, match="link"):
        LinkSpec.parse(url, name="x")


def _frame() -> bytes:
    class Sink:
        buf = b""

        def write(self, b: bytes) -> None:
            Sink.buf = bytes(b)
    mav = mavlink.MAVLink(Sink(), srcSystem=GCS_SYSTEM_ID, srcComponent=GCS_COMPONENT_ID)
    mav.send(mav.heartbeat_encode(6, 8, 0, 0, 0))
    return Sink.buf


def test_garbage_datagram_does_not_swallow_the_next_frame() -> None:
    """A datagram ending in a half frame does not eat the start of the next good one."""
    parser = new_parser()
    good = _frame()
    assert parse_datagram(parser, b"\x00\xfd\x20" + good[:5]) == []
    assert [m.get_type() for m in parse_datagram(parser, good)] == ["HEARTBEAT"]
