"""The mission-protocol machines of missions/mavlink driven over a Router on wall time
(``Router.drive``: the shared driver of ``missions.mavlink.driver``).

Every upload is verified by readback: the vehicle's mission is downloaded again and compared,
row for row, in the canonical form of what the target's autopilot flavour keeps
(``missions.stored``), which the CRC32 reported to the agent covers too. An upload whose final
ACK was lost (outcome unknown) is settled by that same readback instead of being repeated
blindly.

Every wait is the link's retransmission timeout, measured from the transfers' own round trips:
an ``RttBook`` keeps each vehicle's estimate from one transfer to the next. A whole upload is
repeated until it is verified or its overall time (``give_up_at_s``) is spent; there is no count
of attempts.
"""

from __future__ import annotations

import asyncio
import logging
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

from gcs.link.router import Router
from missions.items import Flavour, ItemRow, rows_crc32, same_mission
from missions.mavlink.driver import asked_until_free, paused_after_refusal
from missions.mavlink.mission_client import MISSION_MESSAGES, DownloadClient, UploadClient
from missions.mavlink.rtt import RttEstimate
from missions.mavlink.transfer import (
    Failed,
    FailureReason,
    ProtocolTimeouts,
    Succeeded,
    TransferResult,
)

log = logging.getLogger(__name__)



class UploadError(RuntimeError):
    """An upload that could not be completed and verified; ``detail`` says at which step."""

    def __init__(self, detail: str, *, failure: Failed | None = None) -> None:
        self.detail = detail
        self.failure = failure
        super().__init__(detail)


@dataclass(frozen=True, slots=True, kw_only=True)
class VerifiedUpload:
    rows: tuple[ItemRow, ...]
    crc32: int
    attempts: int
    upload_s: float
    readback_s: float
    frames_sent: int = 0  # by our side, over every attempt, upload and readback
    frames_repeated: int = 0  # of those, retransmissions
    round_trip_s: float = math.nan  # the smoothed round trip after the last transfer


class RttBook:
    """The round-trip estimate of each vehicle's link, carried from one transfer to the next."""

    def __init__(self, timeouts: ProtocolTimeouts | None = None) -> None:
        self.timeouts = ProtocolTimeouts() if timeouts is None else timeouts
        self._by_system: dict[int, RttEstimate] = {}

    def get(self, system_id: int) -> RttEstimate:
        found = self._by_system.get(system_id)
        return RttEstimate(settings=self.timeouts.rtt) if found is None else found

    def put(self, system_id: int, estimate: RttEstimate) -> None:
        self._by_system[system_id] = estimate


@dataclass(frozen=True, slots=True, kw_only=True)
class Target:
    """Where a transfer goes and who we are on the wire."""

    system_id: int
    component_id: int
    source_system: int
    source_component: int
    flavour: Flavour
    timeouts: ProtocolTimeouts = field(default_factory=ProtocolTimeouts)


async def _drive(router: Router, machine: UploadClient | DownloadClient, target: Target,
                 rtts: RttBook) -> TransferResult:
    await router.drive(machine, system_id=target.system_id, message_types=MISSION_MESSAGES)
    rtts.put(target.system_id, machine.rtt)
    assert machine.result is not None
    return machine.result


def _upload_client(rows: Sequence[ItemRow], t: Target, rtt: RttEstimate,
                   give_up_at_s: float) -> UploadClient:
    return UploadClient(rows, target_system=t.system_id, target_component=t.component_id,
                        timeouts=t.timeouts, source_system=t.source_system,
                        source_component=t.source_component, rtt=rtt, give_up_at_s=give_up_at_s)


def _download_client(t: Target, rtt: RttEstimate, give_up_at_s: float) -> DownloadClient:
    return DownloadClient(target_system=t.system_id, target_component=t.component_id,
                          timeouts=t.timeouts, source_system=t.source_system,
                          source_component=t.source_component, rtt=rtt,
                          give_up_at_s=give_up_at_s)


async def download(router: Router, target: Target, *, rtts: RttBook | None = None,
                   give_up_at_s: float | None = None) -> TransferResult:
    """Download the vehicle's mission; a vehicle busy with another client's transfer is asked
    again after a pause, until ``give_up_at_s``."""
    book = RttBook(target.timeouts) if rtts is None else rtts
    loop = asyncio.get_running_loop()
    end_s = (loop.time() + target.timeouts.transfer_timeout_s if give_up_at_s is None
             else give_up_at_s)
    async with router.lock_for(target.system_id):
        result = await asked_until_free(
            lambda: _drive(router, _download_client(target, book.get(target.system_id), end_s),
                           target, book),
            give_up_at_s=end_s, note=_busy_note(target))
    assert result is not None  # _drive always ends with a result
    return result


def _busy_note(target: Target) -> Callable[[Failed, float], None]:
    def note(failure: Failed, pause_s: float) -> None:
        log.warning("vehicle %d busy (%s): asking again in %.1f s", target.system_id,
                    failure.describe(), pause_s)
    return note


async def upload_verified(router: Router, rows: Sequence[ItemRow], target: Target, *,
                          give_up_at_s: float | None = None,
                          rtts: RttBook | None = None) -> VerifiedUpload:
    """Upload, read back, compare; repeat the whole transfer until it is verified or
    ``give_up_at_s`` (loop time; None: ``target.timeouts.transfer_timeout_s`` from now). A
    vehicle busy with another client's transfer (QGroundControl's, say) is asked again after a
    pause; a refusal of the mission itself ends it."""
    loop = asyncio.get_running_loop()
    book = RttBook(target.timeouts) if rtts is None else rtts
    end_s = (loop.time() + target.timeouts.transfer_timeout_s if give_up_at_s is None
             else give_up_at_s)
    rows = tuple(rows)
    want_crc = rows_crc32(rows, target.flavour)
    last = "no attempt made"
    differs: str | None = None  # what a readback that did not match showed, if one did
    failure: Failed | None = None
    sent = repeated = refusals = 0
    attempt = 0
    async with router.lock_for(target.system_id):
        while loop.time() < end_s:
            attempt += 1
            t0 = loop.time()
            machine = _upload_client(rows, target, book.get(target.system_id), end_s)
            up = await _drive(router, machine, target, book)
            sent, repeated = sent + machine.frames_sent, repeated + machine.frames_repeated
            t1 = loop.time()
            if isinstance(up, Failed) and not up.outcome_unknown:
                failure, last = up, up.describe()
                if up.refused_for_now:
                    refusals += 1
                    if await paused_after_refusal(up, refusals, give_up_at_s=end_s,
                                                  note=_busy_note(target)):
                        continue
                    break
                log.warning("upload to %d attempt %d: %s", target.system_id, attempt, last)
                if up.reason is FailureReason.ACK_ERROR:
                    break  # the vehicle refused the mission: asking again gets the same answer
                continue
            reader = _download_client(target, book.get(target.system_id), end_s)
            back = await _drive(router, reader, target, book)
            sent, repeated = sent + reader.frames_sent, repeated + reader.frames_repeated
            t2 = loop.time()
            if not isinstance(back, Succeeded):
                failure, last = back, f"readback: {back.describe()}"
                log.warning("upload to %d attempt %d: %s", target.system_id, attempt, last)
                continue
            got_crc = rows_crc32(back.rows, target.flavour)
            if same_mission(back.rows, rows, target.flavour):
                return VerifiedUpload(rows=rows, crc32=want_crc, attempts=attempt,
                                      upload_s=t1 - t0, readback_s=t2 - t1, frames_sent=sent,
                                      frames_repeated=repeated,
                                      round_trip_s=book.get(target.system_id).srtt_s)
            last = differs = (f"readback differs ({target.flavour.value}): {back.count} rows "
                              f"crc {got_crc:08x}, sent {len(rows)} rows crc {want_crc:08x}")
            log.warning("upload to %d attempt %d: %s", target.system_id, attempt, last)
    raise UploadError(last if differs is None else differs, failure=failure)
