"""missions/mavlink/framing.py: finding whole, CRC-checked frames in datagrams and streams."""

from __future__ import annotations

import random

import pytest

from missions.mavlink import uav_replan_dialect as mavlink
from missions.mavlink.framing import MAX_FRAME_LEN, crc_extras, split_frames
from missions.mavlink.signing import SigningKey, secure_link

EXTRAS = crc_extras()


def _sender() -> mavlink.MAVLink:
    return mavlink.MAVLink(None, srcSystem=1, srcComponent=1)


def _status(mav: mavlink.MAVLink, request_id: int) -> bytes:
    return bytes(mavlink.MAVLink_replan_status_message(
        255, 190, request_id, 1, 0, 0, 0.0, 0).pack(mav))


def _heartbeat(mav: mavlink.MAVLink, *, v1: bool = False) -> bytes:
    return bytes(mav.heartbeat_encode(2, 12, 0, 0, 4).pack(mav, force_mavlink1=v1))


def test_every_frame_of_a_datagram_comes_out_in_order() -> None:
    mav = _sender()
    frames = [_heartbeat(mav), _status(mav, 1), _heartbeat(mav, v1=True), _status(mav, 2)]
    assert split_frames(b"".join(frames), EXTRAS, stream=False).frames == frames


def test_a_signed_frame_keeps_its_signature_block() -> None:
    mav = _sender()
    secure_link(mav, SigningKey.from_passphrase("framing", source="test"),
                policy="require_signed", link_id=3)
    frame = _status(mav, 5)
    assert split_frames(frame + _heartbeat(mav), EXTRAS, stream=False).frames[0] == frame


def test_junk_around_and_between_frames_is_skipped() -> None:
    mav = _sender()
    good = [_status(mav, k) for k in range(3)]
    junk = b"\xfd\xff\x00" + b"\xfe\x09" + bytes(range(256))
    data = junk + good[0] + junk + good[1] + good[2] + junk
    assert split_frames(data, EXTRAS, stream=False).frames == good


def test_a_frame_with_a_bad_crc_or_an_unknown_message_id_is_dropped() -> None:
    mav = _sender()
    bad_crc = bytearray(_status(mav, 1))
    bad_crc[-1] ^= 0x55
    unknown = bytearray(_heartbeat(mav))
    unknown[7:10] = (0xFFFFFF).to_bytes(3, "little")
    good = _status(mav, 2)
    assert split_frames(bytes(bad_crc) + bytes(unknown) + good, EXTRAS,
                        stream=False).frames == [good]


def test_a_datagram_drops_a_frame_cut_at_its_end() -> None:
    mav = _sender()
    whole, cut = _heartbeat(mav), _status(mav, 1)
    split = split_frames(whole + cut[:-3], EXTRAS, stream=False)
    assert (split.frames, split.rest) == ([whole], b"")


def test_a_stream_keeps_a_frame_cut_at_its_end_for_the_next_read() -> None:
    mav = _sender()
    whole, cut = _heartbeat(mav), _status(mav, 1)
    first = split_frames(whole + cut[:7], EXTRAS, stream=True)
    assert (first.frames, first.rest) == ([whole], cut[:7])
    second = split_frames(first.rest + cut[7:], EXTRAS, stream=True)
    assert (second.frames, second.rest) == ([cut], b"")


def test_a_junk_candidate_running_past_a_streams_end_does_not_hold_back_the_frames_in_it() -> None:
    """A stray v1 header claiming 255 bytes, then a good frame and nothing more yet."""
    mav = _sender()
    good = _status(mav, 9)
    split = split_frames(b"\xfe\xff\x00\x01\x01\x00" + good, EXTRAS, stream=True)
    assert (split.frames, split.rest) == ([good], b"")


@pytest.mark.parametrize("seed", range(5))
def test_a_stream_read_in_any_pieces_yields_every_frame(seed: int) -> None:
    rng = random.Random(seed)
    mav = _sender()
    good = [_status(mav, k) if k % 2 else _heartbeat(mav) for k in range(40)]
    wire = b"".join(rng.randbytes(rng.randrange(0, 300)) + frame for frame in good)
    found: list[bytes] = []
    rest = b""
    at = 0
    while at < len(wire):
        size = rng.randrange(1, 200)
        split = split_frames(rest + wire[at:at + size], EXTRAS, stream=True)
        found += split.frames
        rest = split.rest
        assert len(rest) < MAX_FRAME_LEN
        at += size
    assert found == good
