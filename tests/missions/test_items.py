"""Mission <-> MISSION_ITEM_INT rows per flavour, the CRC32, and the plan-to-items rule."""

from __future__ import annotations

import math

import numpy as np
import pytest

from missions.commands import MavCmd, MavFrame
from missions.environment import Environment
from missions.items import Flavour, mission_to_rows, rows_crc32, rows_to_mission
from missions.mission import GeoPoint, Mission, MissionItem, waypoint
from missions.plan_items import plan_to_mission
from missions.trajectory import environment_nodes

HOME = GeoPoint(lat_deg=47.397742, lon_deg=8.545594, alt_amsl_m=488.0)


def _mission() -> Mission:
    return Mission(home=HOME, items=(
        waypoint(lat_deg=47.3978123, lon_deg=8.5456789, alt_rel_m=30.0, hold_s=85.0),
        MissionItem(command=MavCmd.DO_CHANGE_SPEED, frame=MavFrame.MISSION, param1=1.0,
                    param2=4.5, param3=-1.0, z=math.nan),
        waypoint(lat_deg=47.3979, lon_deg=8.5460, alt_rel_m=25.5),
    ))


def test_px4_numbers_the_first_item_zero() -> None:
    """PX4 flavour: seq 0 is the first item, marked current."""
    rows = mission_to_rows(_mission(), Flavour.PX4)
    assert [r.seq for r in rows] == [0, 1, 2]
    assert rows[0].command == MavCmd.NAV_WAYPOINT and rows[0].current == 1


def test_ardupilot_keeps_home_at_seq_zero() -> None:
    """ArduPilot flavour: seq 0 is home (frame GLOBAL, AMSL), the first item is seq 1."""
    rows = mission_to_rows(_mission(), Flavour.ARDUPILOT)
    assert len(rows) == 4
    assert rows[0].frame == MavFrame.GLOBAL and rows[0].x == round(HOME.lat_deg * 1e7)
    assert rows[1].command == MavCmd.NAV_WAYPOINT


@pytest.mark.parametrize("flavour", list(Flavour))
def test_rows_round_trip(flavour: Flavour) -> None:
    """Mission -> rows -> mission keeps every item within degE7 and float32 (ArduPilot: within
    the quarter centimetre its altitudes are sent at), NaN included."""
    alt_tol_m = 0.003 if flavour is Flavour.ARDUPILOT else 1e-5
    m = _mission()
    back = rows_to_mission(mission_to_rows(m, flavour), flavour)
    assert len(back.items) == len(m.items)
    for a, b in zip(m.items, back.items):
        assert a.command == b.command and a.frame == b.frame
        assert b.x == pytest.approx(a.x, abs=1e-7) and b.y == pytest.approx(a.y, abs=1e-7)
        assert (math.isnan(a.z) and math.isnan(b.z)) or b.z == pytest.approx(a.z, abs=alt_tol_m)
        assert math.isnan(b.param4) == math.isnan(a.param4)


@pytest.mark.parametrize("flavour", list(Flavour))
def test_crc_ignores_the_current_flag(flavour: Flavour) -> None:
    """The vehicle moves ``current`` as it flies; the CRC32 does not follow it."""
    from dataclasses import replace
    rows = mission_to_rows(_mission(), flavour)
    moved = [replace(r, current=1 - r.current) for r in rows]
    assert rows_crc32(moved, flavour) == rows_crc32(rows, flavour)


@pytest.mark.parametrize("flavour", list(Flavour))
def test_crc_changes_with_a_moved_position(flavour: Flavour) -> None:
    """One item 1e-7 degrees further north is another mission."""
    from dataclasses import replace
    rows = mission_to_rows(_mission(), flavour)
    changed = [*rows[:-1], replace(rows[-1], x=rows[-1].x + 1)]
    assert rows_crc32(changed, flavour) != rows_crc32(rows, flavour)


def test_ardupilot_altitude_survives_truncation_to_whole_cm() -> None:
    """ArduPilot truncates altitude to whole cm; the rows it is sent keep their own cm."""
    mission = Mission(home=HOME, items=tuple(
        waypoint(lat_deg=47.3978, lon_deg=8.5456, alt_rel_m=cm / 100.0) for cm in range(-300, 9000, 7)))
    rows = mission_to_rows(mission, Flavour.ARDUPILOT)[1:]
    stored_cm = [math.trunc(float(np.float32(r.z) * np.float32(100.0))) for r in rows]
    assert stored_cm == list(range(-300, 9000, 7))


def test_positional_item_with_nan_latitude_is_refused() -> None:
    """A waypoint whose latitude is NaN cannot become a row."""
    item = MissionItem(command=MavCmd.NAV_WAYPOINT, x=math.nan, y=8.5, z=10.0)
    with pytest.raises(ValueError, match="x is not finite"):
        mission_to_rows(Mission(items=(item,)))


def test_plan_becomes_waypoints_bends_and_landing(urban_env: Environment) -> None:
    """A plan's waypoints carry the dwell, bends have none, the last item lands at base."""
    nodes = environment_nodes(urban_env)
    route = ["BASE", "W53", "W02", "W09", "BASE"]
    planned = plan_to_mission(env=urban_env, nodes=nodes, route_ids=route, default_dwell_s=85.0,
                              takeoff=True)
    items = planned.mission.items
    assert items[0].command == MavCmd.NAV_TAKEOFF
    assert items[-1].command == MavCmd.NAV_LAND and items[-1].z == 0.0
    dwelling = [o for o in planned.waypoint_of_item if o is not None]
    assert dwelling == ["W53", "W02", "W09"]
    bends = sum(1 for a, b in zip(route, route[1:])
                for _ in nodes.paths.path(nodes.index(a), nodes.index(b))[1:-1])
    assert len(items) == 1 + 3 + bends + 1
    holds = {o: it.param1 for it, o in zip(items, planned.waypoint_of_item) if o is not None}
    assert holds == {w: urban_env.dwell_s(w, 85.0) for w in ("W53", "W02", "W09")}
    bend_holds = [it.param1 for it, o in zip(items, planned.waypoint_of_item)
                  if o is None and it.command == MavCmd.NAV_WAYPOINT]
    assert all(h == 0.0 for h in bend_holds)


def test_plan_items_follow_the_costed_path(urban_env: Environment) -> None:
    """The item positions, joined, are the obstacle-free path the planner costed, from its start."""
    nodes = environment_nodes(urban_env)
    route = ["BASE", "W41", "W13", "BASE"]
    planned = plan_to_mission(env=urban_env, nodes=nodes, route_ids=route, default_dwell_s=10.0)
    from missions.geo import geodetic_to_enu
    pts = np.array([[it.x, it.y, it.z + urban_env.origin.alt_amsl_m] for it in planned.mission.items])
    enu = geodetic_to_enu(urban_env.origin, pts)
    expected = np.concatenate([nodes.positions_enu_m[[nodes.index(route[0])]]]
                              + [nodes.paths.path(nodes.index(a), nodes.index(b))[1:]
                                 for a, b in zip(route, route[1:])])
    assert np.allclose(enu[:, :2], expected[:, :2], atol=1e-6)


def test_a_replan_starts_with_a_plain_waypoint_at_its_start(urban_env: Environment) -> None:
    """Without take-off the first item is the start (no dwell, no plan waypoint), so a vehicle that
    braked past the point it reported flies back onto the costed path first."""
    nodes = environment_nodes(urban_env)
    planned = plan_to_mission(env=urban_env, nodes=nodes, route_ids=["W41", "W13", "BASE"],
                              default_dwell_s=10.0)
    first = planned.mission.items[0]
    lat, lon, _ = urban_env.to_geodetic(nodes.positions_enu_m[nodes.index("W41")])
    assert first.command == MavCmd.NAV_WAYPOINT and first.param1 == 0.0
    assert (first.x, first.y) == pytest.approx((lat, lon), abs=1e-9)
    assert planned.waypoint_of_item[0] is None


@pytest.mark.parametrize(("flavour", "wire_target"), [(Flavour.PX4, 0), (Flavour.ARDUPILOT, 1)])
def test_do_jump_targets_the_same_item_in_both_flavours(flavour: Flavour, wire_target: int) -> None:
    """A DO_JUMP to item 1 (file numbering) jumps to the first item's seq on each autopilot."""
    m = Mission(home=HOME, items=(
        waypoint(lat_deg=47.3978, lon_deg=8.5457, alt_rel_m=30.0),
        MissionItem(command=MavCmd.DO_JUMP, frame=MavFrame.MISSION, param1=1.0, param2=3.0),
    ))
    rows = mission_to_rows(m, flavour)
    jump = next(r for r in rows if r.command == MavCmd.DO_JUMP)
    assert jump.param1 == wire_target
    assert rows[wire_target].command == MavCmd.NAV_WAYPOINT and rows[wire_target].frame != 0
    assert rows_to_mission(rows, flavour).items[1].param1 == 1.0
