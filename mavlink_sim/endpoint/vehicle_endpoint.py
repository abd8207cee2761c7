"""One vehicle's MAVLink face: its links, the router between them, the mission protocol,
commands and telemetry. Synchronous: the asyncio service (``mavlink_sim/server.py``) feeds it.

Routing follows the MAVLink routing rules: every (sysid, compid) heard on a link is remembered
there; a message is forwarded unchanged (same bytes, signature included) to the other links that
know its target system (all other links for a broadcast, no target field, or an unknown
target). Our dialect's REPLAN_* and LEG_BUDGETS* messages pass like any other. Messages for this
autopilot (target sysid/compid 1, or broadcast) are also handled here.
"""

from __future__ import annotations

import logging
from collections import Counter
from typing import Any

from missions.items import Flavour, ItemRow
from missions.mavlink import uav_replan_dialect as mavlink
from missions.mavlink.mission_server import MissionReplaced, MissionServer, ServerConfig
from missions.mavlink.signing import SigningKey, secure_link
from mavlink_sim.endpoint.commands import Commands
from mavlink_sim.endpoint.links import UdpLink, new_parser, parse_datagram
from mavlink_sim.endpoint.telemetry import Message, Telemetry
from mavlink_sim.truth_log import TruthLog
from mavlink_sim.vehicle.model import SimVehicle
from mavlink_sim.vehicle.records import Event, Snapshot

log = logging.getLogger(__name__)
AUTOPILOT_COMPONENT = 1


class _Capture:
    """The ``file`` of the vehicle's MAVLink object: encoders write here, we route it."""

    def __init__(self) -> None:
        self.last = b""

    def write(self, buf: bytes) -> None:
        self.last = bytes(buf)


class VehicleEndpoint:
    def __init__(self, vehicle: SimVehicle, *, system_id: int, flavour: Flavour,
                 links: list[UdpLink], unix_start_us: int, truth_log: TruthLog | None = None,
                 signing_key: SigningKey | None = None) -> None:
        self.vehicle = vehicle
        self.system_id = system_id
        self.flavour = flavour
        self.links = links
        self.truth_log = truth_log
        self._capture = _Capture()
        self.mav = mavlink.MAVLink(self._capture, srcSystem=system_id,
                                   srcComponent=AUTOPILOT_COMPONENT)
        self.telemetry = Telemetry(self.mav, flavour=flavour, unix_start_us=unix_start_us)
        self.commands = Commands(vehicle, self.telemetry, self.mav, flavour=flavour,
                                 system_id=system_id)
        self.missions = MissionServer(
            ServerConfig.for_flavour(flavour, system_id=system_id,
                                     component_id=AUTOPILOT_COMPONENT, home=vehicle.home),
            on_replaced=self._replaced)
        self._parsers = {id(link): new_parser() for link in links}
        # Each link checks what it receives by its own policy (and, without a key, warns that
        # it runs unsigned); one state signs what we send.
        for index, link in enumerate(links):
            signed = secure_link(self._parsers[id(link)], signing_key, policy=link.spec.policy,
                                 link_id=10 + index, sign_outgoing=False,
                                 label=f"{link.spec.name} {link.spec.url}")
            peers = getattr(link, "peers", None)
            if peers is not None:
                peers.signed = signed  # a signed link's peers are those that sign correctly
        if signing_key is not None:
            secure_link(self.mav, signing_key, policy="require_signed", link_id=10)
        self.routes: dict[tuple[int, int], set[int]] = {}
        self.sent: Counter[str] = Counter()
        self.received: Counter[str] = Counter()
        self.forwarded = 0
        self.errors = 0

    def load_mission(self, rows: tuple[ItemRow, ...]) -> None:
        """Put rows on the vehicle as if uploaded (autostart, --start-at); no event is sent."""
        self.missions.load(0, rows)
        self.vehicle.replace_mission(self.missions.stored(0))  # what the autopilot kept

    def _replaced(self, event: MissionReplaced) -> None:
        if event.mission_type == 0:
            self.vehicle.replace_mission(event.rows)

    # --- out --------------------------------------------------------------------------------
    def send(self, msg: Message) -> None:
        buf = msg.pack(self.mav)
        self.mav.seq = (self.mav.seq + 1) % 256
        self.sent[msg.get_type()] += 1
        for link in self._links_for(getattr(msg, "target_system", None),
                                    getattr(msg, "target_component", 0), exclude=None):
            link.send(buf)

    def send_all(self, msgs: list[Message]) -> None:
        for m in msgs:
            self.send(m)

    def publish(self, snapshot: Snapshot, events: list[Event]) -> None:
        """Events (STATUSTEXT, MISSION_ITEM_REACHED...) and whatever streams are due."""
        for event in events:
            self.send_all(self.telemetry.for_event(event, snapshot))
        self.send_all(self.telemetry.due(snapshot))

    def heartbeat(self) -> None:
        self.send(self.telemetry.heartbeat(self.vehicle.snapshot()))

    def tick(self, now_s: float) -> None:
        self.send_all(self.missions.on_tick(now_s))

    # --- in ---------------------------------------------------------------------------------
    def on_datagram(self, link: UdpLink, data: bytes, now_s: float,
                    address: tuple[str, int] | None = None) -> None:
        """Every accepted frame of a datagram; its sender (``address``) may become a peer."""
        for msg in parse_datagram(self._parsers[id(link)], data):
            if address is not None:
                link.heard(address, msg)
            try:
                self.on_message(link, msg, now_s)
            except Exception:  # a hostile field must cost one message, not the vehicle
                self.errors += 1
                log.warning("dropped a %s that broke its handler", msg.get_type(), exc_info=True)

    def on_message(self, link: UdpLink, msg: Any, now_s: float) -> None:
        src = (msg.get_srcSystem(), msg.get_srcComponent())
        if src[0] == self.system_id and src[1] == AUTOPILOT_COMPONENT:
            return  # our own frames coming back (a loop in someone's routing)
        self.received[msg.get_type()] += 1
        self.routes.setdefault(src, set()).add(id(link))
        target_system = getattr(msg, "target_system", None)
        target_component = getattr(msg, "target_component", 0)
        for other in self._links_for(target_system, target_component, exclude=link):
            other.send(msg.get_msgbuf())
            self.forwarded += 1
        if target_system in (None, 0, self.system_id) and target_component in (
                0, AUTOPILOT_COMPONENT):
            self.send_all(self.missions.on_message(msg, now_s))
            self.send_all(self.commands.on_message(msg))

    def _links_for(self, target_system: int | None, target_component: int,
                   exclude: UdpLink | None) -> list[UdpLink]:
        others = [lk for lk in self.links if lk is not exclude]
        if target_system in (None, 0):
            return others
        if target_system == self.system_id and target_component == AUTOPILOT_COMPONENT:
            return []
        known: set[int] = set()
        for (sysid, compid), where in self.routes.items():
            if sysid == target_system and (target_component == 0 or compid == target_component):
                known |= where
        if not known:
            if target_system == self.system_id:
                return []  # one of our own components we have never heard: nowhere to go
            return others
        return [lk for lk in others if id(lk) in known]
