"""Hypothesis strategies for missions that every format must carry."""

from __future__ import annotations

import math

from hypothesis import strategies as st

from missions.commands import MavCmd, MavFrame
from missions.formats.document import Fence, FenceCircle, FencePolygon, PlanDocument, RallyPoint
from missions.items import Flavour
from missions.mission import GeoPoint, Mission, MissionItem

lat = st.floats(-89.9, 89.9, allow_nan=False)
lon = st.floats(-179.9, 179.9, allow_nan=False)
alt = st.floats(-100.0, 5000.0, allow_nan=False)
param = st.one_of(st.just(math.nan), st.floats(-1e6, 1e6, allow_nan=False), st.integers(-5, 100).map(float))
hold = st.one_of(st.just(math.nan), st.floats(0.0, 3600.0), st.integers(0, 100).map(float))


@st.composite
def positional_item(draw: st.DrawFn) -> MissionItem:
    command = draw(st.sampled_from([MavCmd.NAV_WAYPOINT, MavCmd.NAV_TAKEOFF, MavCmd.NAV_LAND,
                                    MavCmd.NAV_LOITER_TIME]))
    holds = command in (MavCmd.NAV_WAYPOINT, MavCmd.NAV_LOITER_TIME)  # param1 is a hold time
    return MissionItem(
        command=command,
        frame=draw(st.sampled_from([MavFrame.GLOBAL_RELATIVE_ALT, MavFrame.GLOBAL, MavFrame.GLOBAL_TERRAIN_ALT])),
        param1=draw(hold if holds else param), param2=draw(param), param3=draw(param), param4=draw(param),
        x=draw(lat), y=draw(lon), z=draw(alt), autocontinue=draw(st.booleans()),
    )


def change_speed(speed_m_s: float) -> MissionItem:
    return MissionItem(command=MavCmd.DO_CHANGE_SPEED, frame=MavFrame.MISSION, param1=1.0,
                       param2=speed_m_s, param3=-1.0, param4=0.0, x=0.0, y=0.0, z=math.nan)


@st.composite
def mission_items(draw: st.DrawFn) -> tuple[MissionItem, ...]:
    items = draw(st.lists(
        st.one_of(positional_item(), st.floats(0.0, 30.0).map(change_speed)), min_size=1, max_size=12
    ))
    for _ in range(draw(st.integers(0, 2))):
        at = draw(st.integers(0, len(items)))
        n = len(items) + 1
        target = draw(st.integers(1, n).filter(lambda t, at=at: t != at + 1))
        items.insert(at, MissionItem(command=MavCmd.DO_JUMP, frame=MavFrame.MISSION,
                                     param1=float(target), param2=float(draw(st.integers(-1, 5)))))
        # Inserting shifts the items after it; targets drawn earlier may now be off by one,
        # which is still a valid (if different) jump as long as it stays in range and off itself.
    return tuple(_fix_jumps(items))


def _fix_jumps(items: list[MissionItem]) -> list[MissionItem]:
    out = []
    n = len(items)
    for k, it in enumerate(items):
        if it.command == MavCmd.DO_JUMP and not (1 <= it.param1 <= n and it.param1 != k + 1):
            target = 1.0 if k != 0 else 2.0
            it = MissionItem(command=it.command, frame=it.frame, param1=target, param2=it.param2)
        out.append(it)
    return out


@st.composite
def documents(draw: st.DrawFn, *, fence_and_rally: bool = True) -> PlanDocument:
    home = GeoPoint(lat_deg=draw(lat), lon_deg=draw(lon), alt_amsl_m=draw(alt))
    fence, rally = Fence(), ()
    if fence_and_rally:
        polygons = draw(st.lists(
            st.lists(st.tuples(lat, lon), min_size=3, max_size=6, unique=True).map(
                lambda v: FencePolygon(inclusion=True, vertices_deg=tuple(v))),
            max_size=2,
        ))
        circles = draw(st.lists(st.builds(
            FenceCircle, inclusion=st.booleans(), lat_deg=lat, lon_deg=lon,
            radius_m=st.floats(0.5, 1e4)), max_size=2))
        fence = Fence(polygons=tuple(polygons), circles=tuple(circles))
        rally = tuple(draw(st.lists(st.builds(RallyPoint, lat_deg=lat, lon_deg=lon, alt_rel_m=alt), max_size=3)))
    return PlanDocument(
        mission=Mission(items=draw(mission_items()), home=home),
        flavour=draw(st.sampled_from(list(Flavour))), fence=fence, rally=rally,
        cruise_speed_m_s=draw(st.floats(0.1, 40.0)), hover_speed_m_s=draw(st.floats(0.1, 20.0)),
    )
