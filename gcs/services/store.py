"""The mission this GCS last put on each vehicle: what maps a request's next seq to a waypoint.

Kept in memory and, when a directory is given, as one JSON file per vehicle, so ``gcs serve``
knows the mission a separate ``gcs upload`` run put on the vehicle before departure.
"""

from __future__ import annotations

import json
import logging
import os
from dataclasses import dataclass
from pathlib import Path

from missions.formats.atomic import write_text_atomic
from missions.items import Flavour

log = logging.getLogger(__name__)


@dataclass(frozen=True, slots=True, kw_only=True)
class MissionRecord:
    """Per row (by seq): the plan waypoint the row belongs to, None for bends, home, takeoff."""

    system_id: int
    flavour: Flavour
    scenario: str
    crc32: int
    waypoint_of_row: tuple[str | None, ...]
    reached_before: tuple[str, ...]  # waypoints flown before this mission was uploaded
    kind: str  # "original" or "replan"
    request_id: int | None = None
    uploaded_unix_s: float = 0.0  # for operators reading the file; never used as a clock

    @property
    def item_count(self) -> int:
        return len(self.waypoint_of_row)

    def to_json(self) -> dict[str, object]:
        return {
            "system_id": self.system_id, "flavour": self.flavour.value, "scenario": self.scenario,
            "crc32": self.crc32, "item_count": self.item_count,
            "waypoint_of_row": list(self.waypoint_of_row),
            "reached_before": list(self.reached_before), "kind": self.kind,
            "request_id": self.request_id, "uploaded_unix_s": self.uploaded_unix_s,
        }

    @classmethod
    def from_json(cls, data: dict[str, object]) -> MissionRecord:
        return cls(
            system_id=int(data["system_id"]),  # type: ignore[call-overload]
            flavour=Flavour(str(data["flavour"])), scenario=str(data["scenario"]),
            crc32=int(data["crc32"]),  # type: ignore[call-overload]
            waypoint_of_row=tuple(data["waypoint_of_row"]),  # type: ignore[arg-type]
            reached_before=tuple(data["reached_before"]),  # type: ignore[arg-type]
            kind=str(data["kind"]),
            request_id=None if data.get("request_id") is None else int(data["request_id"]),  # type: ignore[call-overload]
            uploaded_unix_s=float(data.get("uploaded_unix_s", 0.0)),  # type: ignore[arg-type]
        )


class MissionStore:
    def __init__(self, directory: Path | None = None) -> None:
        self.directory = directory
        self._memory: dict[int, MissionRecord] = {}

    def _path(self, system_id: int) -> Path | None:
        return None if self.directory is None else self.directory / f"vehicle-{system_id}.json"

    def get(self, system_id: int) -> MissionRecord | None:
        """The newest record, from memory or from the file another process may have written."""
        mem = self._memory.get(system_id)
        path = self._path(system_id)
        if path is None or not path.exists():
            return mem
        try:
            disk = MissionRecord.from_json(json.loads(path.read_text(encoding="utf-8")))
        except (OSError, ValueError, KeyError, TypeError) as exc:
            log.warning("ignoring unreadable mission record %s: %s", path, exc)
            return mem
        if mem is None or disk.uploaded_unix_s > mem.uploaded_unix_s:
            self._memory[system_id] = disk
            return disk
        return mem

    def put(self, record: MissionRecord) -> None:
        self._memory[record.system_id] = record
        path = self._path(record.system_id)
        if path is not None:
            os.makedirs(path.parent, exist_ok=True)
            write_text_atomic(path, json.dumps(record.to_json(), indent=1) + "\n")
