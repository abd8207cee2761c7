"""missions/mavlink/ports.py and its use by open_mavlink: a listening port is ours alone."""

from __future__ import annotations

import socket

import pytest

from missions.mavlink.connection import open_mavlink
from missions.mavlink.ports import PortInUseError, claim, listen_address
from tests.services import held_udp_port

IDS = {"source_system": 255, "source_component": 195}


@pytest.mark.parametrize("reuse_address", [False, True], ids=["plain", "so_reuseaddr"])
def test_claim_refuses_a_port_held_however_it_was_bound(reuse_address: bool) -> None:
    """The probe binds without SO_REUSEADDR, so it fails even beside a socket that set it."""
    with held_udp_port(reuse_address=reuse_address) as port:
        address = listen_address(f"udpin:127.0.0.1:{port}")
        assert address is not None
        with pytest.raises(PortInUseError) as info:
            claim(address)
    assert info.value.port == port and f"port {port}" in str(info.value)


def test_claim_leaves_a_free_port_free() -> None:
    """The probe is closed again: the link binds the port right after."""
    with held_udp_port() as port:
        pass
    address = listen_address(f"udpin:127.0.0.1:{port}")
    assert address is not None
    claim(address)
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        sock.bind(("127.0.0.1", port))


@pytest.mark.parametrize("url", ["udpout:127.0.0.1:14550", "tcp:127.0.0.1:5760",
                                 "udpin:127.0.0.1:0", "/dev/ttyACM0,921600"])
def test_links_that_bind_no_fixed_port_have_no_listen_address(url: str) -> None:
    assert listen_address(url) is None


@pytest.mark.parametrize("scheme", ["udpin", "udp"])
def test_a_udp_listener_on_a_pymavlink_held_port_is_refused(scheme: str) -> None:
    """Another pymavlink udpin (SO_REUSEADDR) holds the port: PortInUseError, not a share."""
    with held_udp_port(reuse_address=True) as port:
        with pytest.raises(PortInUseError) as info:
            open_mavlink(f"{scheme}:127.0.0.1:{port}", **IDS)
    assert info.value.url == f"{scheme}:127.0.0.1:{port}"


def test_a_later_pymavlink_udpin_cannot_share_our_port() -> None:
    """Our link clears SO_REUSEADDR after binding, so a binder that sets it fails too."""
    with held_udp_port() as port:
        pass
    ours = open_mavlink(f"udpin:127.0.0.1:{port}", **IDS)
    try:
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as later:
            later.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            with pytest.raises(OSError):
                later.bind(("127.0.0.1", port))
    finally:
        ours.close()


def test_a_tcp_listener_on_a_held_port_is_refused() -> None:
    """tcpin: pymavlink's own bind fails; the error is the same typed one."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as holder:
        holder.bind(("127.0.0.1", 0))
        holder.listen()
        port = holder.getsockname()[1]
        with pytest.raises(PortInUseError, match=f"TCP port {port}"):
            open_mavlink(f"tcpin:127.0.0.1:{port}", **IDS)
