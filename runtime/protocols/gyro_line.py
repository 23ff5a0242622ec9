"""The gyro line protocol: what the Arduino Nano sketch (firmware/itg3200_gyro) prints.

The Nano reads an ITG-3200 over I2C and prints one ASCII line per sample at 115200 baud::

    $GZ,<seq>,<t_us>,<raw_z>,<raw_temp>*<CC>\\r\\n

* ``seq``      -- sample counter, 0..65535, wraps (a gap means lost or corrupt lines).
* ``t_us``     -- the Nano's ``micros()`` when the sample was read, 0..2**32-1, wraps (~71 min).
* ``raw_z``    -- GYRO_ZOUT (registers 0x21:0x22), signed 16-bit, 14.375 LSB per deg/s,
                  counter-clockwise (seen from above) positive.  This is the *rate* field.
* ``raw_temp`` -- TEMP_OUT (registers 0x1B:0x1C), signed 16-bit;
                  deg C = 35 + (raw_temp + 13200) / 280 (ITG-3200 datasheet).
* ``CC``       -- two upper-case hex digits: XOR of every byte between ``$`` and ``*``
                  (NMEA style, so a flipped bit or a lost character is caught).

Lines starting with ``#`` are informational.  After a reset (opening the port toggles DTR, which
resets a real Nano) the bootloader is silent for about 1.5 s, then the sketch prints the banner::

    # ITG3200 gyro v1 rate_hz=100 lsb_per_dps=14.375 dlpf_hz=42 fs=2000
    # format $GZ,seq,t_us,raw_z,raw_temp*xor

The banner tells the reader the sample rate; the driver must not assume it.  The sample rate is
set by the sketch's ITG-3200 registers (SMPLRT_DIV 0x15 = 9 at 1 kHz internal -> 100 Hz).
"""

from __future__ import annotations

import re
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any, NamedTuple

LSB_PER_DPS = 14.375
TEMP_OFFSET_LSB = -13200  # raw value at 35 degC
TEMP_LSB_PER_C = 280.0
TEMP_REF_C = 35.0
GYRO_BAUD = 115200
DEFAULT_RATE_HZ = 100
PROTOCOL_VERSION = 1
SEQ_MODULO = 1 << 16
T_US_MODULO = 1 << 32
MAX_LINE_BYTES = 80  # anything longer is garbage; readers discard it

BANNER_PREFIX = "# ITG3200 gyro"


def checksum(payload: str | bytes) -> int:
    """XOR of the payload bytes (the text between ``$`` and ``*``)."""
    data = payload.encode("ascii") if isinstance(payload, str) else payload
    c = 0
    for b in data:
        c ^= b
    return c


class GyroSample(NamedTuple):
    """One parsed sample line.  A named tuple rather than a frozen dataclass: a fast-engine
    run builds 37 000 of them, and a frozen dataclass's ``__init__`` (one
    ``object.__setattr__`` per field) cost three times as much (0.87 against 0.38 µs)."""

    seq: int
    t_us: int
    raw_z: int
    raw_temp: int

    @property
    def rate_dps(self) -> float:
        """Angular rate about z in deg/s (counter-clockwise positive)."""
        return self.raw_z / LSB_PER_DPS

    @property
    def temperature_c(self) -> float:
        return temp_raw_to_c(self.raw_temp)


@dataclass(frozen=True)
class Banner:
    version: int
    rate_hz: float
    lsb_per_dps: float
    fields: dict[str, str]


def temp_raw_to_c(raw: int) -> float:
    return TEMP_REF_C + (raw - TEMP_OFFSET_LSB) / TEMP_LSB_PER_C


def temp_c_to_raw(c: float) -> int:
    return int(round(TEMP_OFFSET_LSB + (c - TEMP_REF_C) * TEMP_LSB_PER_C))


def format_line(sample: GyroSample) -> bytes:
    """The exact bytes the sketch prints for one sample (including CR LF)."""
    payload = (
        f"GZ,{sample.seq % SEQ_MODULO},{sample.t_us % T_US_MODULO},{int(sample.raw_z)},"
        f"{int(sample.raw_temp)}"
    )
    return f"${payload}*{checksum(payload):02X}\r\n".encode("ascii")


def banner_lines(rate_hz: int = DEFAULT_RATE_HZ) -> list[bytes]:
    return [
        f"{BANNER_PREFIX} v{PROTOCOL_VERSION} rate_hz={rate_hz} lsb_per_dps={LSB_PER_DPS} "
        f"dlpf_hz=42 fs=2000\r\n".encode("ascii"),
        b"# format $GZ,seq,t_us,raw_z,raw_temp*xor\r\n",
    ]


_LINE = re.compile(rb"^\$(GZ,(\d{1,5}),(\d{1,10}),(-?\d{1,5}),(-?\d{1,5}))\*([0-9A-F]{2})$")


class LineError(ValueError):
    """A line that is not a valid sample (bad checksum, bad syntax, out-of-range field)."""


def parse_line(line: bytes | str) -> GyroSample:
    """Parse one sample line (with or without CR LF).  Raises :class:`LineError`."""
    if isinstance(line, str):
        line = line.encode("ascii", "replace")
    line = line.rstrip(b"\r\n")
    m = _LINE.match(line)
    if not m:
        raise LineError(f"not a gyro sample line: {line[:40]!r}")
    payload, seq, t_us, raw_z, raw_t, cc = m.groups()
    if checksum(payload) != int(cc, 16):
        raise LineError(f"bad checksum in gyro line {line[:40]!r}")
    s = GyroSample(int(seq), int(t_us), int(raw_z), int(raw_t))
    if s.seq >= SEQ_MODULO or s.t_us >= T_US_MODULO:
        raise LineError(f"field out of range in gyro line {line[:40]!r}")
    if not (-32768 <= s.raw_z <= 32767 and -32768 <= s.raw_temp <= 32767):
        raise LineError(f"field out of range in gyro line {line[:40]!r}")
    return s


def parse_banner(line: bytes | str) -> Banner | None:
    """The banner's first line -> :class:`Banner`, or None if ``line`` is not it."""
    if isinstance(line, bytes):
        line = line.decode("ascii", "replace")
    line = line.strip()
    if not line.startswith(BANNER_PREFIX):
        return None
    fields: dict[str, str] = {}
    version = 0
    for tok in line[len(BANNER_PREFIX) :].split():
        if tok.startswith("v") and tok[1:].isdigit():
            version = int(tok[1:])
        elif "=" in tok:
            k, v = tok.split("=", 1)
            fields[k] = v
    try:
        rate = float(fields.get("rate_hz", DEFAULT_RATE_HZ))
        lsb = float(fields.get("lsb_per_dps", LSB_PER_DPS))
    except ValueError:
        return None
    # float() accepts "nan" and "inf": a banner must not hand the driver a NaN sample period.
    if not (0.0 < rate <= 1e5 and 0.0 < lsb <= 1e6):
        return None
    return Banner(version, rate, lsb, fields)


def seq_gap(prev: int, cur: int) -> int:
    """Number of samples missing between two consecutive received sequence numbers."""
    return (cur - prev - 1) % SEQ_MODULO


class LineReader:
    """Split a byte stream into lines; yield ('sample', GyroSample) / ('banner', Banner) /
    ('info', str) / ('error', str).  Over-long lines are discarded as errors.
    """

    def __init__(self):
        self.buf = bytearray()
        self.errors = 0
        self.samples = 0

    def feed(self, data: bytes) -> Iterator[tuple[str, Any]]:
        self.buf += data
        while True:
            i = self.buf.find(b"\n")
            if i < 0:
                if len(self.buf) > MAX_LINE_BYTES:
                    self.errors += 1
                    self.buf.clear()
                    yield ("error", "over-long line discarded")
                return
            line = bytes(self.buf[: i + 1])
            del self.buf[: i + 1]
            if len(line) > MAX_LINE_BYTES:
                self.errors += 1
                yield ("error", "over-long line discarded")
                continue
            stripped = line.strip()
            if not stripped:
                continue
            if stripped.startswith(b"#"):
                b = parse_banner(stripped)
                yield (
                    ("banner", b)
                    if b is not None
                    else ("info", stripped.decode("ascii", "replace"))
                )
                continue
            try:
                s = parse_line(stripped)
            except LineError as err:
                self.errors += 1
                yield ("error", str(err))
                continue
            self.samples += 1
            yield ("sample", s)


__all__ = [
    "GYRO_BAUD",
    "LSB_PER_DPS",
    "Banner",
    "GyroSample",
    "LineError",
    "LineReader",
    "banner_lines",
    "checksum",
    "format_line",
    "parse_banner",
    "parse_line",
    "seq_gap",
    "temp_c_to_raw",
    "temp_raw_to_c",
]
