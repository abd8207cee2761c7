"""Socket-free plumbing for endpoint tests: fake links and a client that packs real frames."""

from __future__ import annotations

import os
from typing import Any

import numpy as np

os.environ.setdefault("MAVLINK20", "1")

from missions.items import Flavour  # noqa: E402
from missions.mavlink import uav_replan_dialect as mavlink  # noqa: E402
from missions.mavlink.identity import GCS_COMPONENT_ID, GCS_SYSTEM_ID  # noqa: E402
from missions.scenario import Scenario  # noqa: E402
from mavlink_sim.endpoint.links import LinkSpec, new_parser, parse_datagram  # noqa: E402
from mavlink_sim.endpoint.vehicle_endpoint import VehicleEndpoint  # noqa: E402
from mavlink_sim.vehicle.model import SimVehicle  # noqa: E402
from mavlink_sim.vehicle.world import world_for  # noqa: E402


class FakeLink:
    """Stands in for a UdpLink: records what the endpoint sends on it."""

    def __init__(self, name: str) -> None:
        self.name = name
        # What the endpoint reads of a link's spec: its signing policy, its name and URL for logs.
        self.spec = LinkSpec(name=name, mode="udpout", host="127.0.0.1", port=9)
        self.sent: list[bytes] = []

    def send(self, buf: bytes) -> None:
        self.sent.append(bytes(buf))

    def messages(self) -> list[Any]:
        parser = new_parser()
        out: list[Any] = []
        for buf in self.sent:
            out += parse_datagram(parser, buf)
        return out

    def of_type(self, kind: str) -> list[Any]:
        return [m for m in self.messages() if m.get_type() == kind]

    def clear(self) -> None:
        self.sent.clear()


class _Sink:
    def __init__(self) -> None:
        self.buf = b""

    def write(self, buf: bytes) -> None:
        self.buf = bytes(buf)


class Client:
    """Packs messages as system/component would, and hands them to the endpoint on a link."""

    def __init__(self, ep: VehicleEndpoint, link: FakeLink, *, system: int = GCS_SYSTEM_ID,
                 component: int = GCS_COMPONENT_ID) -> None:
        self._sink = _Sink()
        self.mav = mavlink.MAVLink(self._sink, srcSystem=system, srcComponent=component)
        self.ep = ep
        self.link = link
        self.now_s = 0.0

    def frame(self, msg: Any) -> bytes:
        self.mav.send(msg)
        return self._sink.buf

    def send(self, msg: Any) -> None:
        self.ep.on_datagram(self.link, self.frame(msg), self.now_s)  # type: ignore[arg-type]

    def command(self, command: int, *params: float) -> Any:
        p = list(params) + [float("nan")] * (7 - len(params))
        self.link.clear()
        self.send(self.mav.command_long_encode(1, 1, command, 0, *p))
        acks = self.link.of_type("COMMAND_ACK")
        assert len(acks) == 1
        return acks[0]


def make_endpoint(scenario: Scenario, *, flavour: Flavour = Flavour.PX4
                  ) -> tuple[VehicleEndpoint, FakeLink, FakeLink]:
    gcs, companion = FakeLink("gcs"), FakeLink("companion")
    vehicle = SimVehicle(world_for(scenario, gust_sigma_m_s=0.0, fault=False),
                         rng=np.random.default_rng(0),
                         home_at_seq0=flavour is Flavour.ARDUPILOT)
    ep = VehicleEndpoint(vehicle, system_id=1, flavour=flavour,
                         links=[gcs, companion], unix_start_us=0)  # type: ignore[list-item]
    return ep, gcs, companion
