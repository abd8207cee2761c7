"""MAVLink 2 message signing on pymavlink connections: the key, a per-link policy, counters.

Key formats (``SigningKey.from_file`` / ``from_text`` / ``from_env``):
  * raw: a file of exactly 32 bytes (not text);
  * hex: 64 hex digits (``hex:`` prefix optional; surrounding whitespace ignored);
  * passphrase: any other text, or text after ``passphrase:``; key = SHA-256(UTF-8), as MAVProxy's
    ``signing setup`` derives it, so a MAVProxy user with the same passphrase interoperates.
Environment: ``UAV_REPLAN_SIGNING_KEY`` (hex or passphrase) or ``UAV_REPLAN_SIGNING_KEY_FILE``.
A key file that group or others have any permission on is refused (``InsecureKeyFile``) unless
the caller passes ``allow_insecure=True`` (the CLIs' ``--allow-insecure-key``): a key others can
read lets them command the vehicle, and one they can write lets them replace it.

``apply_signing`` goes on after ``dialect.mavlink_for`` (it replaces ``conn.mav``; the signing
state carries over, the hardened verifier below does not). It differs from pymavlink's own
``setup_signing`` in three ways, each for a reason:
  * the signature is verified before the stream timestamp is recorded: pymavlink records it
    first, so one forged frame with a far-future timestamp locks a (link, sysid, compid) stream
    out for good;
  * the outgoing timestamp follows the wall clock: pymavlink's only moves one tick per frame
    sent, so after a few minutes a freshly started peer sees it as a stale (> 60 s) stream;
  * refusals are counted by reason (bad signature, replay, unsigned) and logged, rate-limited.
Key material is never logged, printed or put in an exception message.
"""

from __future__ import annotations

import hashlib
import hmac
import logging
import os
import re
import stat
import time
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from enum import StrEnum
from pathlib import Path
from typing import Any

from missions.bounded import read_bounded
from missions.mavlink import uav_replan_dialect as mavlink

log = logging.getLogger(__name__)

ENV_KEY = "UAV_REPLAN_SIGNING_KEY"
ENV_KEY_FILE = "UAV_REPLAN_SIGNING_KEY_FILE"
KEY_LEN = 32
MAX_KEY_FILE_BYTES = 4096  # a hex key or a passphrase; a larger file is not a key file
_EPOCH_2015_S = 1420070400  # MAVLink signing timestamps count from 2015-01-01 00:00 UTC
_TICKS_PER_S = 100_000  # in units of 10 us
_NEW_STREAM_WINDOW_TICKS = 60 * _TICKS_PER_S  # pymavlink's (and the spec's) one minute
_HEX64 = re.compile(r"[0-9a-fA-F]{64}")
_LOUD_REFUSALS = 10  # per reason, then one line per _QUIET_EVERY
_QUIET_EVERY = 1000


class InsecureKeyFile(ValueError):
    """A key file that group or others may read or change; the message names file and mode."""

    def __init__(self, path: Path, mode: int) -> None:
        super().__init__(f"signing key file {path} has mode {mode:04o}: group or others may "
                         f"read or change it (chmod 600 it, or pass --allow-insecure-key)")
        self.path = path
        self.mode = mode


def _check_key_file_mode(path: Path, *, allow_insecure: bool) -> None:
    mode = stat.S_IMODE(path.stat().st_mode)
    if not mode & (stat.S_IRWXG | stat.S_IRWXO):
        return
    if not allow_insecure:
        raise InsecureKeyFile(path, mode)
    log.warning("signing key file %s has mode %04o: group or others may read or change it "
                "(accepted: --allow-insecure-key)", path, mode)


class SigningKey:
    """A 32-byte MAVLink signing key; ``repr``/``str`` say where it came from, never what it is."""

    __slots__ = ("_secret", "source")

    def __init__(self, secret: bytes, *, source: str = "bytes") -> None:
        if not isinstance(secret, bytes | bytearray) or len(secret) != KEY_LEN:
            raise ValueError(f"signing key ({source}): must be {KEY_LEN} bytes")
        self._secret = bytes(secret)
        self.source = source

    @property
    def secret(self) -> bytes:
        """The raw key, for pymavlink only."""
        return self._secret

    def __repr__(self) -> str:
        return f"SigningKey(source={self.source!r}, secret=<redacted>)"

    __str__ = __repr__

    def __eq__(self, other: object) -> bool:
        return isinstance(other, SigningKey) and hmac.compare_digest(self._secret, other._secret)

    def __hash__(self) -> int:
        return hash(hashlib.sha256(b"uav-replan key id" + self._secret).digest())

    def __reduce__(self) -> Any:
        raise TypeError("SigningKey is not picklable (it would copy the key around)")

    @classmethod
    def from_passphrase(cls, passphrase: str, *, source: str = "passphrase") -> SigningKey:
        if not passphrase:
            raise ValueError(f"signing key ({source}): empty passphrase")
        if len(passphrase) < 8:
            log.warning("signing key (%s): passphrase shorter than 8 characters", source)
        return cls(hashlib.sha256(passphrase.encode("utf-8")).digest(), source=source)

    @classmethod
    def from_hex(cls, text: str, *, source: str = "hex") -> SigningKey:
        digits = text.strip()
        if not _HEX64.fullmatch(digits):
            raise ValueError(f"signing key ({source}): expected 64 hex digits"
                             f" (got {len(digits)} characters)")
        return cls(bytes.fromhex(digits), source=source)

    @classmethod
    def from_text(cls, text: str, *, source: str = "text") -> SigningKey:
        """``hex:``/``passphrase:`` prefix; else 64 hex digits are hex, other text a passphrase."""
        body = text.rstrip("\r\n")
        if body.startswith("hex:"):
            return cls.from_hex(body[4:], source=source)
        if body.startswith("passphrase:"):
            return cls.from_passphrase(body[len("passphrase:"):], source=source)
        if _HEX64.fullmatch(body.strip()):
            return cls.from_hex(body, source=source)
        return cls.from_passphrase(body, source=source)

    @classmethod
    def from_file(cls, path: str | Path, *, fmt: str = "auto",
                  allow_insecure: bool = False) -> SigningKey:
        """Read a key file; ``fmt`` is auto, raw, hex or passphrase (see the module docstring).
        InsecureKeyFile if group or others have any permission on it, unless ``allow_insecure``
        (then a warning naming the file and its mode)."""
        path = Path(path)
        source = f"file {path}"
        _check_key_file_mode(path, allow_insecure=allow_insecure)  # before a byte is read
        data = read_bounded(path, limit=MAX_KEY_FILE_BYTES)
        if fmt == "raw" or (fmt == "auto" and len(data) == KEY_LEN and not _is_text(data)):
            return cls(data, source=source)
        try:
            text = data.decode("utf-8")
        except UnicodeDecodeError:
            raise ValueError(f"signing key ({source}): neither {KEY_LEN} raw bytes nor UTF-8 text"
                             f" ({len(data)} bytes)") from None
        if fmt == "auto":
            return cls.from_text(text, source=source)
        if fmt == "hex":
            return cls.from_hex(text, source=source)
        if fmt == "passphrase":
            return cls.from_passphrase(text.rstrip("\r\n"), source=source)
        raise ValueError(f"signing key format {fmt!r}: expected auto, raw, hex or passphrase")

    @classmethod
    def from_env(cls, environ: Mapping[str, str] | None = None, *,
                 allow_insecure: bool = False) -> SigningKey | None:
        """The key named by UAV_REPLAN_SIGNING_KEY(_FILE), or None when neither is set."""
        env = os.environ if environ is None else environ
        value, path = env.get(ENV_KEY), env.get(ENV_KEY_FILE)
        if value and path:
            raise ValueError(f"set only one of {ENV_KEY} and {ENV_KEY_FILE}")
        if path:
            return cls.from_file(path, allow_insecure=allow_insecure)
        if value:
            return cls.from_text(value, source=f"env {ENV_KEY}")
        return None


def _is_text(data: bytes) -> bool:
    try:
        return data.decode("utf-8").isprintable()
    except UnicodeDecodeError:
        return False


class SigningMode(StrEnum):
    REQUIRE_SIGNED = "require_signed"
    ACCEPT_UNSIGNED = "accept_unsigned"  # a link marked for MAVSDK, which cannot sign


def message_id(name_or_id: str | int) -> int:
    """A message id from our dialect's name (``"HEARTBEAT"``) or the id itself."""
    if isinstance(name_or_id, int):
        return name_or_id
    value = getattr(mavlink, f"MAVLINK_MSG_ID_{name_or_id.strip().upper()}", None)
    if not isinstance(value, int):
        raise ValueError(f"unknown MAVLink message {name_or_id!r}")
    return value


@dataclass(frozen=True, slots=True, kw_only=True)
class LinkPolicy:
    """What one link accepts. ``unsigned_message_ids`` pass unsigned even on a signed link.

    On an ACCEPT_UNSIGNED link, frames that carry a signature must still verify: no honest
    client sends a wrong or replayed signature, so those are refused there too.
    """

    mode: SigningMode = SigningMode.REQUIRE_SIGNED
    unsigned_message_ids: frozenset[int] = field(default_factory=frozenset)

    def __post_init__(self) -> None:
        object.__setattr__(self, "mode", SigningMode(self.mode))
        ids = frozenset(message_id(m) for m in self.unsigned_message_ids)
        bad = sorted(i for i in ids if not 0 <= i < 1 << 24)
        if bad:
            raise ValueError(f"LinkPolicy.unsigned_message_ids: not message ids: {bad}")
        object.__setattr__(self, "unsigned_message_ids", ids)

    @classmethod
    def require_signed(cls, *, unsigned_messages: Iterable[str | int] = ()) -> LinkPolicy:
        return cls(mode=SigningMode.REQUIRE_SIGNED,
                   unsigned_message_ids=frozenset(message_id(m) for m in unsigned_messages))

    @classmethod
    def accept_unsigned(cls) -> LinkPolicy:
        return cls(mode=SigningMode.ACCEPT_UNSIGNED)

    @classmethod
    def parse(cls, text: str) -> LinkPolicy:
        """Config form: ``accept_unsigned``, ``require_signed`` or ``require_signed:MSG,MSG``
        (message names or ids allowed unsigned, e.g. ``require_signed:HEARTBEAT,RADIO_STATUS``)."""
        mode, _, names = text.partition(":")
        try:
            parsed = SigningMode(mode.strip())
        except ValueError:
            raise ValueError(f"signing policy {text!r}: expected require_signed[:MSG,...]"
                             " or accept_unsigned") from None
        allowed = frozenset(message_id(n) for n in names.split(",") if n.strip())
        return cls(mode=parsed, unsigned_message_ids=allowed)

    def allows_unsigned(self, msg_id: int) -> bool:
        return self.mode is SigningMode.ACCEPT_UNSIGNED or msg_id in self.unsigned_message_ids


@dataclass(frozen=True, slots=True, kw_only=True)
class SigningCounters:
    """Frames seen on one link since signing was applied.

    ``good``: signature verified; ``bad``: wrong signature (other key, corrupted);
    ``replay``: valid signature, timestamp not newer than the stream's last (or a new stream
    more than 60 s old); ``unsigned``: accepted without a valid signature (policy);
    ``rejected``: refused for any of those reasons (so rejected <= bad + replay + unsigned seen).
    """

    good: int
    bad: int
    replay: int
    unsigned: int
    rejected: int


def wall_ticks(now_unix_s: float) -> int:
    """A signing timestamp (10 us since 2015) for a Unix time."""
    return int((max(now_unix_s, _EPOCH_2015_S) - _EPOCH_2015_S) * _TICKS_PER_S)


class _WallClockSigning(mavlink.MAVLinkSigning):
    """pymavlink's signing state whose timestamp never falls behind the wall clock.

    Living on ``mav.signing`` (not on ``mav``), it survives ``mavlink_for`` swapping dialects.
    """

    def __init__(self, *, clock: Callable[[], float]) -> None:
        super().__init__()
        self._clock = clock
        self._ticks = 0
        self.bad_signature = 0
        self.replayed = 0
        self.pending_reason: str | None = None
        self.refusals: dict[str, int] = {}
        self.policy: LinkPolicy | None = None

    @property  # type: ignore[override]
    def timestamp(self) -> int:
        return max(self._ticks, wall_ticks(self._clock()))

    @timestamp.setter
    def timestamp(self, value: int) -> None:
        self._ticks = int(value)


def _mav_of(conn_or_mav: Any) -> Any:
    """The MAVLink object of a mavfile, or the object itself (any dialect's MAVLink)."""
    return conn_or_mav if hasattr(conn_or_mav, "signing") else conn_or_mav.mav


def _verifier(state: _WallClockSigning) -> Callable[[bytearray, int, int], bool]:
    """Signature first, then the per-stream timestamp (see the module docstring)."""

    def check_signature(msgbuf: bytearray, src_system: int, src_component: int) -> bool:
        assert state.secret_key is not None
        link_id = msgbuf[-13]
        stamp = int.from_bytes(msgbuf[-12:-6], "little")
        digest = hashlib.sha256(state.secret_key + bytes(msgbuf[:-6])).digest()[:6]
        if not hmac.compare_digest(digest, bytes(msgbuf[-6:])):
            state.bad_signature += 1
            state.pending_reason = "bad signature"
            return False
        stream = (link_id, src_system, src_component)
        last = state.stream_timestamps.get(stream)
        stale = stamp <= last if last is not None else (
            stamp + _NEW_STREAM_WINDOW_TICKS < state.timestamp)
        if stale:
            state.replayed += 1
            state.pending_reason = "replayed or stale timestamp"
            return False
        state.stream_timestamps[stream] = stamp
        state.timestamp = max(state.timestamp, stamp)
        return True

    return check_signature


def _unsigned_gate(policy: LinkPolicy, link_id: int,
                   state: _WallClockSigning) -> Callable[[Any, int], bool]:
    def allow(_mav: Any, msg_id: int) -> bool:
        reason, state.pending_reason = state.pending_reason, None
        # A frame whose signature failed is refused whatever the policy: no honest peer sends one.
        if reason is None and policy.allows_unsigned(msg_id):
            return True
        reason = reason or "unsigned"
        _log_refusal(state, link_id, reason, msg_id)
        return False

    return allow


def _log_refusal(state: _WallClockSigning, link_id: int, reason: str, msg_id: int) -> None:
    n = state.refusals.get(reason, 0) + 1
    state.refusals[reason] = n
    if n <= _LOUD_REFUSALS or n % _QUIET_EVERY == 0:
        msg_type = mavlink.mavlink_map.get(msg_id)
        name = msg_type.msgname if msg_type is not None else "unknown"
        log.warning("signing link %d: refused %s (id %d): %s [%d so far]",
                    link_id, name, msg_id, reason, n)


def apply_signing(conn_or_mav: Any, key: SigningKey, *, policy: LinkPolicy, link_id: int,
                  sign_outgoing: bool = True,
                  clock: Callable[[], float] = time.time) -> Any:
    """Sign (and check) every frame on a pymavlink connection (or its MAVLink); returns the MAVLink.

    ``link_id`` (0..255) tells this link's outgoing streams apart from our other links that use
    the same key; give each link of a process its own. ``clock`` is Unix time (tests inject it).
    """
    if not isinstance(key, SigningKey):
        raise TypeError("apply_signing: key must be a SigningKey")
    if not 0 <= link_id <= 255:
        raise ValueError(f"apply_signing: link_id must be 0..255 (got {link_id!r})")
    mav = _mav_of(conn_or_mav)
    state = _WallClockSigning(clock=clock)
    state.secret_key = key.secret
    state.sign_outgoing = sign_outgoing
    state.link_id = link_id
    state.timestamp = wall_ticks(clock())
    state.allow_unsigned_callback = _unsigned_gate(policy, link_id, state)
    state.policy = policy
    mav.signing = state
    mav.check_signature = _verifier(state)
    log.info("signing link %d: %s, key from %s, unsigned ids allowed %s", link_id,
             policy.mode.value, key.source, sorted(policy.unsigned_message_ids) or "none")
    return mav


def frame_gate(conn_or_mav: Any) -> Callable[[bytes], bool] | None:
    """A cheap check of one whole frame before pymavlink decodes it, None on an unsigned link.

    False (the frame is refused, counted and logged as the verifier would) for an unsigned frame
    the policy does not allow and for a signature that does not verify; True otherwise, and the
    frame then goes through pymavlink's decode and the full verifier (timestamps) as before. A
    flood of unsigned or wrongly signed frames then costs a header look and one SHA-256 per
    frame, not a decode.
    """
    mav = _mav_of(conn_or_mav)
    state = mav.signing
    if not isinstance(state, _WallClockSigning) or state.secret_key is None:
        return None
    policy, key = state.policy, bytes(state.secret_key)
    assert policy is not None

    def accept(frame: bytes) -> bool:
        v2 = frame[0] == 0xFD
        msg_id = int.from_bytes(frame[7:10], "little") if v2 else frame[5]
        if not (v2 and frame[2] & mavlink.MAVLINK_IFLAG_SIGNED):
            if policy.allows_unsigned(msg_id):
                return True
            reason = "unsigned"
        else:
            digest = hashlib.sha256(key + frame[:-6]).digest()[:6]
            if hmac.compare_digest(digest, frame[-6:]):
                return True
            state.bad_signature += 1
            state.badsig_count += 1
            reason = "bad signature"
        state.reject_count += 1
        _log_refusal(state, state.link_id, reason, msg_id)
        return False

    return accept


def disable_signing(conn_or_mav: Any) -> None:
    """Back to pymavlink's unsigned defaults (and its own verifier)."""
    mav = _mav_of(conn_or_mav)
    mav.signing = mavlink.MAVLinkSigning()
    mav.__dict__.pop("check_signature", None)


def signing_counters(conn_or_mav: Any) -> SigningCounters:
    """Counters of the link's signing state (all zero when signing was never applied)."""
    state = _mav_of(conn_or_mav).signing
    return SigningCounters(
        good=state.goodsig_count,
        bad=getattr(state, "bad_signature", state.badsig_count),
        replay=getattr(state, "replayed", 0),
        unsigned=state.unsigned_count,
        rejected=state.reject_count,
    )


def is_guarded(conn_or_mav: Any) -> bool:
    """True when the hardened verifier is in place (False after a later ``mavlink_for``)."""
    mav = _mav_of(conn_or_mav)
    return "check_signature" in mav.__dict__ and isinstance(mav.signing, _WallClockSigning)


# --- what the GCS daemon, the onboard agent and the simulator call ---------------------------
def load_signing_key(path: str | Path | None = None, *,
                     environ: Mapping[str, str] | None = None,
                     allow_insecure: bool = False) -> SigningKey | None:
    """The configured key: ``path`` (a flag or config entry) if given, else the environment.

    None means no key is configured: the caller runs unsigned (``secure_link`` warns per link).
    ``allow_insecure`` accepts a key file group or others may read (see ``InsecureKeyFile``).
    """
    if path is not None and str(path):
        return SigningKey.from_file(path, allow_insecure=allow_insecure)
    return SigningKey.from_env(environ, allow_insecure=allow_insecure)


def secure_link(conn_or_mav: Any, key: SigningKey | None, *,
                policy: LinkPolicy | str = SigningMode.REQUIRE_SIGNED, link_id: int,
                sign_outgoing: bool = True, label: str | None = None) -> bool:
    """``apply_signing`` when a key is configured; True if it was. Call after ``mavlink_for``,
    with or without a key: without one it logs the WARNING that this link runs unsigned.

    ``policy`` may be the config form (``"accept_unsigned"``, ``"require_signed:HEARTBEAT"``);
    ``label`` (the link's URL or name) goes into that warning.
    """
    if key is None:
        where = f"link {link_id}" + (f" ({label})" if label else "")
        log.warning("%s: no signing key configured, running unsigned: anyone who can reach it "
                    "is trusted (--signing-key-file or %s)", where, ENV_KEY)
        return False
    if isinstance(policy, str):
        policy = LinkPolicy.parse(policy)
    apply_signing(conn_or_mav, key, policy=policy, link_id=link_id, sign_outgoing=sign_outgoing)
    return True
