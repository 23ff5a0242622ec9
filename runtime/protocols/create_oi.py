"""The iRobot Create 1 Open Interface (OI v2, 2006 manual): opcodes, sensor packets, stream framing.

This module is the single source of truth for the bytes on the Create's serial line (57600 8N1).
Both the emulator (:mod:`runtime.sim.create_emulator`) and the robot-side driver use it, so a
mistake here would show up on both sides at once -- the conformance tests therefore check it
against byte strings written out by hand from the manual, not against itself.

Contents
--------
* :class:`Opcode` and :data:`ARG_BYTES` -- the command bytes and how many data bytes follow.
* :class:`Mode` -- the OI modes reported by packet 35.
* :data:`PACKETS` -- every single sensor packet 7..42 (size, signedness, name, unit).
* :data:`GROUPS` -- the group packets 0..6 and the single packets they concatenate
  (group 6 = packets 7..42 = 52 bytes).
* :func:`encode_packet` / :func:`decode_packet` / :func:`decode_sensors` -- sensor data bytes
  <-> Python ints (all multi-byte values are big-endian, "high byte first").
* Command builders (:func:`drive`, :func:`drive_direct`, :func:`sensors`, :func:`stream`, ...).
* Stream framing (:func:`stream_frame`, :class:`StreamParser`, :func:`stream_checksum`,
  :func:`verify_stream_frame`).

Stream checksum -- a known slip in the manual
-------------------------------------------
A stream frame is ``[19][n][id1][data1...][id2][data2...]...[checksum]`` where ``n`` counts the
bytes between ``n`` and the checksum.  The manual's *text* says the checksum is the complement of
"all of the bytes between the header and the checksum", which would exclude the header byte 19;
its own *example* (``19 5 29 2 25 13 0 163``) only sums to 0 mod 256 when the header 19 is
included.  Create-1-era drivers (and the real robot) include the header.

Choice: the emulator sends checksums that INCLUDE the header (:data:`CHECKSUM_INCLUDES_HEADER`),
matching the example and the hardware.  :func:`verify_stream_frame` accepts either convention
by default (``include_header=None``) so a driver written against the text still works, and can be
pinned to one convention for strict tests.

Distance and angle (packets 19 and 20)
--------------------------------------
Both are "since the last time it was requested", truncated toward zero and saturated to
``[-32768, 32767]``.  Angle is in degrees, counter-clockwise positive, from the wheel encoders:
``(right_mm - left_mm) * 180 / (pi * 258)`` (258 mm wheel base).  Slip in the manual: its
"(360 * difference) / (258 * pi)" carries over the Roomba SCI's "difference" (which was half the
wheel-distance difference); taken literally it doubles the angle, so we use the geometry.  See
:mod:`runtime.sim.create_emulator` for how the emulator models the Create 1's poor angle reports.
"""

from __future__ import annotations

import struct
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass
from enum import IntEnum

BAUD = 57600
WHEEL_BASE_MM = 258.0  # the OI manual's figure for the angle computation
# The same in metres: the one wheel base of the robot model (the simulator's nominal body,
# the executor's turn rate, the Create's angle report all use it).
WHEEL_BASE_M = WHEEL_BASE_MM / 1000.0
MAX_VELOCITY_MM_S = 500
MAX_RADIUS_MM = 2000
STREAM_PERIOD_S = 0.015  # the Create streams every 15 ms
STREAM_HEADER = 19
CHECKSUM_INCLUDES_HEADER = True  # see the module docstring
MAX_SCRIPT_BYTES = 100

# Special radii of Drive (137).  32768 is 0x8000 (-32768 as a signed 16-bit number); some
# clients send 32767 (0x7FFF) for "straight" instead, and the Create accepts both.
RADIUS_STRAIGHT = 0x8000
RADIUS_STRAIGHT_ALT = 0x7FFF
RADIUS_TURN_CW = -1
RADIUS_TURN_CCW = 1


class Opcode(IntEnum):
    START = 128
    BAUD = 129
    CONTROL = 130  # legacy alias of Safe on the Create
    SAFE = 131
    FULL = 132
    SPOT = 134
    COVER = 135
    DEMO = 136
    DRIVE = 137
    LOW_SIDE_DRIVERS = 138
    LEDS = 139
    SONG = 140
    PLAY = 141
    SENSORS = 142
    COVER_AND_DOCK = 143
    PWM_LOW_SIDE_DRIVERS = 144
    DRIVE_DIRECT = 145
    DIGITAL_OUTPUTS = 147
    STREAM = 148
    QUERY_LIST = 149
    PAUSE_RESUME_STREAM = 150
    SEND_IR = 151
    SCRIPT = 152
    PLAY_SCRIPT = 153
    SHOW_SCRIPT = 154
    WAIT_TIME = 155
    WAIT_DISTANCE = 156
    WAIT_ANGLE = 157
    WAIT_EVENT = 158


# Fixed number of data bytes after each opcode.  Variable-length commands are marked None and
# handled by :func:`command_length`.
ARG_BYTES: dict[int, int | None] = {
    Opcode.START: 0,
    Opcode.BAUD: 1,
    Opcode.CONTROL: 0,
    Opcode.SAFE: 0,
    Opcode.FULL: 0,
    Opcode.SPOT: 0,
    Opcode.COVER: 0,
    Opcode.DEMO: 1,
    Opcode.DRIVE: 4,
    Opcode.LOW_SIDE_DRIVERS: 1,
    Opcode.LEDS: 3,
    Opcode.SONG: None,  # song number, length N, then N (note, duration) pairs
    Opcode.PLAY: 1,
    Opcode.SENSORS: 1,
    Opcode.COVER_AND_DOCK: 0,
    Opcode.PWM_LOW_SIDE_DRIVERS: 3,
    Opcode.DRIVE_DIRECT: 4,
    Opcode.DIGITAL_OUTPUTS: 1,
    Opcode.STREAM: None,  # N, then N packet ids
    Opcode.QUERY_LIST: None,  # N, then N packet ids
    Opcode.PAUSE_RESUME_STREAM: 1,
    Opcode.SEND_IR: 1,
    Opcode.SCRIPT: None,  # N, then N script bytes
    Opcode.PLAY_SCRIPT: 0,
    Opcode.SHOW_SCRIPT: 0,
    Opcode.WAIT_TIME: 1,
    Opcode.WAIT_DISTANCE: 2,
    Opcode.WAIT_ANGLE: 2,
    Opcode.WAIT_EVENT: 1,
}


def command_length(buf: bytes | bytearray, start: int = 0) -> int | None:
    """Total length (opcode included) of the command at ``buf[start]``.

    Returns None if more bytes are needed to know, and -1 if ``buf[start]`` is not an opcode
    (the Create ignores such bytes).
    """
    op = buf[start]
    if op not in ARG_BYTES:
        return -1
    fixed = ARG_BYTES[op]
    if fixed is not None:
        return 1 + fixed
    if op == Opcode.SONG:
        if len(buf) - start < 3:
            return None
        return 3 + 2 * buf[start + 2]
    if len(buf) - start < 2:
        return None
    return 2 + buf[start + 1]


class Mode(IntEnum):
    """OI mode, as packet 35 reports it."""

    OFF = 0
    PASSIVE = 1
    SAFE = 2
    FULL = 3


class ChargingState(IntEnum):
    NOT_CHARGING = 0
    RECONDITIONING = 1
    FULL_CHARGING = 2
    TRICKLE_CHARGING = 3
    WAITING = 4
    FAULT = 5


# Packet 7 bits.
BUMP_RIGHT = 0x01
BUMP_LEFT = 0x02
WHEELDROP_RIGHT = 0x04
WHEELDROP_LEFT = 0x08
WHEELDROP_CASTER = 0x10
WHEELDROP_ANY = WHEELDROP_RIGHT | WHEELDROP_LEFT | WHEELDROP_CASTER

# LED bits of opcode 139.
LED_PLAY = 0x02
LED_ADVANCE = 0x08


class Event(IntEnum):
    """Event numbers of Wait Event (158); a negative number waits for the inverse."""

    WHEEL_DROP = 1
    FRONT_WHEEL_DROP = 2
    LEFT_WHEEL_DROP = 3
    RIGHT_WHEEL_DROP = 4
    BUMP = 5
    LEFT_BUMP = 6
    RIGHT_BUMP = 7
    VIRTUAL_WALL = 8
    WALL = 9
    CLIFF = 10
    LEFT_CLIFF = 11
    FRONT_LEFT_CLIFF = 12
    FRONT_RIGHT_CLIFF = 13
    RIGHT_CLIFF = 14
    HOME_BASE = 15
    ADVANCE_BUTTON = 16
    PLAY_BUTTON = 17
    DIGITAL_INPUT_0 = 18
    DIGITAL_INPUT_1 = 19
    DIGITAL_INPUT_2 = 20
    DIGITAL_INPUT_3 = 21
    OI_MODE_PASSIVE = 22


@dataclass(frozen=True)
class PacketSpec:
    id: int
    name: str
    size: int  # bytes: 1 or 2
    signed: bool
    unit: str = ""

    @property
    def fmt(self) -> str:
        return {(1, False): ">B", (1, True): ">b", (2, False): ">H", (2, True): ">h"}[
            (self.size, self.signed)
        ]

    @property
    def limits(self) -> tuple[int, int]:
        bits = 8 * self.size
        if self.signed:
            return -(1 << (bits - 1)), (1 << (bits - 1)) - 1
        return 0, (1 << bits) - 1


_P = PacketSpec
PACKETS: dict[int, PacketSpec] = {
    p.id: p
    for p in (
        _P(7, "bumps_wheeldrops", 1, False, "bits"),
        _P(8, "wall", 1, False),
        _P(9, "cliff_left", 1, False),
        _P(10, "cliff_front_left", 1, False),
        _P(11, "cliff_front_right", 1, False),
        _P(12, "cliff_right", 1, False),
        _P(13, "virtual_wall", 1, False),
        _P(14, "overcurrents", 1, False, "bits"),
        _P(15, "unused_15", 1, False),
        _P(16, "unused_16", 1, False),
        _P(17, "ir_byte", 1, False),
        _P(18, "buttons", 1, False, "bits"),
        _P(19, "distance", 2, True, "mm"),
        _P(20, "angle", 2, True, "deg"),
        _P(21, "charging_state", 1, False),
        _P(22, "voltage", 2, False, "mV"),
        _P(23, "current", 2, True, "mA"),
        _P(24, "battery_temperature", 1, True, "degC"),
        _P(25, "battery_charge", 2, False, "mAh"),
        _P(26, "battery_capacity", 2, False, "mAh"),
        _P(27, "wall_signal", 2, False),
        _P(28, "cliff_left_signal", 2, False),
        _P(29, "cliff_front_left_signal", 2, False),
        _P(30, "cliff_front_right_signal", 2, False),
        _P(31, "cliff_right_signal", 2, False),
        _P(32, "cargo_bay_digital_inputs", 1, False, "bits"),
        _P(33, "cargo_bay_analog_signal", 2, False),
        _P(34, "charging_sources_available", 1, False, "bits"),
        _P(35, "oi_mode", 1, False),
        _P(36, "song_number", 1, False),
        _P(37, "song_playing", 1, False),
        _P(38, "number_of_stream_packets", 1, False),
        _P(39, "requested_velocity", 2, True, "mm/s"),
        _P(40, "requested_radius", 2, True, "mm"),
        _P(41, "requested_right_velocity", 2, True, "mm/s"),
        _P(42, "requested_left_velocity", 2, True, "mm/s"),
    )
}
NAME_TO_ID: dict[str, int] = {p.name: i for i, p in PACKETS.items()}

GROUPS: dict[int, tuple[int, ...]] = {
    0: tuple(range(7, 27)),  # 26 bytes
    1: tuple(range(7, 17)),  # 10 bytes
    2: tuple(range(17, 21)),  # 6 bytes
    3: tuple(range(21, 27)),  # 10 bytes
    4: tuple(range(27, 35)),  # 14 bytes
    5: tuple(range(35, 43)),  # 12 bytes
    6: tuple(range(7, 43)),  # 52 bytes
}


def members(packet_id: int) -> tuple[int, ...]:
    """The single packets that ``packet_id`` (a group or a single packet) reports, in order."""
    if packet_id in GROUPS:
        return GROUPS[packet_id]
    if packet_id in PACKETS:
        return (packet_id,)
    raise KeyError(f"unknown Create 1 sensor packet id {packet_id}")


def packet_size(packet_id: int) -> int:
    """Number of data bytes of a single or group packet (e.g. 6 -> 52, 19 -> 2)."""
    return sum(PACKETS[i].size for i in members(packet_id))


def saturate(packet_id: int, value: int) -> int:
    """Clamp ``value`` into the range the packet can carry (the Create caps, it never wraps)."""
    lo, hi = PACKETS[packet_id].limits
    return lo if value < lo else hi if value > hi else int(value)


def encode_packet(packet_id: int, values: dict[int, int]) -> bytes:
    """Data bytes of a single or group packet from ``values`` (single id -> int; missing = 0).

    Values are saturated to the packet's range, so a huge distance reads as 32767, not garbage.
    """
    out = bytearray()
    for i in members(packet_id):
        spec = PACKETS[i]
        out += struct.pack(spec.fmt, saturate(i, int(values.get(i, 0))))
    return bytes(out)


def decode_packet(packet_id: int, data: bytes | bytearray) -> dict[int, int]:
    """Inverse of :func:`encode_packet`: ``{single id: value}`` for a single or group packet."""
    need = packet_size(packet_id)
    if len(data) != need:
        raise ValueError(f"packet {packet_id} needs {need} bytes, got {len(data)}")
    out: dict[int, int] = {}
    pos = 0
    for i in members(packet_id):
        spec = PACKETS[i]
        (out[i],) = struct.unpack_from(spec.fmt, data, pos)
        pos += spec.size
    return out


def decode_sensors(packet_ids: Sequence[int], data: bytes | bytearray) -> dict[int, int]:
    """Decode the reply to Query List (149) or a stream body without ids: concatenated data."""
    need = sum(packet_size(p) for p in packet_ids)
    if len(data) != need:
        raise ValueError(f"packets {list(packet_ids)} need {need} bytes, got {len(data)}")
    out: dict[int, int] = {}
    pos = 0
    for p in packet_ids:
        n = packet_size(p)
        out.update(decode_packet(p, data[pos : pos + n]))
        pos += n
    return out


def named(values: dict[int, int]) -> dict[str, int]:
    """``{id: value}`` -> ``{name: value}`` for logs and tests."""
    return {PACKETS[i].name: v for i, v in values.items()}


# --- command builders --------------------------------------------------------------------
def _s16(v: int) -> bytes:
    return struct.pack(">h", int(v))


def _u16(v: int) -> bytes:
    return struct.pack(">H", int(v) & 0xFFFF)


def start() -> bytes:
    return bytes([Opcode.START])


def safe() -> bytes:
    return bytes([Opcode.SAFE])


def full() -> bytes:
    return bytes([Opcode.FULL])


def drive(velocity_mm_s: int, radius_mm: int) -> bytes:
    """Drive (137).  ``radius_mm`` may be 0x8000/0x7FFF (straight) or +-1 (turn in place)."""
    if radius_mm in (RADIUS_STRAIGHT, RADIUS_STRAIGHT_ALT):
        rad = _u16(radius_mm)
    else:
        rad = _s16(radius_mm)
    return bytes([Opcode.DRIVE]) + _s16(velocity_mm_s) + rad


def drive_direct(right_mm_s: int, left_mm_s: int) -> bytes:
    """Drive Direct (145): RIGHT wheel first, then left (the manual's order)."""
    return bytes([Opcode.DRIVE_DIRECT]) + _s16(right_mm_s) + _s16(left_mm_s)


def leds(bits: int, power_color: int, power_intensity: int) -> bytes:
    return bytes([Opcode.LEDS, bits & 0xFF, power_color & 0xFF, power_intensity & 0xFF])


def song(number: int, notes: Sequence[tuple[int, int]]) -> bytes:
    """Song (140): up to 16 (MIDI note, duration in 1/64 s) pairs."""
    if not 1 <= len(notes) <= 16:
        raise ValueError("a song has 1 to 16 notes")
    body = bytearray([Opcode.SONG, number & 0x0F, len(notes)])
    for note, dur in notes:
        body += bytes([note & 0xFF, dur & 0xFF])
    return bytes(body)


def play(number: int) -> bytes:
    return bytes([Opcode.PLAY, number & 0x0F])


def sensors(packet_id: int) -> bytes:
    return bytes([Opcode.SENSORS, packet_id])


def query_list(packet_ids: Sequence[int]) -> bytes:
    return bytes([Opcode.QUERY_LIST, len(packet_ids), *packet_ids])


def stream(packet_ids: Sequence[int]) -> bytes:
    """Stream (148).  An empty list stops the stream."""
    return bytes([Opcode.STREAM, len(packet_ids), *packet_ids])


def pause_resume_stream(resume: bool) -> bytes:
    return bytes([Opcode.PAUSE_RESUME_STREAM, 1 if resume else 0])


def script(body: bytes) -> bytes:
    if len(body) > MAX_SCRIPT_BYTES:
        raise ValueError(f"a script holds at most {MAX_SCRIPT_BYTES} bytes")
    return bytes([Opcode.SCRIPT, len(body)]) + bytes(body)


def play_script() -> bytes:
    return bytes([Opcode.PLAY_SCRIPT])


def show_script() -> bytes:
    return bytes([Opcode.SHOW_SCRIPT])


def wait_time(tenths_s: int) -> bytes:
    return bytes([Opcode.WAIT_TIME, tenths_s & 0xFF])


def wait_distance(mm: int) -> bytes:
    return bytes([Opcode.WAIT_DISTANCE]) + _s16(mm)


def wait_angle(deg: int) -> bytes:
    return bytes([Opcode.WAIT_ANGLE]) + _s16(deg)


def wait_event(event: int) -> bytes:
    return bytes([Opcode.WAIT_EVENT, event & 0xFF])


def wheel_velocities(velocity_mm_s: float, radius_raw: int) -> tuple[float, float]:
    """(left, right) wheel speeds, mm/s, that Drive (137) with these arguments asks for.

    ``radius_raw`` is the 16-bit field as a Python int: 0x8000/-32768 and 0x7FFF are
    "straight", 1 and -1 turn in place counter-clockwise / clockwise.  Radii outside
    [-2000, 2000] (and 0) are treated as straight -- the firmware's behaviour at huge radii.
    """
    v = max(-MAX_VELOCITY_MM_S, min(MAX_VELOCITY_MM_S, float(velocity_mm_s)))
    r = int(radius_raw)
    if r >= 0x8000:
        r -= 0x10000
    if r in (-32768, 32767) or r == 0 or abs(r) > MAX_RADIUS_MM:
        return v, v
    if r == RADIUS_TURN_CCW:
        return -v, v
    if r == RADIUS_TURN_CW:
        return v, -v
    half = WHEEL_BASE_MM / 2.0
    return v * (r - half) / r, v * (r + half) / r


# --- stream framing ------------------------------------------------------------------------
def stream_checksum(frame_wo_checksum: bytes | bytearray, include_header: bool = True) -> int:
    """Checksum byte making the frame's bytes sum to 0 mod 256.

    ``frame_wo_checksum`` starts with the header 19.  With ``include_header=False`` the header
    is left out of the sum (the manual's text, see the module docstring).
    """
    body = frame_wo_checksum if include_header else frame_wo_checksum[1:]
    return (-sum(body)) & 0xFF


def stream_body(packet_ids: Sequence[int], values: dict[int, int]) -> bytes:
    """``[id1][data1][id2][data2]...`` for a stream frame."""
    out = bytearray()
    for p in packet_ids:
        out.append(p)
        out += encode_packet(p, values)
    return bytes(out)


def stream_frame(
    packet_ids: Sequence[int], values: dict[int, int], include_header: bool = True
) -> bytes:
    """A whole stream frame ``[19][n][body][checksum]``."""
    body = stream_body(packet_ids, values)
    if len(body) > 255:
        raise ValueError("stream body longer than 255 bytes")
    head = bytes([STREAM_HEADER, len(body)]) + body
    return head + bytes([stream_checksum(head, include_header)])


class FrameEncoder:
    """Precompiled encoder for one fixed list of packet ids (what a Stream or Query List asks
    for): one ``struct`` call per frame instead of one per packet.  Same bytes as
    :func:`stream_frame` / :func:`encode_packet` (values saturated, missing ones 0).

    Only a stream frame is limited to 255 body bytes (its length is one byte); a Sensors or
    Query List reply carries no length, so :meth:`data` takes any list (``149, 5, 6,6,6,6,6``
    asks for 260 bytes, a legal command).
    """

    def __init__(self, packet_ids: Sequence[int], include_header: bool = True):
        self.ids = tuple(packet_ids)
        self.singles = tuple(s for p in self.ids for s in members(p))
        self._limits = tuple(PACKETS[s].limits for s in self.singles)
        self._data = struct.Struct(">" + "".join(PACKETS[s].fmt[1:] for s in self.singles))
        # stream body: the id byte before each packet's data
        fmt = ">"
        for p in self.ids:
            fmt += "B" + "".join(PACKETS[s].fmt[1:] for s in members(p))
        self._body = struct.Struct(fmt)
        self.streamable = self._body.size <= 255
        self._head = bytes([STREAM_HEADER, self._body.size & 0xFF])
        self._head_sum = sum(self._head) if include_header else self._body.size

    def _values(self, values: dict[int, int]) -> list[int]:
        out = []
        for s, (lo, hi) in zip(self.singles, self._limits):
            v = int(values.get(s, 0))
            out.append(lo if v < lo else hi if v > hi else v)
        return out

    def data(self, values: dict[int, int]) -> bytes:
        """Concatenated packet data without ids (the reply to Sensors / Query List)."""
        return self._data.pack(*self._values(values))

    def frame(self, values: dict[int, int]) -> bytes:
        """A whole stream frame ``[19][n][id][data]...[checksum]``."""
        if not self.streamable:
            raise ValueError(f"stream body of {self._body.size} bytes: at most 255")
        vals = iter(self._values(values))
        args = []
        for p in self.ids:
            args.append(p)
            for _ in members(p):
                args.append(next(vals))
        body = self._body.pack(*args)
        return self._head + body + bytes([(-(self._head_sum + sum(body))) & 0xFF])


def verify_stream_frame(frame: bytes | bytearray, include_header: bool | None = None) -> bool:
    """True if the frame's checksum is right.

    ``include_header=None`` accepts either convention (the header-inclusive one of the manual's
    example and the hardware, or the header-exclusive one of the manual's text).
    """
    if len(frame) < 3 or frame[0] != STREAM_HEADER or frame[1] != len(frame) - 3:
        return False
    with_header = sum(frame) & 0xFF == 0
    without = sum(frame[1:]) & 0xFF == 0
    if include_header is None:
        return with_header or without
    return with_header if include_header else without


def parse_stream_body(body: bytes | bytearray) -> dict[int, int]:
    """``[id][data]...`` -> ``{single id: value}``.  Raises ValueError on an unknown id/short."""
    out: dict[int, int] = {}
    pos = 0
    while pos < len(body):
        pid = body[pos]
        n = packet_size(pid)  # KeyError for an unknown id
        data = body[pos + 1 : pos + 1 + n]
        out.update(decode_packet(pid, data))
        pos += 1 + n
    return out


@dataclass
class StreamStats:
    frames: int = 0
    bad_checksum: int = 0
    bad_body: int = 0
    skipped_bytes: int = 0


class StreamParser:
    """Incremental, resynchronising parser of Stream (148) frames.

    Feed it bytes as they arrive; it yields ``{single id: value}`` per good frame.  A frame is
    accepted only if its checksum verifies and its body parses into known packets whose total
    size matches ``n``; otherwise the parser drops ONE byte and searches for the next 19, which is
    how it recovers from garbage, dropped bytes and bad checksums.  ``expected_ids`` (the ids
    requested in the Stream command) tightens the check: the body must hold exactly those.
    """

    def __init__(
        self, expected_ids: Iterable[int] | None = None, include_header: bool | None = None
    ):
        self.expected_ids = tuple(expected_ids) if expected_ids is not None else None
        self.include_header = include_header
        self.buf = bytearray()
        self.stats = StreamStats()

    def _expected_n(self) -> int | None:
        if self.expected_ids is None:
            return None
        return sum(1 + packet_size(p) for p in self.expected_ids)

    def feed(self, data: bytes | bytearray) -> Iterator[dict[int, int]]:
        self.buf += data
        want_n = self._expected_n()
        while True:
            i = self.buf.find(STREAM_HEADER)
            if i < 0:
                self.stats.skipped_bytes += len(self.buf)
                self.buf.clear()
                return
            if i:
                self.stats.skipped_bytes += i
                del self.buf[:i]
            if len(self.buf) < 2:
                return
            n = self.buf[1]
            if want_n is not None and n != want_n:
                self._skip()
                continue
            if len(self.buf) < n + 3:
                return
            frame = bytes(self.buf[: n + 3])
            if not verify_stream_frame(frame, self.include_header):
                self.stats.bad_checksum += 1
                self._skip()
                continue
            body = frame[2:-1]
            try:
                values = parse_stream_body(body)
                if self.expected_ids is not None and tuple(_ids_in_body(body)) != tuple(
                    self.expected_ids
                ):
                    raise ValueError("unexpected packet ids")
            except (KeyError, ValueError):
                self.stats.bad_body += 1
                self._skip()
                continue
            del self.buf[: n + 3]
            self.stats.frames += 1
            yield values

    def _skip(self) -> None:
        self.stats.skipped_bytes += 1
        del self.buf[:1]


def _ids_in_body(body: bytes) -> list[int]:
    ids, pos = [], 0
    while pos < len(body):
        ids.append(body[pos])
        pos += 1 + packet_size(body[pos])
    return ids


__all__ = [
    "ARG_BYTES",
    "BAUD",
    "CHECKSUM_INCLUDES_HEADER",
    "GROUPS",
    "FrameEncoder",
    "PACKETS",
    "STREAM_HEADER",
    "STREAM_PERIOD_S",
    "Event",
    "Mode",
    "Opcode",
    "PacketSpec",
    "StreamParser",
    "command_length",
    "decode_packet",
    "decode_sensors",
    "encode_packet",
    "members",
    "packet_size",
    "stream_checksum",
    "stream_frame",
    "verify_stream_frame",
    "wheel_velocities",
]
