"""Vehicle side of the MAVLink mission protocol: stores mission, fence and rally rows apart.

Pure state machine, driven like the clients: ``on_message(msg, now_s)`` for every received
message, ``on_tick(now_s)`` periodically; both return the messages to send. Downloads are served
statelessly from the stored rows (any number of clients at once); an upload is one transaction
with one client at a time (another client's COUNT or item is refused as the flavour refuses it:
ERROR on PX4, DENIED otherwise), and the stored rows change only when its last item has arrived, so an
abandoned or cancelled upload leaves the old mission in place. With a flavour
(``ServerConfig.for_flavour``, as the simulator runs it) items are stored as an autopilot of
that flavour stores them (``missions.stored.stored_row``: params it does not use zeroed,
altitude to its precision, its frame numbering) and ArduPilot's row 0 reads back as the
vehicle's home, so clients meet the same loss as on a real vehicle; without one they are stored
verbatim (the protocol alone, for tests of the transfer machines).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import ClassVar

from missions.errors import MissionsError
from missions.items import Flavour, ItemRow, home_item, item_to_row
from missions.mission import GeoPoint
from missions.mavlink import codec
from missions.mavlink.codec import MISSION_TYPE_ALL, MISSION_TYPES, Message, Received
from missions.mavlink.transfer import MissionResult
from missions.stored import stored_row


@dataclass(frozen=True, slots=True, kw_only=True)
class VehicleTimeouts:
    """The vehicle's timers while it receives an upload, PX4's defaults
    (PX4-Autopilot src/modules/mavlink/mavlink_mission.h: MAVLINK_MISSION_RETRY_TIMEOUT_DEFAULT
    = 250000 us, MAVLINK_MISSION_PROTOCOL_TIMEOUT_DEFAULT = 5000000 us; used in
    MavlinkMissionManager::send() in mavlink_mission.cpp).

    ``retry_s``: the item still missing is requested again this long after the last request was
    sent, with no limit on how often. ``protocol_s``: the upload is abandoned (the old mission
    stays) when nothing has come from the uploader for this long.
    """

    retry_s: float = 0.25
    protocol_s: float = 5.0

    def __post_init__(self) -> None:
        for name in ("retry_s", "protocol_s"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise MissionsError(f"VehicleTimeouts.{name}: must be > 0 (got {value!r})")


@dataclass(frozen=True, slots=True, kw_only=True)
class ServerConfig:
    """Who the server is and how it behaves.

    ``legacy_mission_request``: answer the deprecated MISSION_REQUEST with MISSION_ITEM, as
    ArduPilot does; otherwise refuse it with ACK UNSUPPORTED, as PX4 does. ``flavour``: how
    items are stored (None: verbatim); ``home``: what ArduPilot's mission row 0 reads back as
    (the row uploaded there when None).
    """

    system_id: int = 1
    component_id: int = 1
    flavour: Flavour | None = None
    home: GeoPoint | None = None
    legacy_mission_request: bool = False
    max_items: int = 1000
    timeouts: VehicleTimeouts = field(default_factory=VehicleTimeouts)

    def __post_init__(self) -> None:
        for name in ("system_id", "component_id"):
            value = getattr(self, name)
            if not 1 <= value <= 255:
                raise MissionsError(f"ServerConfig.{name}: must be 1..255 (got {value!r})")
        if not 1 <= self.max_items <= 65535:
            raise MissionsError(
                f"ServerConfig.max_items: must be 1..65535 (got {self.max_items!r})"
            )

    @classmethod
    def for_flavour(cls, flavour: Flavour | str, **kwargs: object) -> ServerConfig:
        flavour = Flavour(flavour)
        return cls(flavour=flavour, legacy_mission_request=flavour is Flavour.ARDUPILOT,
                   **kwargs)  # type: ignore[arg-type]


@dataclass(frozen=True, slots=True, kw_only=True)
class MissionReplaced:
    """The stored rows of ``mission_type`` changed (upload completed, or cleared)."""

    mission_type: int
    rows: tuple[ItemRow, ...]
    source_system: int
    source_component: int
    now_s: float


@dataclass(slots=True, kw_only=True)
class _Upload:
    owner: tuple[int, int]
    mission_type: int
    count: int
    rows: list[ItemRow]
    deadline_s: float  # when the missing item is requested again
    heard_s: float  # when the uploader was last heard


def _ignore(_: MissionReplaced) -> None:
    return None


class MissionServer:
    def __init__(
        self, config: ServerConfig | None = None, *,
        on_replaced: Callable[[MissionReplaced], None] = _ignore,
    ) -> None:
        self.config = ServerConfig() if config is None else config
        self._on_replaced = on_replaced
        self._stored: dict[int, tuple[ItemRow, ...]] = {t: () for t in MISSION_TYPES}
        self._upload: _Upload | None = None
        # The last completed upload, so a repeated last item (its ACK was lost) is ACKed again.
        self._last_commit: tuple[tuple[int, int], int, int] | None = None

    # --- inspection -------------------------------------------------------------------------
    def stored(self, mission_type: int = 0) -> tuple[ItemRow, ...]:
        return self._stored[int(mission_type)]

    @property
    def busy(self) -> bool:
        """True while an upload is in progress."""
        return self._upload is not None

    @property
    def next_deadline_s(self) -> float | None:
        up = self._upload
        if up is None:
            return None
        return min(up.deadline_s, up.heard_s + self.config.timeouts.protocol_s)

    def load(self, mission_type: int, rows: tuple[ItemRow, ...] | list[ItemRow]) -> None:
        """Set stored rows directly (vehicle boot, tests); no event is raised."""
        if int(mission_type) not in MISSION_TYPES:
            allowed = sorted(MISSION_TYPES)
            raise MissionsError(f"mission_type: not one of {allowed} (got {mission_type!r})")
        self._stored[int(mission_type)] = self._as_stored(int(mission_type), rows)

    def _as_stored(self, mission_type: int, rows: tuple[ItemRow, ...] | list[ItemRow]
                   ) -> tuple[ItemRow, ...]:
        flavour = self.config.flavour
        if flavour is None:
            return tuple(rows)
        kept = [stored_row(r, flavour) for r in rows]
        home = self.config.home
        if flavour is Flavour.ARDUPILOT and mission_type == 0 and kept and home is not None:
            kept[0] = stored_row(item_to_row(home_item(home), seq=0), flavour)
        return tuple(kept)

    # --- the protocol -----------------------------------------------------------------------
    def on_message(self, msg: Received, now_s: float) -> list[Message]:
        if not codec.addressed_to(msg, self.config.system_id, self.config.component_id):
            return []
        handler = self._handlers.get(msg.get_type())
        return [] if handler is None else handler(self, msg, now_s)

    def on_tick(self, now_s: float) -> list[Message]:
        up = self._upload
        if up is None:
            return []
        if now_s - up.heard_s >= self.config.timeouts.protocol_s:
            self._upload = None  # abandoned: the old mission stays
            return self._ack(up.owner, MissionResult.OPERATION_CANCELLED, up.mission_type)
        if now_s < up.deadline_s:
            return []
        up.deadline_s = now_s + self.config.timeouts.retry_s
        return [self._request(up)]

    def _reply(self, to: tuple[int, int], factory: Callable[..., Message], *args: int) -> Message:
        return factory(*args, target_system=to[0], target_component=to[1])

    def _request(self, up: _Upload) -> Message:
        return self._reply(up.owner, codec.request_int, len(up.rows), up.mission_type)

    def _ack(self, to: tuple[int, int], code: MissionResult, mission_type: int) -> list[Message]:
        return [self._reply(to, codec.ack, code, mission_type)]

    def _replace(
        self, mission_type: int, rows: tuple[ItemRow, ...], by: tuple[int, int], now_s: float
    ) -> None:
        self._stored[mission_type] = rows
        self._on_replaced(MissionReplaced(
            mission_type=mission_type, rows=rows, source_system=by[0], source_component=by[1],
            now_s=now_s,
        ))

    @property
    def _busy_result(self) -> MissionResult:
        """What a client hears while another one uploads: PX4 says MAV_MISSION_ERROR
        ("Busy"), ArduPilot MAV_MISSION_DENIED."""
        return MissionResult.ERROR if self.config.flavour is Flavour.PX4 else MissionResult.DENIED

    def _busy_for(self, who: tuple[int, int]) -> bool:
        return self._upload is not None and self._upload.owner != who

    def _on_count(self, msg: Received, now_s: float) -> list[Message]:
        who, mission_type, n = codec.sender(msg), int(msg.mission_type), int(msg.count)
        if mission_type not in MISSION_TYPES:
            return self._ack(who, MissionResult.UNSUPPORTED, mission_type)
        if self._busy_for(who):
            return self._ack(who, self._busy_result, mission_type)
        # From here a COUNT from the uploader itself restarts its upload.
        self._upload = None
        if n > self.config.max_items:
            return self._ack(who, MissionResult.NO_SPACE, mission_type)
        if n == 0:
            self._replace(mission_type, (), who, now_s)
            self._last_commit = None
            return self._ack(who, MissionResult.ACCEPTED, mission_type)
        self._upload = _Upload(
            owner=who, mission_type=mission_type, count=n, rows=[],
            deadline_s=now_s + self.config.timeouts.retry_s, heard_s=now_s,
        )
        return [self._request(self._upload)]

    def _on_item_int(self, msg: Received, now_s: float) -> list[Message]:
        who, mission_type, seq = codec.sender(msg), int(msg.mission_type), int(msg.seq)
        up = self._upload
        if up is None:
            if self._last_commit == (who, mission_type, seq + 1):
                return self._ack(who, MissionResult.ACCEPTED, mission_type)
            return []
        if up.owner != who:
            return self._ack(who, self._busy_result, mission_type)
        if mission_type != up.mission_type:
            return []
        up.heard_s = now_s
        if seq < len(up.rows):
            return []  # a duplicate answer to a repeated request
        if seq > len(up.rows):
            up.deadline_s = now_s + self.config.timeouts.retry_s
            return [self._request(up)]
        up.rows.append(codec.item_int_to_row(msg))
        if len(up.rows) < up.count:
            up.deadline_s = now_s + self.config.timeouts.retry_s
            return [self._request(up)]
        self._upload = None
        self._last_commit = (who, mission_type, up.count)
        self._replace(mission_type, self._as_stored(mission_type, up.rows), who, now_s)
        return self._ack(who, MissionResult.ACCEPTED, mission_type)

    def _on_request_list(self, msg: Received, now_s: float) -> list[Message]:
        who, mission_type = codec.sender(msg), int(msg.mission_type)
        if mission_type not in MISSION_TYPES:
            return self._ack(who, MissionResult.UNSUPPORTED, mission_type)
        return [self._reply(who, codec.count, len(self._stored[mission_type]), mission_type)]

    def _serve_item(self, msg: Received, encode: Callable[..., Message]) -> list[Message]:
        who, mission_type, seq = codec.sender(msg), int(msg.mission_type), int(msg.seq)
        if mission_type not in MISSION_TYPES:
            return self._ack(who, MissionResult.UNSUPPORTED, mission_type)
        rows = self._stored[mission_type]
        if not 0 <= seq < len(rows):
            return self._ack(who, MissionResult.INVALID_SEQUENCE, mission_type)
        return [encode(rows[seq], target_system=who[0], target_component=who[1])]

    def _on_request_int(self, msg: Received, now_s: float) -> list[Message]:
        return self._serve_item(msg, codec.row_to_item_int)

    def _on_request(self, msg: Received, now_s: float) -> list[Message]:
        if not self.config.legacy_mission_request:
            return self._ack(codec.sender(msg), MissionResult.UNSUPPORTED, int(msg.mission_type))
        return self._serve_item(msg, codec.row_to_item_float)

    def _on_clear_all(self, msg: Received, now_s: float) -> list[Message]:
        who, mission_type = codec.sender(msg), int(msg.mission_type)
        if mission_type not in MISSION_TYPES | {MISSION_TYPE_ALL}:
            return self._ack(who, MissionResult.UNSUPPORTED, mission_type)
        if self._busy_for(who):
            return self._ack(who, self._busy_result, mission_type)
        self._upload = None
        self._last_commit = None
        cleared = sorted(MISSION_TYPES) if mission_type == MISSION_TYPE_ALL else [mission_type]
        for each in cleared:
            self._replace(each, (), who, now_s)
        return self._ack(who, MissionResult.ACCEPTED, mission_type)

    def _on_ack(self, msg: Received, now_s: float) -> list[Message]:
        up = self._upload
        # During an upload, any ACK from the uploader for that type is a cancel.
        if up is None or codec.sender(msg) != up.owner:
            return []
        if int(msg.mission_type) == up.mission_type:
            self._upload = None
        return []

    _handlers: ClassVar[Mapping[str, Callable[[MissionServer, Received, float], list[Message]]]] = {
        "MISSION_COUNT": _on_count,
        "MISSION_ITEM_INT": _on_item_int,
        "MISSION_REQUEST_LIST": _on_request_list,
        "MISSION_REQUEST_INT": _on_request_int,
        "MISSION_REQUEST": _on_request,
        "MISSION_CLEAR_ALL": _on_clear_all,
        "MISSION_ACK": _on_ack,
    }
