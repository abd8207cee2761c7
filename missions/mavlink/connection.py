"""One pymavlink connection by URL, bound to our dialect, read by the event loop.

The part the GCS link (``gcs/link/connection.py``) and the onboard link
(``onboard/link/connection.py``) share: the URL check, the pymavlink open with our dialect and
optional signing, and the read loop (``add_reader`` on the UDP socket or the serial device, short
polls for TCP, whose socket pymavlink swaps when it reconnects). Each side wraps it with its own
message sink and send policy.

URLs: ``udpin:HOST:PORT`` listens and answers its peers (``missions/mavlink/peers.py``: senders of a
correctly signed frame on a signed link, of a frame from a configured identity on an unsigned one,
or configured addresses; each forgotten after 10 s of silence), never whoever merely wrote to it, so
it cannot send before the first such frame; ``udpout:``/``tcp:`` connect out; ``DEVICE,BAUD``
(``/dev/ttyACM0,921600``) or a bare ``DEVICE`` (57600 baud) is a serial port, how a companion
computer reaches its autopilot. A listening port that another process holds is ``PortInUseError``,
never a silent share.

Received bytes go through ``missions/mavlink/framing.py`` before pymavlink decodes them: every
UDP datagram is parsed on its own (a cut frame at its end is dropped, never joined to the next
datagram), a stream keeps only a cut frame at its end, and garbage costs a memchr, not a Python
loop per byte, so a flood of junk cannot keep good frames waiting.

MAVLINK20 is set before pymavlink is imported: mission_type and our dialect need MAVLink 2.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
import os
import re
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

os.environ.setdefault("MAVLINK20", "1")

from pymavlink import mavutil  # noqa: E402

from missions.mavlink import uav_replan_dialect as dialect  # noqa: E402
from missions.mavlink.dialect import mavlink_for  # noqa: E402
from missions.mavlink.framing import crc_extras, split_frames  # noqa: E402
from missions.mavlink.peers import Address, PeerPolicy, PeerTable  # noqa: E402
from missions.mavlink.ports import (  # noqa: E402
    claim, is_addr_in_use, listen_address, make_exclusive,
)
from missions.mavlink.signing import SigningKey, frame_gate, secure_link  # noqa: E402

log = logging.getLogger(__name__)

SCHEMES = ("udpin:", "udpout:", "udp:", "tcp:", "tcpin:")
SERIAL_EXAMPLE = "/dev/ttyACM0,921600"
SERIAL_DEFAULT_BAUD = 57600  # the SiK radios' and most autopilots' TELEM default
POLL_S = 0.005  # transports without a descriptor to watch (tcp reconnects)
# Per wakeup, so other tasks run even under a flood; the byte bound is about one default kernel
# receive buffer, so a wakeup still reaches the newest datagram the kernel kept.
MAX_READS_PER_WAKEUP = 64
MAX_BYTES_PER_WAKEUP = 256 * 1024
STREAM_READ_BYTES = 4096
UDP_READ_BYTES = 65535
SERIAL_REOPEN_S = 1.0  # a USB autopilot re-enumerates within seconds of a reboot

MessageSink = Callable[[Any], None]


@dataclass(frozen=True, slots=True)
class SerialPort:
    device: str
    baud: int


def _is_serial(url: str) -> bool:
    return url.startswith("/")


def serial_port(url: str) -> SerialPort | None:
    """The device and baud rate of a serial URL, None for a network one; ValueError naming the
    value if it is malformed. ``DEVICE,BAUD`` or a bare ``DEVICE`` (SERIAL_DEFAULT_BAUD)."""
    if not _is_serial(url):
        return None
    device, comma, baud = url.partition(",")
    if len(device) < 2:
        raise ValueError(f"connect URL {url!r}: a serial link names its device "
                         f"({SERIAL_EXAMPLE})")
    if not comma:
        colon = re.fullmatch(r"(.+):([0-9]+)", device)
        if colon is not None:
            raise ValueError(f"connect URL {url!r}: a serial baud rate follows a comma "
                             f"({colon[1]},{colon[2]})")
        return SerialPort(device, SERIAL_DEFAULT_BAUD)
    if re.fullmatch(r"[0-9]+", baud) is None or int(baud) == 0:
        raise ValueError(f"connect URL {url!r}: baud rate {baud!r} must be a positive whole "
                         f"number ({SERIAL_EXAMPLE})")
    return SerialPort(device, int(baud))


def check_url(url: str) -> str:
    """The URL if it names a transport we support; ValueError naming the value otherwise."""
    if _is_serial(url):
        serial_port(url)
        return url
    if not url.startswith(SCHEMES) or url.count(":") != 2:
        raise ValueError(f"connect URL {url!r}: expected one of {', '.join(SCHEMES)}HOST:PORT "
                         f"or a serial DEVICE[,BAUD] ({SERIAL_EXAMPLE})")
    port = url.rsplit(":", 1)[1]
    if not port.isdigit() or not 0 < int(port) < 65536:
        raise ValueError(f"connect URL {url!r}: port must be 1..65535")
    return url


def split_urls(text: str) -> tuple[str, ...]:
    """Comma-separated URLs (an environment variable); a serial URL keeps its own ``,BAUD`` (what
    follows a device and is no URL itself is its baud rate, checked by ``check_url``)."""
    urls: list[str] = []
    for piece in (p.strip() for p in text.split(",")):
        if not piece:
            continue
        looks_like_url = piece.startswith(SCHEMES) or _is_serial(piece)
        if urls and not looks_like_url and _is_serial(urls[-1]) and "," not in urls[-1]:
            urls[-1] = f"{urls[-1]},{piece}"
        else:
            urls.append(piece)
    return tuple(urls)


def open_mavlink(url: str, *, source_system: int, source_component: int,
                 autoreconnect: bool = False) -> Any:
    """The pymavlink connection a URL names (checked first). ``autoreconnect`` is pymavlink's,
    for ``tcp:``; a lost serial device is reopened by ``MavConnection.run``.

    A listening URL (``udpin:``, ``udp:``, ``tcpin:``) whose port another process holds raises
    ``PortInUseError`` (missions/mavlink/ports.py), and a UDP port we bind is ours alone."""
    port = serial_port(check_url(url))
    if port is not None:
        # Not mavlink_connection: it takes a device path with a ':' in it
        # (/dev/serial/by-path/...) for a UDP address, and a ",BAUD" suffix as a string.
        return mavutil.mavserial(port.device, baud=port.baud, source_system=source_system,
                                 source_component=source_component)
    listen = listen_address(url)
    if listen is not None:
        claim(listen)
    try:
        conn = mavutil.mavlink_connection(url, source_system=source_system,
                                          source_component=source_component,
                                          autoreconnect=autoreconnect)
    except OSError as exc:
        if listen is not None and is_addr_in_use(exc):
            raise listen.in_use() from None
        raise
    if listen is not None and listen.transport == "UDP":
        make_exclusive(conn.port)  # pymavlink set SO_REUSEADDR; nobody may bind beside us
    return conn


class MavConnection:
    """``send`` from the loop; ``run`` hands every decoded message to ``on_message``.

    Frames the parser or the signing policy refused are dropped before the sink and not counted
    in ``received``. ``send`` lets OSError through; a wrapper decides what it means. On a
    listening UDP link ``peers`` (a ``PeerTable`` built from ``peer_policy``) decides who is
    answered; ``peer_clock`` is its monotonic clock (tests inject one).
    """

    def __init__(self, url: str, *, on_message: MessageSink, source_system: int,
                 source_component: int, signing_key: SigningKey | None = None,
                 link_id: int = 1, signing_policy: str = "require_signed",
                 peer_policy: PeerPolicy | None = None,
                 peer_clock: Callable[[], float] | None = None) -> None:
        self.url = check_url(url)
        self._on_message = on_message
        self.conn: Any = open_mavlink(url, source_system=source_system,
                                      source_component=source_component,
                                      autoreconnect=url.startswith("tcp:"))
        self.mav = mavlink_for(self.conn, source_system=source_system,
                               source_component=source_component)
        # After mavlink_for (it replaces conn.mav); refused frames arrive as BAD_DATA. Called
        # without a key too: that is where the warning that the link runs unsigned comes from.
        self.signed = secure_link(self.conn, signing_key, policy=signing_policy,
                                  link_id=link_id, label=self.url)
        # Unsigned and wrongly signed frames refused before the decode (a flood of them is cheap).
        self._gate = frame_gate(self.conn)
        self.received = 0
        self.sent = 0
        self._datagrams = isinstance(self.conn, mavutil.mavudp)
        self._serial = isinstance(self.conn, mavutil.mavserial)
        self._crc_extras = crc_extras(dialect)
        self._stream_rest = b""  # a stream's frame cut at the end of the last read
        self._device_lost = False
        self.peers: PeerTable | None = None
        if self._datagrams and getattr(self.conn, "udp_server", False):
            kwargs = {} if peer_clock is None else {"clock": peer_clock}
            self.peers = PeerTable(peer_policy or PeerPolicy(), signed=self.signed,
                                   label=self.url, **kwargs)
            # pymavlink's udpin writes to every address that ever sent a datagram; ours writes
            # to the peer table's targets (mav.file is this connection, so mav.send comes here).
            self.conn.write = self._write_to_peers

    @property
    def local_port(self) -> int | None:
        """The bound UDP port (tests bind port 0 and ask which one they got)."""
        port = getattr(self.conn, "port", None)
        try:
            return int(port.getsockname()[1]) if port is not None else None
        except (OSError, AttributeError):
            return None

    def send(self, msg: Any) -> None:
        self.mav.send(msg)
        self.sent += 1

    def _write_to_peers(self, buf: bytes) -> None:
        assert self.peers is not None
        for address in self.peers.targets():
            # As pymavlink's write: a peer that went away (ICMP unreachable) is not our error.
            with contextlib.suppress(OSError):
                self.conn.port.sendto(buf, address)

    def _receive(self) -> tuple[bytes, Address | None]:
        """One read: a datagram and its sender, or a stream's bytes; empty when none wait."""
        if self.peers is not None:
            try:
                data, address = self.conn.port.recvfrom(UDP_READ_BYTES)
            except (BlockingIOError, ConnectionRefusedError, InterruptedError):
                return b"", None
            return bytes(data), (str(address[0]), int(address[1]))
        data = self.conn.recv() if self._datagrams else self.conn.recv(STREAM_READ_BYTES)
        return bytes(data or b""), None

    def drain(self) -> int:
        """Read what is waiting (bounded per call) and hand on every good message in it; how
        many were handed on."""
        handed = read = 0
        for _ in range(MAX_READS_PER_WAKEUP):
            try:
                data, address = self._receive()
            except (OSError, ConnectionError) as exc:
                log.warning("event=receive_failed link=%s error=%s", self.url, exc)
                self._device_lost = self._serial
                break
            if not data:
                break
            read += len(data)
            handed += self._hand_on(data, address)
            if read >= MAX_BYTES_PER_WAKEUP:
                break
        return handed

    def _hand_on(self, data: bytes, address: Address | None = None) -> int:
        if self._datagrams:
            frames = split_frames(data, self._crc_extras, stream=False).frames
        else:
            split = split_frames(self._stream_rest + data, self._crc_extras, stream=True)
            frames, self._stream_rest = split.frames, split.rest
        handed = 0
        for frame in frames:
            if self._gate is not None and not self._gate(frame):
                continue
            for msg in self._decoded(frame):
                if self.peers is not None and address is not None:
                    self.peers.heard(address, msg)
                self.conn.post_message(msg)  # pymavlink's per-system bookkeeping, as recv_msg does
                self.received += 1
                handed += 1
                self._on_message(msg)
        return handed

    def _decoded(self, frame: bytes) -> list[Any]:
        """pymavlink's decode of one whole frame: the CRC again, then the signing policy."""
        mav = self.conn.mav
        # Nothing an earlier read left in pymavlink's parser may join this frame.
        mav.buf, mav.buf_index, mav.have_prefix_error = bytearray(), 0, False
        mav.expected_length = dialect.HEADER_LEN_V1 + 2
        try:
            msgs = mav.parse_buffer(frame) or []
        except dialect.MAVError:  # without robust parsing a refusal raises
            return []
        return [m for m in msgs if m.get_type() != "BAD_DATA"]

    def _watched_fd(self) -> int | None:
        """The descriptor to wait on, None where only polling works."""
        if self._datagrams:
            return int(self.conn.port.fileno())
        if self._serial and self.conn.fd is not None:
            return int(self.conn.fd)
        return None

    async def run(self) -> None:
        """Read until cancelled: on readiness for UDP and serial, by short polls for TCP. A
        serial device that fails (unplugged, autopilot rebooting) is reopened, not spun on."""
        while True:
            fd = self._watched_fd()
            if fd is None:
                await self._poll_until_lost()
            else:
                await self._read_when_ready_until_lost(fd)
            await self._reopen_device()

    async def _poll_until_lost(self) -> None:
        while not self._device_lost:
            self.drain()
            await asyncio.sleep(POLL_S)

    async def _read_when_ready_until_lost(self, fd: int) -> None:
        loop = asyncio.get_running_loop()
        lost = asyncio.Event()

        def readable() -> None:
            self.drain()
            if self._device_lost:
                lost.set()

        loop.add_reader(fd, readable)
        try:
            await lost.wait()
        finally:
            loop.remove_reader(fd)

    async def _reopen_device(self) -> None:
        while True:
            await asyncio.sleep(SERIAL_REOPEN_S)
            if self.conn.reset():  # pymavlink's reopen, at the same baud rate
                log.info("event=link_reopened link=%s", self.url)
                self._device_lost = False
                self._stream_rest = b""
                return

    def close(self) -> None:
        # A TCP link whose peer went away and whose reconnect failed has no socket left:
        # pymavlink's close then raises AttributeError on its None port.
        with contextlib.suppress(AttributeError, OSError):
            self.conn.close()
