"""What telemetry the agent asks its autopilot for, and when it asks again."""

from __future__ import annotations

from onboard.link.streams import RETRY_S, SILENT_S, WANTED_HZ, StreamRequests


def test_everything_is_asked_for_at_first() -> None:
    """Before any telemetry, every wanted message is requested at its rate."""
    asked = {r.message_id: r.interval_us for r in StreamRequests().due(0.0)}
    assert asked == {msg_id: 1e6 / hz for msg_id, hz in WANTED_HZ.values()}


def test_a_flowing_message_is_not_asked_for_again() -> None:
    """A message that arrives is left alone; the silent ones are asked for again."""
    streams = StreamRequests()
    streams.due(0.0)
    for t in range(0, 10):
        streams.seen("BATTERY_STATUS", float(t))
    again = {r.message_id for r in streams.due(10.0)}
    assert 147 not in again and 33 in again


def test_a_silent_message_is_asked_for_at_most_every_retry_period() -> None:
    """Asking again waits RETRY_S, so a slow autopilot is not flooded with commands."""
    streams = StreamRequests()
    assert streams.due(0.0)
    assert streams.due(RETRY_S / 2) == []
    assert streams.due(RETRY_S)


def test_a_message_that_stops_is_asked_for_again() -> None:
    """A rebooted autopilot forgets the interval: silence past SILENT_S brings a new request."""
    streams = StreamRequests()
    streams.seen("GLOBAL_POSITION_INT", 0.0)
    assert "GLOBAL_POSITION_INT" not in streams.silent(SILENT_S)
    assert "GLOBAL_POSITION_INT" in streams.silent(SILENT_S + 0.1)
