"""Mission records survive the process that wrote them; the newest wins."""

from __future__ import annotations

from pathlib import Path

from gcs.services.store import MissionRecord, MissionStore
from missions.items import Flavour


def _record(t: float, kind: str = "original") -> MissionRecord:
    return MissionRecord(system_id=3, flavour=Flavour.ARDUPILOT, scenario="default",
                         crc32=0xDEADBEEF, waypoint_of_row=(None, "W1", None),
                         reached_before=("W0",), kind=kind, request_id=None,
                         uploaded_unix_s=t)


def test_a_record_written_by_one_store_is_read_by_another(tmp_path: Path) -> None:
    """gcs upload and gcs serve are separate processes sharing the directory."""
    MissionStore(tmp_path).put(_record(1.0))
    assert MissionStore(tmp_path).get(3) == _record(1.0)


def test_the_newer_record_wins(tmp_path: Path) -> None:
    """A later upload from another process replaces what this one remembers."""
    mine = MissionStore(tmp_path)
    mine.put(_record(1.0))
    MissionStore(tmp_path).put(_record(2.0, kind="replan"))
    got = mine.get(3)
    assert got is not None and got.kind == "replan"


def test_without_a_directory_records_live_in_memory() -> None:
    """Tests and one-process runs need no files."""
    store = MissionStore()
    store.put(_record(1.0))
    assert store.get(3) == _record(1.0) and store.get(4) is None
