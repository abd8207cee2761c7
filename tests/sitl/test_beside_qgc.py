"""Beside QGroundControl: a replanning flight on PX4 SITL with a QGC-like client on PX4's GCS
port (UDP 14550) from before the first upload to after the landing.

The GCS gets its own MAVLink instance on PX4, started as docs/sitl.md says ("Beside
QGroundControl"), and takes UDP 14560; the agent reaches it over its own UDP link. The client
(tests/sitl/qgc_client.py: 255/190, plain common.xml) downloads the mission every 5 s and
uploads and reads back a rally point every 20 s while the GCS uploads the original mission and
the replan. One flight; each test reads one thing from it.
"""

from __future__ import annotations

import json
from dataclasses import dataclass

import pytest

from gcs.sitl.autopilot import Sitl
from missions.items import Flavour, ItemRow, rows_crc32
from tests.sitl.autopilots import ORIGIN_LAT_DEG, ORIGIN_LON_DEG
from tests.sitl.px4_flight import FlightResult, fly, px4_binary, replan_crcs, start_gcs_instance
from tests.sitl.qgc_client import MISSION, RALLY, Download, QgcClient, Seen

pytestmark = [pytest.mark.sitl, pytest.mark.integration, pytest.mark.timeout(1800)]

QGC_URL = "udpin:127.0.0.1:14550"


@dataclass(frozen=True, slots=True, kw_only=True)
class QgcFlight:
    flight: FlightResult
    seen: Seen
    last: Download  # downloaded by the client after the landing
    failure: BaseException | None


@pytest.fixture(scope="module")
def qgc_flight(tmp_path_factory: pytest.TempPathFactory) -> QgcFlight:
    px4_binary()  # skips naming PX4_SITL when unset
    workdir = tmp_path_factory.mktemp("beside-qgc")
    clients: list[QgcClient] = []

    def after_boot(sitl: Sitl) -> None:
        start_gcs_instance()
        client = QgcClient(QGC_URL, rally_lat_lon_e7=(round(ORIGIN_LAT_DEG * 1e7),
                                                       round(ORIGIN_LON_DEG * 1e7)))
        client.start()
        clients.append(client)

    lasts: list[Download] = []

    def after_landing(sitl: Sitl) -> None:
        (client,) = clients
        client.stop()
        lasts.append(client.download_now(MISSION))

    try:
        flight = fly(workdir, gcs_vehicle_url="udpin:127.0.0.1:14560", after_boot=after_boot,
                     after_landing=after_landing)
    finally:
        for each in clients:
            each.close()
    (client,) = clients
    (last,) = lasts
    result = QgcFlight(flight=flight, seen=client.seen, last=last, failure=client.failure)
    print(json.dumps(_summary(result), indent=1))
    return result


def _summary(q: QgcFlight) -> dict[str, object]:
    s = q.seen
    missions = [d for d in s.downloads if d.mission_type == MISSION]
    return {
        "outcome": q.flight.record["outcome"], "replans": q.flight.record.get("replans"),
        "replan_latency_s": q.flight.record.get("replan_latency_s"),
        "wall_s": q.flight.wall_s, "upload": q.flight.upload,
        "mission_ids": [(round(t, 1), f"{i:08x}", n) for t, i, n in s.mission_ids],
        "announced": [(round(t, 1), n, f"{i:08x}") for t, n, i in s.announced],
        "downloads": len(missions), "download_ids": sorted({f"{d.opaque_id:08x}"
                                                            for d in missions}),
        "download_repeats": sum(d.repeats for d in s.downloads),
        "download_restarts": sum(d.restarts for d in s.downloads),
        "download_errors": [d.error for d in s.downloads if d.error],
        "rally_uploads": [(round(u.finished_s - u.started_s, 3), u.ack_type, u.repeats)
                          for u in s.uploads],
        "texts": [f"{t.system_id}/{t.component_id} {t.text}" for t in s.texts],
        "failure": repr(q.failure) if q.failure else None,
        "track": [(round(t, 1), lat, lon, alt) for t, lat, lon, alt in s.track],
    }


def _rows(d: Download) -> list[ItemRow]:
    return [ItemRow(seq=n, frame=i.frame, command=i.command, current=0,
                    autocontinue=i.autocontinue, param1=i.params[0], param2=i.params[1],
                    param3=i.params[2], param4=i.params[3], x=i.x, y=i.y, z=i.z)
            for n, i in enumerate(d.items)]


def test_the_flight_replans_and_lands_at_base(qgc_flight: QgcFlight) -> None:
    record = qgc_flight.flight.record
    assert record["outcome"] == "landed_at_base", record
    assert record["replans"] >= 1, record


def test_every_gcs_upload_is_verified(qgc_flight: QgcFlight) -> None:
    """The original and each replan were read back as sent; none needed a second attempt."""
    log = qgc_flight.flight.serve_log
    assert qgc_flight.flight.upload["attempts"] == 1, qgc_flight.flight.upload
    assert replan_crcs(log), log[-3000:]
    assert "attempt" not in "".join(ln for ln in log.splitlines() if "WARNING" in ln), \
        [ln for ln in log.splitlines() if "attempt" in ln]
    assert "upload_failed" not in log


def test_every_client_download_completes(qgc_flight: QgcFlight) -> None:
    q = qgc_flight
    assert q.failure is None, repr(q.failure)
    missions = [d for d in q.seen.downloads if d.mission_type == MISSION]
    assert len(missions) >= 20, len(missions)
    assert [d.error for d in q.seen.downloads if d.error] == []


def test_each_download_is_a_mission_the_gcs_put_on_the_vehicle(qgc_flight: QgcFlight) -> None:
    """In the canonical form the GCS verifies (missions.stored, PX4's), each download with items
    is the original or a replan, and downloads under one opaque id are the same items."""
    q = qgc_flight
    ours = {int(str(q.flight.upload["crc32"]), 16), *replan_crcs(q.flight.serve_log)}
    by_id: dict[int, str] = {}
    for d in (x for x in q.seen.downloads if x.mission_type == MISSION and x.count > 0):
        assert rows_crc32(_rows(d), Flavour.PX4) in ours, (d.opaque_id, d.count)
        items = repr(d.items)  # NaN params (PX4's unset yaw) compare equal as text
        assert by_id.setdefault(d.opaque_id, items) == items, d.opaque_id


def test_the_client_learns_the_mission_changed(qgc_flight: QgcFlight) -> None:
    """MISSION_CURRENT's mission id moves from the original's to the replan's, PX4 announces the
    replan with an unsolicited MISSION_COUNT carrying the same id, and the client's download
    after the landing is the replan under that id."""
    q = qgc_flight
    ids = [i for _, i, _ in q.seen.mission_ids if i != 0]
    original = next(d.opaque_id for d in q.seen.downloads
                    if d.mission_type == MISSION and d.count > 0)
    assert ids and ids[0] == original, (ids, original)
    assert len(set(ids)) >= 2 and ids[-1] != original, ids
    assert q.last.error == "" and q.last.opaque_id == ids[-1], (q.last, ids)
    assert rows_crc32(_rows(q.last), Flavour.PX4) == replan_crcs(q.flight.serve_log)[-1]
    assert ids[-1] in {i for _, _, i in q.seen.announced}, q.seen.announced


def test_the_client_rally_uploads_are_accepted(qgc_flight: QgcFlight) -> None:
    uploads = qgc_flight.seen.uploads
    assert uploads and all(u.ack_type == 0 for u in uploads), uploads
    rally = [d for d in qgc_flight.seen.downloads if d.mission_type == RALLY]
    assert rally and all(d.count == 1 and d.items[0].command == 5100 for d in rally), rally


def test_the_client_hears_the_agent_explain_the_replan(qgc_flight: QgcFlight) -> None:
    """From the vehicle's system id, as QGroundControl lists a vehicle's messages."""
    texts = [t.text for t in qgc_flight.seen.texts if (t.system_id, t.component_id) == (1, 191)]
    assert any(t.startswith("Hold: fault cell loss") for t in texts), texts
    assert any(t.startswith("Resume: new plan") for t in texts), texts


def test_the_client_hears_the_gcs_explain_the_plan(qgc_flight: QgcFlight) -> None:
    """The GCS's STATUSTEXT reaches PX4's GCS port too (from 255/195)."""
    texts = [t.text for t in qgc_flight.seen.texts
             if (t.system_id, t.component_id) == (255, 195)]
    assert any(t.startswith("GCS: replan") and "received" in t for t in texts), texts
    assert any(t.startswith("GCS plan") and "reward" in t and "s left" in t for t in texts), texts
