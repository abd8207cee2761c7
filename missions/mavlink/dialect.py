"""Bind our dialect to a pymavlink connection.

pymavlink's ``mavutil.mavlink_connection`` decodes with whatever dialect it was imported with
(common by default). Replacing ``conn.mav`` with our dialect's ``MAVLink`` lets the same
connection send and decode REPLAN_* and LEG_BUDGETS* alongside every common.xml message.
"""

from __future__ import annotations

from typing import Any

from missions.mavlink import uav_replan_dialect as mavlink

# The message ids our dialect reserves (docs/dialect.md); 65000-65003 are in use.
DIALECT_MESSAGE_IDS = range(65000, 65010)


def is_dialect_message(msg: Any) -> bool:
    """REPLAN_* or LEG_BUDGETS*: what stock autopilot firmware neither knows nor forwards."""
    return msg.get_msgId() in DIALECT_MESSAGE_IDS


def mavlink_for(conn: Any, *, source_system: int, source_component: int) -> mavlink.MAVLink:
    """Install and return our dialect's MAVLink on ``conn`` (a pymavlink mavfile).

    Signing state (key, link id, timestamps, unsigned-callback), callbacks, the packet sequence
    and robust parsing carry over from the MAVLink object it replaces.
    """
    for name, value in (("source_system", source_system), ("source_component", source_component)):
        if not 0 <= value <= 255:
            raise ValueError(f"mavlink_for: {name} must be 0..255 (got {value!r})")
    old = conn.mav
    mav = mavlink.MAVLink(conn, srcSystem=source_system, srcComponent=source_component)
    mav.robust_parsing = getattr(old, "robust_parsing", True)
    if old is not None:
        mav.signing = old.signing
        mav.seq = old.seq
        mav.callback, mav.callback_args, mav.callback_kwargs = (
            old.callback, old.callback_args, old.callback_kwargs
        )
        mav.send_callback, mav.send_callback_args, mav.send_callback_kwargs = (
            old.send_callback, old.send_callback_args, old.send_callback_kwargs
        )
    conn.mav = mav
    conn.source_system, conn.source_component = source_system, source_component
    # mavfile swaps in a fresh common-dialect MAVLink when it first sees a v2 frame on a v1
    # link; pinning the link to 2.0 keeps ours in place.
    conn.WIRE_PROTOCOL_VERSION = "2.0"
    conn.first_byte = False
    return mav
