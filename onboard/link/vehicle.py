"""The agent's pymavlink link to its vehicle (and, with ``--gcs``, straight to the GCS).

Identity: the vehicle's sysid, compid 191 (MAV_COMP_ID_ONBOARD_COMPUTER), a 1 Hz heartbeat as
MAV_TYPE_ONBOARD_CONTROLLER. Telemetry becomes TelemetrySamples; REPLAN_STATUS and complete
LEG_BUDGETS become events (each LEG_BUDGETS chunk is acknowledged on the link it came in on).
REPLAN_REQUEST goes to the configured GCS (``gcs_system_id``/``gcs_component_id``, 255/195 by
default), and only that GCS's REPLAN_STATUS and LEG_BUDGETS count: another sender's are ignored (one
WARNING per sender). Everything else but heartbeats counts only from the vehicle's autopilot (its
system id, component 1) on the vehicle link: mission-protocol answers, command acks and telemetry
from anyone else are ignored the same way. A request is sent again after the retransmission
timeout of the link to the GCS (``missions.mavlink.rtt``: measured from each request's first
status, backed off on every resend) until a status for it arrives or the agent stops waiting.
After that, while no final status (UPLOADED, NO_PLAN, REFUSED) has come, a silence of
``STATUS_SILENCE_S`` (four of the GCS's 0.5 s status periods) sends the request once more: the GCS
answers a repeated request with its latest status, so a lost final status costs a poll, not the
agent's whole wait.
The status of a request that was sent more than once is no measurement (Karn); once the GCS has
answered, but before the first measurement, the round trip counts as the initial retransmission
timeout (``initial_rto_s``, 1 s), the GCS's own assumption for a link it has not measured, so the
agent's wait for a plan (``OnboardAgent``) covers a slow link even when its first requests were
lost.
Without ``--gcs`` replan messages reach the GCS through the vehicle's router; STATUSTEXT for the
operator always goes that way, to every ground station. The telemetry the monitor needs is asked
for with SET_MESSAGE_INTERVAL (``onboard.link.streams``), since ArduPilot streams nothing until
asked.
"""

from __future__ import annotations

import asyncio
import logging
import math
from collections.abc import AsyncIterator
from typing import Any

from missions.commands import MavCmd
from missions.items import ItemRow
from missions.mavlink.driver import asked_until_free, drive
from missions.mavlink.mission_client import MISSION_MESSAGES, DownloadClient
from missions.mavlink.peers import PeerPolicy
from missions.mavlink.replan import ReplanFault, ReplanRequest, ReplanState
from missions.mavlink.replan_codec import request_msg, status_from_msg
from missions.mavlink.rtt import RttEstimate
from missions.mavlink.signing import SigningKey
from missions.mavlink.statustext import OperatorText
from missions.mavlink.transfer import Failed, ProtocolTimeouts, Succeeded, TransferResult
from onboard.config import LinkConfig
from onboard.link.api import LinkEvent, MissionChanged, VehicleState
from onboard.link.assembler import AUTOPILOT_COMPONENT, TelemetryAssembler
from onboard.link.budgets import BudgetsAssembler
from onboard.link.commands import CommandSender, CommandTimeouts, NoAck
from onboard.link.connection import Connection, LinkError
from onboard.link.modes import Mode, set_mode_params
from onboard.link.streams import StreamRequests
from onboard.telemetry import Home, TelemetrySample

log = logging.getLogger(__name__)

MAV_TYPE_ONBOARD_CONTROLLER = 18
MAV_AUTOPILOT_INVALID = 8
MAV_STATE_ACTIVE = 4
STREAM_CHECK_S = 0.5
HOME_POSITION_ID = 242
# Answers to what the agent asks of its autopilot: counted only from the autopilot.
AUTOPILOT_ANSWERS = MISSION_MESSAGES | {"COMMAND_ACK"}
HEARTBEAT_S = 1.0
# How long a mode command without a COMMAND_ACK waits for the autopilot's heartbeat to show the
# mode: two periods of the usual 1 Hz heartbeat.
MODE_CONFIRM_S = 2.0
_SET_CURRENT_WAIT_S = 0.5
STATUS_SILENCE_S = 2.0
_FINAL_STATES = frozenset({ReplanState.UPLOADED, ReplanState.NO_PLAN, ReplanState.REFUSED})
_IDLE_WAKE_S = 0.05


class MavlinkVehicleLink:
    def __init__(self, config: LinkConfig, *, series_cells: int,
                 mission_timeouts: ProtocolTimeouts = ProtocolTimeouts(),
                 command_timeouts: CommandTimeouts = CommandTimeouts(),
                 signing_key: SigningKey | None = None) -> None:
        self.config = config
        self._sysid, self._compid = config.system_id, config.component_id
        self._gcs_ids = (config.gcs_system_id, config.gcs_component_id)
        # (sender, role) pairs already warned about, and how many messages were ignored.
        self._untrusted: set[tuple[tuple[int, int], str]] = set()
        self.untrusted_ignored = 0
        # On an unsigned listening link only the autopilot and the trusted GCS (whose messages
        # reach the vehicle link through the vehicle's router) are answered, on the --gcs link
        # only the GCS; on a signed one, whoever signs correctly.
        self.vehicle = Connection(config.connect, handler=self._on_message,
                                  source_system=self._sysid, source_component=self._compid,
                                  signing_key=signing_key, link_id=20,
                                  peer_policy=PeerPolicy.of(identities=(
                                      (self._sysid, AUTOPILOT_COMPONENT), self._gcs_ids)
                                  ).with_configured(addresses=config.peers,
                                                    identities=config.trusted))
        try:
            self.gcs = Connection(config.gcs, handler=self._on_message,
                                  source_system=self._sysid, source_component=self._compid,
                                  signing_key=signing_key, link_id=21,
                                  peer_policy=PeerPolicy.of(identities=(self._gcs_ids,))
                                  .with_configured(addresses=config.peers,
                                                   identities=config.trusted)
                                  ) if config.gcs else None
        except BaseException:
            self.vehicle.close()  # its port would stay bound until the process exits
            raise
        self._telemetry = TelemetryAssembler(system_id=self._sysid, series_cells=series_cells)
        self._budgets = BudgetsAssembler()
        self._commands = CommandSender(send=self.vehicle.send, target_system=self._sysid,
                                       target_component=AUTOPILOT_COMPONENT,
                                       timeouts=command_timeouts)
        self._mission_timeouts = mission_timeouts
        self._samples: asyncio.Queue[TelemetrySample] = asyncio.Queue()
        self._events: asyncio.Queue[LinkEvent] = asyncio.Queue()
        self._mission_inbox: asyncio.Queue[Any] | None = None
        self._mission_lock = asyncio.Lock()
        self._pending: tuple[int, Any] | None = None  # (request id, REPLAN_REQUEST message)
        self._pending_sent_s = 0.0  # when the pending request was last sent
        self._pending_first_s = 0.0  # when it was first sent
        self._pending_resent = False
        # After its first status, the request still waiting for a final one, and when a status
        # for it last came (or it was last sent).
        self._polling: tuple[int, Any] | None = None
        self._polled_s = 0.0
        self._gcs_rtt = RttEstimate(settings=mission_timeouts.rtt)
        self._gcs_answered = False  # a status came for some request (measured or not)
        self._mission_rtt = RttEstimate(settings=mission_timeouts.rtt)
        self._ready = asyncio.Event()
        self._current_waiters: list[tuple[int, asyncio.Future[None]]] = []
        self._last_total = -1
        self._streams = StreamRequests()

    # --- the VehicleLink protocol ------------------------------------------------------------
    @property
    def home(self) -> Home | None:
        return self._telemetry.home

    def state(self) -> VehicleState:
        t = self._telemetry
        rtt = self._gcs_rtt
        return VehicleState(autopilot=t.autopilot, mode=t.mode, armed=t.armed, time_s=t.time_s,
                            mission_seq=t.mission_seq, mission_total=t.mission_total,
                            gcs_round_trip_s=rtt.round_trip_s
                            if rtt.measured or self._gcs_answered else math.nan)

    async def run(self) -> None:
        try:
            async with asyncio.TaskGroup() as tg:
                tg.create_task(self.vehicle.run())
                if self.gcs is not None:
                    tg.create_task(self.gcs.run())
                tg.create_task(self._heartbeats())
                tg.create_task(self._resend_requests())
                tg.create_task(self._request_streams())
        finally:
            self.close()

    async def wait_ready(self, timeout_s: float) -> None:
        loop = asyncio.get_running_loop()
        deadline = loop.time() + timeout_s
        next_home_request = loop.time() + 1.0
        while not self._ready.is_set():
            left = deadline - loop.time()
            if left <= 0:
                missing = [name for name, ok in (
                    ("heartbeat", self._telemetry.autopilot is not None),
                    ("vehicle clock", math.isfinite(self._telemetry.time_s)),
                    ("HOME_POSITION", self._telemetry.home is not None)) if not ok]
                raise LinkError(f"vehicle {self._sysid} on {self.config.connect}: no "
                                f"{', '.join(missing)} within {timeout_s:g} s")
            if self._telemetry.autopilot is not None and loop.time() >= next_home_request:
                # Autopilots that do not stream HOME_POSITION send it when asked.
                self.vehicle.send(self.vehicle.mav.command_long_encode(
                    self._sysid, AUTOPILOT_COMPONENT, MavCmd.REQUEST_MESSAGE, 0,
                    HOME_POSITION_ID, 0, 0, 0, 0, 0, 0))
                next_home_request = loop.time() + 2.0
            try:
                # asyncio.timeout, not wait_for: 3.11's wait_for can swallow a cancel that
                # arrives as the awaited item does, and the task then never stops.
                async with asyncio.timeout(min(left, 0.25)):
                    await self._ready.wait()
            except TimeoutError:
                pass

    async def samples(self) -> AsyncIterator[TelemetrySample]:
        while True:
            yield await self._samples.get()

    async def events(self) -> AsyncIterator[LinkEvent]:
        while True:
            yield await self._events.get()

    async def set_mode(self, mode: Mode) -> None:
        autopilot = self._telemetry.autopilot
        if autopilot is None:
            raise LinkError("no autopilot heartbeat yet: its mode numbering is unknown")
        log.info("event=mode_command mode=%s", mode)
        try:
            await self._commands.send(MavCmd.DO_SET_MODE, set_mode_params(mode, autopilot))
        except NoAck as exc:
            # A lost COMMAND_ACK is not a lost command: the autopilot's heartbeat says which
            # mode it is in, so the command counts as done once the heartbeat shows the mode.
            loop = asyncio.get_running_loop()
            until_s = loop.time() + MODE_CONFIRM_S
            while self._telemetry.mode is not mode:
                if loop.time() >= until_s:
                    raise LinkError(f"{exc}; the heartbeat still shows {self._telemetry.mode} "
                                    f"after {MODE_CONFIRM_S:g} s") from None
                await asyncio.sleep(_IDLE_WAKE_S)
            log.warning("event=mode_confirmed_by_heartbeat mode=%s: %s", mode, exc)

    async def set_current(self, seq: int) -> None:
        loop = asyncio.get_running_loop()
        for _ in range(3):
            done: asyncio.Future[None] = loop.create_future()
            self._current_waiters.append((seq, done))
            self.vehicle.send(self.vehicle.mav.mission_set_current_encode(
                self._sysid, AUTOPILOT_COMPONENT, seq))
            try:
                async with asyncio.timeout(_SET_CURRENT_WAIT_S):  # not wait_for (see above)
                    await done
                return
            except TimeoutError:
                continue
            finally:
                self._current_waiters = [w for w in self._current_waiters if w[1] is not done]
        raise LinkError(f"MISSION_SET_CURRENT {seq}: MISSION_CURRENT never showed it")

    def request_replan(self, request: ReplanRequest) -> None:
        msg = request_msg(request, target_system=self._gcs_ids[0],
                          target_component=self._gcs_ids[1])
        self._pending = self._polling = (request.request_id, msg)
        self._send_gcs(msg)
        self._pending_sent_s = self._pending_first_s = self._polled_s = \
            asyncio.get_running_loop().time()
        self._pending_resent = False
        log.info("event=replan_request_sent request=%d fault=%s next_seq=%d time_s=%.0f "
                 "time_std_s=%.0f energy_wh=%.2f energy_std_wh=%.2f parasitic_w=%.1f "
                 "speed_factor=%.2f", request.request_id, ReplanFault(request.fault_type).name,
                 request.next_seq, request.remaining_flight_time_s,
                 request.remaining_flight_time_std_s, request.remaining_energy_wh,
                 request.remaining_energy_std_wh, request.parasitic_power_w, request.speed_factor)

    def cancel_request(self) -> None:
        self._pending = self._polling = None

    def send_statustext(self, text: OperatorText) -> None:
        self.vehicle.send(self.vehicle.mav.statustext_encode(
            int(text.severity), text.text.encode("ascii", errors="replace")))

    async def download_mission(self) -> tuple[ItemRow, ...]:
        """The vehicle's mission; an autopilot busy with another client's transfer (a GCS
        uploading) is asked again after a pause, within the transfer timeout."""
        end_s = asyncio.get_running_loop().time() + self._mission_timeouts.transfer_timeout_s
        async with self._mission_lock:
            result = await asked_until_free(lambda: self._download_once(end_s),
                                            give_up_at_s=end_s, note=_note_refusal)
        if not isinstance(result, Succeeded):
            raise LinkError(f"mission download: {result.describe() if result else 'no result'}")
        return result.rows

    async def _download_once(self, give_up_at_s: float) -> TransferResult | None:
        inbox: asyncio.Queue[Any] = asyncio.Queue()
        machine = DownloadClient(target_system=self._sysid, target_component=AUTOPILOT_COMPONENT,
                                 timeouts=self._mission_timeouts, source_system=self._sysid,
                                 source_component=self._compid, rtt=self._mission_rtt,
                                 give_up_at_s=give_up_at_s)
        self._mission_inbox = inbox
        try:
            await drive(machine, inbox=inbox, send=self.vehicle.send)
        finally:
            self._mission_inbox = None
            self._mission_rtt = machine.rtt
        return machine.result

    def close(self) -> None:
        for conn in (self.vehicle, self.gcs):
            if conn is not None:
                conn.close()

    # --- receive -----------------------------------------------------------------------------
    def _on_message(self, msg: Any, conn: Connection) -> None:
        kind = msg.get_type()
        if kind == "REPLAN_STATUS":
            self._on_status(msg)
            return
        if kind == "LEG_BUDGETS":
            self._on_budgets(msg, conn)
            return
        sender = (msg.get_srcSystem(), msg.get_srcComponent())
        if sender == (self._sysid, self._compid):
            return  # our own frames coming back (a loop in someone's routing)
        from_autopilot = sender == (self._sysid, AUTOPILOT_COMPONENT) and conn is self.vehicle
        if not from_autopilot and kind in AUTOPILOT_ANSWERS:
            if self._addressed_to_us(msg):  # others' traffic the router passes on: not ours
                self._warn_untrusted(msg, trusted=(self._sysid, AUTOPILOT_COMPONENT),
                                     role="autopilot")
            return
        if msg.get_srcSystem() != self._sysid or conn is not self.vehicle:
            return
        if not from_autopilot and kind != "HEARTBEAT":
            # Telemetry too comes from the autopilot alone; another component of the vehicle
            # (or someone posing as one) is not heard.
            self._warn_untrusted(msg, trusted=(self._sysid, AUTOPILOT_COMPONENT),
                                 role="autopilot")
            return
        if kind in MISSION_MESSAGES:
            if self._mission_inbox is not None:
                self._mission_inbox.put_nowait(msg)
            return
        if kind == "COMMAND_ACK":
            self._commands.on_ack(msg)
            return
        self._streams.seen(kind, asyncio.get_running_loop().time())
        sample = self._telemetry.on_message(msg)
        if kind == "MISSION_CURRENT":
            self._on_mission_current()
        if self._telemetry.ready:
            self._ready.set()
        if sample is not None:
            self._samples.put_nowait(sample)

    def _on_mission_current(self) -> None:
        seq, total = self._telemetry.mission_seq, self._telemetry.mission_total
        for want, done in self._current_waiters:
            if want == seq and not done.done():
                done.set_result(None)
        if total != self._last_total:
            if self._last_total >= 0:
                self._events.put_nowait(MissionChanged(count=total))
            self._last_total = total

    def _addressed_to_us(self, msg: Any) -> bool:
        return (int(msg.target_system) in (0, self._sysid)
                and int(msg.target_component) in (0, self._compid))

    def _from_trusted_gcs(self, msg: Any) -> bool:
        if (msg.get_srcSystem(), msg.get_srcComponent()) == self._gcs_ids:
            return True
        self._warn_untrusted(msg, trusted=self._gcs_ids, role="gcs")
        return False

    def _warn_untrusted(self, msg: Any, *, trusted: tuple[int, int], role: str) -> None:
        """One WARNING per sender (and role) whose messages are ignored; a count for the rest."""
        sender = (msg.get_srcSystem(), msg.get_srcComponent())
        self.untrusted_ignored += 1
        if (sender, role) not in self._untrusted:
            self._untrusted.add((sender, role))
            log.warning("event=untrusted_sender type=%s sender=%d/%d trusted_%s=%d/%d signed=%s: "
                        "ignored (this sender's further messages too, without another line)",
                        msg.get_type(), *sender, role, *trusted, msg.get_signed())

    def _on_status(self, msg: Any) -> None:
        if not self._addressed_to_us(msg) or not self._from_trusted_gcs(msg):
            return
        try:
            status = status_from_msg(msg)
        except ValueError:
            log.warning("event=status_unknown_state state=%d", int(msg.state))
            return
        if self._pending is not None and self._pending[0] == status.request_id:
            if not self._pending_resent:  # Karn: a resent request's answer is ambiguous
                now_s = asyncio.get_running_loop().time()
                self._gcs_rtt = self._gcs_rtt.sampled(now_s - self._pending_first_s)
            self._gcs_answered = True
            self._pending = None
        if self._polling is not None and self._polling[0] == status.request_id:
            self._polled_s = asyncio.get_running_loop().time()
            if status.state in _FINAL_STATES:
                self._polling = None
        log.info("event=replan_status request=%d state=%s items=%d crc32=%08x reason=%d",
                 status.request_id, status.state.name.lower(), status.item_count,
                 status.mission_crc32, status.reason)
        self._events.put_nowait(status)

    def _on_budgets(self, msg: Any, conn: Connection) -> None:
        if not self._addressed_to_us(msg) or not self._from_trusted_gcs(msg):
            return
        ack, done = self._budgets.on_chunk(msg)
        conn.send(conn.mav.leg_budgets_ack_encode(
            msg.get_srcSystem(), msg.get_srcComponent(), ack.mission_crc32, ack.total_legs,
            ack.next_leg_index))
        if done is not None:
            log.info("event=leg_budgets crc32=%08x legs=%d", done.mission_crc32, len(done.legs))
            self._events.put_nowait(done)

    # --- send --------------------------------------------------------------------------------
    def _send_gcs(self, msg: Any) -> None:
        (self.gcs or self.vehicle).send(msg)

    async def _heartbeats(self) -> None:
        loop = asyncio.get_running_loop()
        next_at = loop.time()
        while True:
            for conn in (self.vehicle, self.gcs):
                if conn is not None:
                    conn.send(conn.mav.heartbeat_encode(
                        MAV_TYPE_ONBOARD_CONTROLLER, MAV_AUTOPILOT_INVALID, 0, 0,
                        MAV_STATE_ACTIVE))
            next_at += HEARTBEAT_S  # from the previous slot, so the period does not drift
            await asyncio.sleep(max(next_at - loop.time(), 0.0))

    async def _request_streams(self) -> None:
        loop = asyncio.get_running_loop()
        while True:
            await asyncio.sleep(STREAM_CHECK_S)
            if self._telemetry.autopilot is None:
                continue  # nobody to ask yet
            for want in self._streams.due(loop.time()):
                self.vehicle.send(self.vehicle.mav.command_long_encode(
                    self._sysid, AUTOPILOT_COMPONENT, MavCmd.SET_MESSAGE_INTERVAL, 0,
                    want.message_id, want.interval_us, 0, 0, 0, 0, 0))
                log.debug("event=stream_requested message=%d interval_us=%.0f",
                          want.message_id, want.interval_us)

    async def _resend_requests(self) -> None:
        loop = asyncio.get_running_loop()
        while True:
            await asyncio.sleep(_IDLE_WAKE_S)
            pending = self._pending
            if pending is not None and loop.time() - self._pending_sent_s >= self._gcs_rtt.rto_s:
                self._send_gcs(pending[1])
                self._pending_sent_s = loop.time()
                self._pending_resent = True
                self._gcs_rtt = self._gcs_rtt.backed_off()
            polling = self._polling
            if (pending is None and polling is not None
                    and loop.time() - self._polled_s >= STATUS_SILENCE_S):
                log.info("event=replan_status_poll request=%d: no status for %.1f s",
                         polling[0], loop.time() - self._polled_s)
                self._send_gcs(polling[1])
                self._polled_s = loop.time()


def _note_refusal(failure: Failed, pause_s: float) -> None:
    log.warning("event=mission_download_refused %s; again in %.1f s", failure.describe(), pause_s)
