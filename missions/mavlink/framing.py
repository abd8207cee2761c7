"""Find the MAVLink frames in received bytes before pymavlink decodes them.

pymavlink's parser steps over garbage one byte at a time in Python (a 60 KB junk datagram costs
it some 20 times what the scan here does), skips a whole claimed frame when a stray magic byte's
CRC fails (a good frame inside it is lost), and returns frames of unknown message ids without
checking any CRC or signature. Here ``bytes.find`` locates the magic bytes, the header and the CRC
(with the message's CRC extra) are checked per candidate, and a failed candidate resyncs on the
next magic byte. Only the frames that pass go to pymavlink, one at a time, which decodes them and
verifies their signatures.

A datagram is complete in itself: a frame cut at its end is dropped. A stream (TCP, serial) keeps
a cut frame at the end as ``rest`` to prepend to the next read; it is shorter than one frame. A
stray magic byte whose claimed frame runs past the end does not hold back the good frames after
it: one found inside its span shows it was junk (a frame tunnelled whole inside another frame's
payload would be taken for one; none of the messages our links carry tunnel frames).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import ModuleType

from missions.mavlink import uav_replan_dialect as dialect

MAGIC_V1, MAGIC_V2 = 0xFE, 0xFD
HEADER_V1, HEADER_V2 = dialect.HEADER_LEN_V1, dialect.HEADER_LEN_V2
CRC_LEN = 2
SIGNATURE_LEN = dialect.MAVLINK_SIGNATURE_BLOCK_LEN
SIGNED = dialect.MAVLINK_IFLAG_SIGNED
MAX_FRAME_LEN = HEADER_V2 + 255 + CRC_LEN + SIGNATURE_LEN

_INCOMPLETE = -1  # the bytes end inside this candidate's header or body
_NOT_A_FRAME = 0  # the header already rules it out


@dataclass(frozen=True, slots=True)
class Split:
    frames: list[bytes]
    rest: bytes  # a stream's cut frame at the end (empty for a datagram)


def crc_extras(module: ModuleType = dialect) -> dict[int, int]:
    """Message id -> CRC extra for a pymavlink dialect module (ours by default)."""
    return {msg_id: cls.crc_extra for msg_id, cls in module.mavlink_map.items()}


def _candidate_length(data: bytes, at: int, extras: Mapping[int, int]) -> int:
    """The length of the frame a magic byte at ``at`` announces, _INCOMPLETE or _NOT_A_FRAME."""
    available = len(data) - at
    if data[at] == MAGIC_V2:
        if available < 3:
            return _INCOMPLETE
        incompat = data[at + 2]
        if incompat & ~SIGNED:
            return _NOT_A_FRAME
        if available >= HEADER_V2 and int.from_bytes(data[at + 7:at + 10], "little") not in extras:
            return _NOT_A_FRAME
        signature = SIGNATURE_LEN if incompat & SIGNED else 0
        length = HEADER_V2 + data[at + 1] + CRC_LEN + signature
    else:
        if available < 2:
            return _INCOMPLETE
        if available >= HEADER_V1 and data[at + 5] not in extras:
            return _NOT_A_FRAME
        length = HEADER_V1 + data[at + 1] + CRC_LEN
    return length if length <= available else _INCOMPLETE


def _crc(data: bytes) -> int:
    if dialect.mcrf4xx is not None:
        return int(dialect.mcrf4xx(data, 0xFFFF))
    return int(dialect.x25crc(data).crc)


def _crc_matches(frame: bytes, extras: Mapping[int, int]) -> bool:
    v2 = frame[0] == MAGIC_V2
    header = HEADER_V2 if v2 else HEADER_V1
    msg_id = int.from_bytes(frame[7:10], "little") if v2 else frame[5]
    end = header + frame[1]
    expected = _crc(frame[1:end] + bytes((extras[msg_id],)))
    return expected == int.from_bytes(frame[end:end + CRC_LEN], "little")


def split_frames(data: bytes, extras: Mapping[int, int], *, stream: bool) -> Split:
    """Every frame in ``data`` whose header and CRC check out, in order, and a stream's rest."""
    frames: list[bytes] = []
    cut_at = -1  # a stream's earliest candidate that runs past the end, while no frame follows it
    # bytes.find is a memchr: garbage between magic bytes costs next to nothing.
    next_v1, next_v2 = data.find(b"\xfe"), data.find(b"\xfd")
    start = 0
    while True:
        if 0 <= next_v1 < start:
            next_v1 = data.find(b"\xfe", start)
        if 0 <= next_v2 < start:
            next_v2 = data.find(b"\xfd", start)
        if next_v1 < 0 and next_v2 < 0:
            return Split(frames, data[cut_at:] if cut_at >= 0 else b"")
        at = next_v2 if next_v1 < 0 or 0 <= next_v2 < next_v1 else next_v1
        length = _candidate_length(data, at, extras)
        if length > 0 and _crc_matches(data[at:at + length], extras):
            frames.append(data[at:at + length])
            # A good frame inside the span a cut candidate claims: that candidate was junk.
            cut_at = -1
            start = at + length
        else:
            if length == _INCOMPLETE and stream and cut_at < 0:
                cut_at = at
            # Junk, or a frame cut at the end: the next magic byte may start a real one.
            start = at + 1
