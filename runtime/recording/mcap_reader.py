"""Read a recording back into our bus messages — complete files and files cut by a crash.

A complete file (it ends with the footer and magic) is read through its index: ``mcap``'s
``SeekingReader`` gives the summary (schemas, channels, chunk index, attachments, metadata) and
we read the indexed chunks.  A file with no footer — the recorder was killed — cannot be read
that way (the Python reader needs the summary), so we fall back to a linear scan of the data
section: each record's opcode and length are checked against the bytes actually present, every
complete chunk is decompressed and CRC-checked, and the scan stops at the first incomplete
record after which nothing intact follows.  Because the recorder closes a chunk at least once
a second, that loses at most about the last second of the run.  Both paths parse chunks with
our own record loop, which counts the messages of topics we do not decode (``/imu``, ``/tf``,
...) without copying them.

The reverse mapping (ROS 2 → :mod:`runtime.messages`) is the message table's
(:mod:`runtime.recording.message_table`): each kind names the topics it reads back (our exact
companion topics where the standard message would lose information, e.g. ``/gyro/raw``,
``/odom/delta``, ``.../filter_state``) and its ``from_ros``.  Messages are decoded through
``mcap``'s decoder factories: our compiled codec first (:class:`runtime.recording.cdr.
DecoderFactory`), ``mcap_ros2``'s for any schema that is not exactly ours.

Untrusted input: the file size, each record's length, each attachment, the decompressed bytes
of each chunk and of all of them, and the messages per topic (by the recording's duration) are
bounded (:mod:`runtime.recording.limits`), metadata numbers are checked
(:mod:`runtime.recording.recorded_values`); every failure is an :class:`InputError` with one
line naming the file.

Integrity: chunk CRCs and attachment CRCs are checked.  A damaged chunk is skipped and counted
(``damaged_chunks``, ``damage``) and the chunks after it are still read — through the chunk
index when the file has one, otherwise by resynchronising on the next intact chunk record.  A
damaged attachment is listed in ``damaged_attachments`` and left out of ``attachments``.
"""

from __future__ import annotations

import io
import struct
import zlib
from dataclasses import dataclass, field
from pathlib import Path

from mcap.data_stream import ReadDataStream
from mcap.exceptions import McapError
from mcap.opcode import Opcode
from mcap.reader import make_reader
from mcap.records import Attachment, Channel, Chunk, Header, Message, Metadata, Schema
from mcap_ros2.decoder import DecoderFactory as Ros2DecoderFactory

from plumbing.errors import InputError
from runtime.messages import FilterEstimate
from runtime.recording import cdr, message_table
from runtime.recording.kinds.base import Later, ReadContext
from runtime.recording.limits import ENV_CHUNK, ENV_RATE, ENV_TOTAL, ReadLimits
from runtime.recording.mcap_writer import METADATA_NAME, PRODUCER
from runtime.recording.recorded_values import MAX_SEED, metadata_int

MAGIC = b"\x89MCAP0\r\n"
MAX_FILE_BYTES = 64 * 2**30
MAX_IN_MEMORY_BYTES = 8 * 2**30
MAX_RECORD_BYTES = 512 * 2**20
MAX_ATTACHMENT_BYTES = 64 * 2**20
MAX_ATTACHMENTS = 256
MAX_CHANNELS = 4096  # and as many schemas: a run has about 40 topics
MAX_SUMMARY_BYTES = 256 * 2**20  # the index section at the end of a complete file
MAX_MESSAGES = 50_000_000


@dataclass
class Recording:
    path: Path
    messages: list  # our message dataclasses, in the order they were published (see below)
    attachments: dict[str, bytes]
    metadata: dict[str, str]  # the recorder's 'rctag' metadata record
    topic_counts: dict[str, int]  # messages per topic actually in the file (all topics)
    truncated: bool  # the file had no footer (cut by a crash) and was read by a linear scan
    complete_chunks: int
    time_origin_ns: int = 0
    profile: str = ""
    other_metadata: dict[str, dict[str, str]] = field(default_factory=dict)
    damaged_chunks: int = 0  # chunks skipped: CRC mismatch, bad compression, unreadable record
    skipped_bytes: int = 0
    damage: list[str] = field(default_factory=list)  # where and why, the first few
    damaged_attachments: dict[str, str] = field(default_factory=dict)  # name -> why
    damaged_attachment_data: dict[str, bytes] = field(default_factory=dict)  # for --force
    seed: int | None = None  # the run's seed from the metadata (checked: 0..2**31-1)
    file_path: Path | None = None  # the .mcap itself (``path`` may be a rosbag2 folder)

    @property
    def message_count(self) -> int:
        """Every message in the file, all topics (``messages`` holds only the decoded ones)."""
        return sum(self.topic_counts.values())

    def integrity_note(self) -> str | None:
        """One line on what was damaged and skipped, or None for an intact file."""
        parts = []
        if self.damaged_chunks:
            parts.append(
                f"{self.damaged_chunks} damaged chunk(s) skipped ({self.skipped_bytes} bytes; "
                + "; ".join(self.damage)
                + ")"
            )
        if self.damaged_attachments:
            parts.append(
                "damaged attachment(s): "
                + ", ".join(f"{n} ({why})" for n, why in sorted(self.damaged_attachments.items()))
            )
        return f"{self.path}: integrity: " + "; ".join(parts) if parts else None

    def by_time(self) -> list:
        """The messages in run-time order (stable).  ``messages`` itself keeps the order they
        were published on the bus, which is what the live filter saw — detections arrive
        after later odometry (detection latency), so replay must not re-sort them."""
        return sorted(self.messages, key=lambda m: m.t)

    def of_type(self, cls) -> list:
        return [m for m in self.messages if isinstance(m, cls)]

    def estimates(self) -> dict[str, list[FilterEstimate]]:
        """Filter estimates grouped by filter name."""
        out: dict[str, list[FilterEstimate]] = {}
        for m in self.messages:
            if isinstance(m, FilterEstimate):
                out.setdefault(m.filter, []).append(m)
        return out

    @property
    def end_t(self) -> float:
        return max((m.t for m in self.messages), default=0.0)


# --- low-level record access ------------------------------------------------------------------
@dataclass
class _Raw:
    src: str
    limits: ReadLimits
    header: Header | None = None
    schemas: dict[int, Schema] = field(default_factory=dict)
    channels: dict[int, Channel] = field(default_factory=dict)
    wanted: dict[int, bool] = field(default_factory=dict)  # channel id -> decode it?
    messages: list[tuple[Channel, Message]] = field(default_factory=list)
    attachments: dict[str, bytes] = field(default_factory=dict)
    damaged_attachments: dict[str, str] = field(default_factory=dict)  # name -> why
    damaged_data: dict[str, bytes] = field(default_factory=dict)  # what a damaged one holds
    attachment_times: dict[str, tuple[int, int]] = field(default_factory=dict)  # log, create
    metadata: dict[str, dict[str, str]] = field(default_factory=dict)
    topic_counts: dict[str, int] = field(default_factory=dict)
    n_messages: int = 0
    orphans: int = 0  # messages of a channel never defined (its definition was damaged)
    truncated: bool = False
    complete_chunks: int = 0
    damaged_chunks: int = 0
    skipped_bytes: int = 0
    damage: list[str] = field(default_factory=list)  # the first few reasons, for the report
    decompressed: int = 0
    first_ns: int | None = None
    last_ns: int | None = None

    def damaged(self, where: int, why: str, skipped: int) -> None:
        self.damaged_chunks += 1
        self.skipped_bytes += max(0, skipped)
        if len(self.damage) < 5:
            self.damage.append(f"byte {where}: {why}")

    def check_rates(self) -> None:
        """Messages per topic bounded by what a run of the recording's duration can hold."""
        span = 0.0 if self.first_ns is None else (self.last_ns - self.first_ns) / 1e9
        bound = self.limits.topic_bound(span)
        for topic, n in self.topic_counts.items():
            if n > bound:
                raise InputError(
                    self.src,
                    f"{n} messages in {span:.1f} s of recording: more than "
                    f"{self.limits.rate_hz:g} Hz (+{self.limits.slack}) can hold "
                    f"(set {ENV_RATE} to raise it)",
                    topic,
                )


class _Damaged(Exception):
    """A chunk that does not decompress or fails its CRC: it is skipped, the rest is read."""


_RECORD_HEAD = struct.Struct("<BQ")
_MESSAGE_HEAD = struct.Struct("<HIQQ")  # channel id, sequence, log time, publish time
_CHUNK_HEAD = struct.Struct("<QQQII")  # start, end, uncompressed size, CRC, compression length
_KNOWN_OPCODES = frozenset(int(op) for op in Opcode)
_COMPRESSIONS = (b"", b"lz4", b"zstd")
_RATE_CHECK_EVERY = 1 << 16  # messages between two rate checks inside one chunk


def _body_stream(body: bytes) -> ReadDataStream:
    return ReadDataStream(io.BytesIO(body))


def _attachment_from_record(raw: _Raw, body: bytes, name_hint: str = "?") -> None:
    """An Attachment record's body: parsed, size-bounded and CRC-checked.  A damaged one is
    kept out of ``attachments`` and listed in ``damaged_attachments`` (replay refuses to use
    it unless forced)."""
    try:
        a = Attachment.read(_body_stream(body))
    except _RECORD_ERRORS as err:
        raw.damaged_attachments[name_hint] = f"unreadable record ({type(err).__name__})"
        return
    if len(a.data) > MAX_ATTACHMENT_BYTES:
        raise InputError(
            raw.src, f"attachment '{a.name}' is {len(a.data)} bytes (limit {MAX_ATTACHMENT_BYTES})"
        )
    if len(raw.attachments) + len(raw.damaged_attachments) >= MAX_ATTACHMENTS:
        raise InputError(raw.src, f"more than {MAX_ATTACHMENTS} attachments")
    (stored,) = struct.unpack_from("<I", body, len(body) - 4)
    if stored and zlib.crc32(memoryview(body)[:-4]) != stored:
        raw.damaged_attachments[a.name] = "CRC mismatch"
        raw.damaged_data[a.name] = bytes(a.data)
        return
    raw.attachments[a.name] = bytes(a.data)
    raw.attachment_times[a.name] = (a.log_time, a.create_time)


def _add_channel(raw: _Raw, ch: Channel, wanted) -> None:
    if ch.id not in raw.channels and len(raw.channels) >= MAX_CHANNELS:
        raise InputError(raw.src, f"more than {MAX_CHANNELS} channels")
    raw.channels[ch.id] = ch
    raw.wanted[ch.id] = wanted(ch.topic)


def _add_message(raw: _Raw, cid: int, seq: int, log_time: int, pub: int, data) -> None:
    ch = raw.channels.get(cid)
    if ch is None:
        raw.orphans += 1  # a message before its channel (or after a damaged definition)
        return
    raw.topic_counts[ch.topic] = raw.topic_counts.get(ch.topic, 0) + 1
    raw.n_messages += 1
    if raw.first_ns is None or log_time < raw.first_ns:
        raw.first_ns = log_time
    if raw.last_ns is None or log_time > raw.last_ns:
        raw.last_ns = log_time
    if raw.wanted.get(cid):
        msg = Message(
            channel_id=cid, sequence=seq, log_time=log_time, publish_time=pub, data=bytes(data)
        )
        raw.messages.append((ch, msg))


def _inflate(compression: str, data, size: int) -> bytes:
    """Decompress at most ``size + 1`` bytes, whatever the compressed stream says it holds:
    a chunk that claims 100 bytes never gets to allocate gigabytes."""
    if compression == "":
        return bytes(data)
    if compression == "lz4":
        import lz4.frame

        return lz4.frame.LZ4FrameDecompressor().decompress(bytes(data), max_length=size + 1)
    if compression == "zstd":
        import zstandard

        out = bytearray()
        with zstandard.ZstdDecompressor().stream_reader(io.BytesIO(data)) as r:
            while len(out) <= size:
                part = r.read(size + 1 - len(out))
                if not part:
                    break
                out += part
        return bytes(out)
    raise _Damaged(f"unsupported chunk compression '{compression[:20]}'")


def _decompress(raw: _Raw, chunk: Chunk, count: bool = True) -> bytes:
    """A chunk's records, decompressed within the limits and CRC-checked (``_Damaged``).
    A chunk claiming more than the per-chunk limit is skipped unread; the total over all
    chunks is a hard limit (``InputError``)."""
    size = chunk.uncompressed_size
    lim = raw.limits
    if size > lim.chunk_bytes:
        raise _Damaged(
            f"a chunk claims {size} bytes uncompressed (limit {lim.chunk_bytes}; set "
            f"{ENV_CHUNK} to raise it)"
        )
    if count:
        raw.decompressed += size
        if raw.decompressed > lim.total_bytes:
            raise InputError(
                raw.src,
                f"chunks decompress to more than {lim.total_bytes} bytes "
                f"(set {ENV_TOTAL} to raise the limit)",
            )
    try:
        data = _inflate(chunk.compression, chunk.data, size)
    except _Damaged:
        raise
    except Exception as err:  # noqa: BLE001 - a damaged chunk
        raise _Damaged(f"does not decompress ({type(err).__name__})") from None
    if len(data) != size:
        raise _Damaged("uncompressed size mismatch")
    if chunk.uncompressed_crc and zlib.crc32(data) != chunk.uncompressed_crc:
        raise _Damaged("chunk CRC mismatch")
    return data


def _read_chunk(raw: _Raw, chunk: Chunk, wanted) -> None:
    """Parse a chunk's records; messages of unwanted channels are counted, never copied."""
    data = _decompress(raw, chunk)
    view = memoryview(data)
    pos, n = 0, len(data)
    k = 0
    while pos < n:
        if pos + 9 > n:
            raise _Damaged("record header past the chunk end")
        op, length = _RECORD_HEAD.unpack_from(data, pos)
        body, end = pos + 9, pos + 9 + length
        if end > n:
            raise _Damaged("record past the chunk end")
        if op == Opcode.MESSAGE:
            if length < _MESSAGE_HEAD.size:
                raise _Damaged("short message record")
            cid, seq, lt, pt = _MESSAGE_HEAD.unpack_from(data, body)
            _add_message(raw, cid, seq, lt, pt, view[body + _MESSAGE_HEAD.size : end])
            k += 1
            if k % _RATE_CHECK_EVERY == 0:
                raw.check_rates()
        elif op in (Opcode.SCHEMA, Opcode.CHANNEL):
            try:
                if op == Opcode.SCHEMA:
                    sch = Schema.read(_body_stream(data[body:end]))
                    raw.schemas[sch.id] = sch
                else:
                    _add_channel(raw, Channel.read(_body_stream(data[body:end])), wanted)
            except InputError:  # a limit (an InputError is a ValueError too)
                raise
            except _RECORD_ERRORS as err:  # e.g. a name that is not UTF-8 (CRC 0 or absent)
                raise _Damaged(f"{type(err).__name__} in a schema/channel record") from None
        pos = end
    if raw.n_messages > MAX_MESSAGES:
        raise InputError(raw.src, f"more than {MAX_MESSAGES} messages")
    raw.check_rates()
    raw.complete_chunks += 1


# What mcap's record parsers raise on garbled bytes (UnicodeDecodeError is a ValueError; a
# length field past 2**63 makes the stream's read raise OverflowError).
_RECORD_ERRORS = (
    McapError, struct.error, ValueError, EOFError, IndexError, KeyError, OverflowError
)


def _parse_chunk(body: bytes) -> Chunk:
    try:
        return Chunk.read(_body_stream(body))
    except _RECORD_ERRORS as err:
        raise _Damaged(f"{type(err).__name__} in a chunk header") from None


def _check_summary(raw: _Raw, summary, chunks) -> None:
    """What the index claims, checked before anything is decompressed."""
    st = summary.statistics
    if st.message_count > MAX_MESSAGES:
        raise InputError(raw.src, f"more than {MAX_MESSAGES} messages")
    span = max(0, st.message_end_time - st.message_start_time) / 1e9
    bound = raw.limits.topic_bound(span)
    for cid, n in st.channel_message_counts.items():
        if n > bound:
            ch = summary.channels.get(cid)
            raise InputError(
                raw.src,
                f"the index lists {n} messages in {span:.1f} s of recording: more than "
                f"{raw.limits.rate_hz:g} Hz (+{raw.limits.slack}) can hold "
                f"(set {ENV_RATE} to raise it)",
                ch.topic if ch is not None else f"channel {cid}",
            )
    total = sum(
        c.uncompressed_size for c in chunks if c.uncompressed_size <= raw.limits.chunk_bytes
    )
    if total > raw.limits.total_bytes:
        raise InputError(
            raw.src,
            f"the index lists chunks of {total} bytes uncompressed (limit "
            f"{raw.limits.total_bytes}; set {ENV_TOTAL} to raise it)",
        )
    for idx in summary.attachment_indexes:
        if idx.data_size > MAX_ATTACHMENT_BYTES:
            raise InputError(
                raw.src, f"attachment '{idx.name}' is too large ({idx.data_size} bytes)"
            )


def _read_indexed(f, raw: _Raw, size: int, wanted) -> _Raw | None:
    """The indexed path; None when the file has no usable footer/summary.  A damaged chunk
    (its CRC, its compression, or a lying index entry) is skipped and counted, and the chunks
    after it are still read: the index says where each one starts."""
    try:
        if size < 2 * len(MAGIC) + 29:
            return None
        f.seek(size - len(MAGIC))
        if f.read(len(MAGIC)) != MAGIC:
            return None
        f.seek(size - len(MAGIC) - 29)  # the footer: opcode, length, summary start, ...
        op, _length, summary_start = struct.unpack("<BQQ", f.read(17))
        if op != Opcode.FOOTER or not 0 < summary_start < size:
            return None
        if size - summary_start > MAX_SUMMARY_BYTES:
            return None  # an index that large is not ours: read the data section instead
        f.seek(0)
        reader = make_reader(f)
        summary = reader.get_summary()
        if summary is None or summary.statistics is None:
            return None
        raw.header = reader.get_header()
        raw.schemas = dict(summary.schemas)
        for ch in summary.channels.values():
            _add_channel(raw, ch, wanted)
        chunks = sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset)
        _check_summary(raw, summary, chunks)
        for md in reader.iter_metadata():
            raw.metadata[md.name] = dict(md.metadata)
        att_index = list(summary.attachment_indexes)
    except InputError:
        raise
    except (*_RECORD_ERRORS, OSError):
        return None
    for idx in att_index:
        fits = 0 < idx.offset < size and idx.length <= MAX_ATTACHMENT_BYTES + 2**16
        rec = b""
        if fits:  # (a seek past 2**63 is an OSError)
            f.seek(idx.offset)
            rec = f.read(idx.length)
        if len(rec) < 13 or rec[0] != Opcode.ATTACHMENT or len(rec) != idx.length:
            raw.damaged_attachments[idx.name] = "the index points to no attachment record"
            continue
        _attachment_from_record(raw, rec[9:], idx.name)
    for idx in chunks:
        where = idx.chunk_start_offset
        if not 0 < where < size or idx.chunk_length > _max_chunk_record(raw):
            raw.damaged(where, "the chunk index points outside the file", 0)
            continue
        f.seek(where)
        rec = f.read(idx.chunk_length)
        if len(rec) != idx.chunk_length or rec[0] != Opcode.CHUNK:
            raw.damaged(where, "the chunk index points to no chunk", idx.chunk_length)
            continue
        try:
            chunk = _parse_chunk(rec[9:])
            if chunk.uncompressed_size != idx.uncompressed_size:
                raise _Damaged("the chunk and its index disagree on its size")
            _read_chunk(raw, chunk, wanted)
        except _Damaged as why:
            raw.damaged(where, str(why), idx.chunk_length)
    return raw


def _max_chunk_record(raw: _Raw) -> int:
    """The largest chunk record worth reading: lz4 and zstd add well under 1/64 to data that
    does not compress, so a bigger one cannot decompress within the per-chunk limit."""
    lim = raw.limits.chunk_bytes
    return min(MAX_RECORD_BYTES, lim + lim // 64 + 4096) + 9


def _chunk_candidate(buf: bytes, p: int, size_left: int, max_record: int) -> bool:
    """Whether a Chunk record could start at ``buf[p]``: the opcode, a length that fits, and
    a header whose own lengths add up to it (a strong filter before the CRC check)."""
    if p + 9 + _CHUNK_HEAD.size > len(buf):
        return False
    op, length = _RECORD_HEAD.unpack_from(buf, p)
    if op != Opcode.CHUNK or length + 9 > size_left or length + 9 > max_record:
        return False
    start, end, _, _, clen = _CHUNK_HEAD.unpack_from(buf, p + 9)
    q = p + 9 + _CHUNK_HEAD.size
    if clen > 4 or start > end or q + clen + 8 > len(buf):
        return False
    if bytes(buf[q : q + clen]) not in _COMPRESSIONS:
        return False
    (rlen,) = struct.unpack_from("<Q", buf, q + clen)
    return _CHUNK_HEAD.size + clen + 8 + rlen == length


def _next_chunk(f, raw: _Raw, start: int, size: int) -> int | None:
    """The offset of the next intact chunk at or after ``start`` (resynchronising after damage
    in a file without an index), or None: then the file is cut there."""
    block = 1 << 20
    pos = start
    while pos < size:
        f.seek(pos)
        buf = f.read(block + 64)
        if not buf:
            return None
        p = buf.find(b"\x06", 0, block)
        while p >= 0:
            if _chunk_candidate(buf, p, size - (pos + p), _max_chunk_record(raw)):
                f.seek(pos + p)
                head = f.read(9)
                (length,) = struct.unpack_from("<Q", head, 1)
                try:
                    _decompress(raw, _parse_chunk(f.read(length)), count=False)
                except _Damaged:
                    pass
                else:
                    return pos + p
            p = buf.find(b"\x06", p + 1, block)
        pos += block
    return None


def _read_linear(f, raw: _Raw, size: int, wanted) -> _Raw:
    """Scan the data section record by record.  A damaged chunk is skipped; a record whose
    header makes no sense is either the cut (nothing intact follows) or damage, after which
    the scan resynchronises on the next intact chunk."""
    raw.truncated = True  # only reached without a usable footer/summary
    pos = len(MAGIC)
    while pos + 9 <= size:
        f.seek(pos)
        opcode, length = _RECORD_HEAD.unpack(f.read(9))
        end = pos + 9 + length
        bad = end > size or length > MAX_RECORD_BYTES or opcode not in _KNOWN_OPCODES
        bad = bad or (opcode == Opcode.CHUNK and length + 9 > _max_chunk_record(raw))
        if not bad:
            body = f.read(length)
            try:
                if opcode == Opcode.HEADER:
                    raw.header = Header.read(_body_stream(body))
                elif opcode == Opcode.SCHEMA:
                    sch = Schema.read(_body_stream(body))
                    raw.schemas[sch.id] = sch
                elif opcode == Opcode.CHANNEL:
                    _add_channel(raw, Channel.read(_body_stream(body)), wanted)
                elif opcode == Opcode.MESSAGE:
                    cid, seq, lt, pt = _MESSAGE_HEAD.unpack_from(body, 0)
                    _add_message(raw, cid, seq, lt, pt, body[_MESSAGE_HEAD.size :])
                elif opcode == Opcode.CHUNK:
                    _read_chunk(raw, _parse_chunk(body), wanted)
                elif opcode == Opcode.ATTACHMENT:
                    _attachment_from_record(raw, body)
                elif opcode == Opcode.METADATA:
                    md = Metadata.read(_body_stream(body))
                    raw.metadata[md.name] = dict(md.metadata)
                elif opcode in (Opcode.DATA_END, Opcode.FOOTER):
                    break
            except InputError:
                raise
            except _Damaged as why:
                raw.damaged(pos, str(why), end - pos)  # its length was sound: skip just it
            except Exception:  # noqa: BLE001 - a garbled record: resynchronise below
                bad = True
            else:
                pos = end
                continue
            if not bad:
                pos = end
                continue
        nxt = _next_chunk(f, raw, pos + 1, size)
        if nxt is None:
            break  # the cut: nothing intact follows
        raw.damaged(pos, f"unreadable record (opcode {opcode:#x}, length {length})", nxt - pos)
        pos = nxt
    return raw


# --- decoding ---------------------------------------------------------------------------------
def _wanted(topic: str) -> bool:
    return message_table.reader_of(topic) is not None


class _Decoders:
    """One decoder per channel, from the first of ``mcap``'s decoder factories that has one."""

    def __init__(self, raw: _Raw, src: str) -> None:
        self.raw = raw
        self.src = src
        self.factories = (cdr.DecoderFactory(), Ros2DecoderFactory())
        self.cache: dict[int, object] = {}

    def _decoder_for(self, ch: Channel):
        schema = self.raw.schemas.get(ch.schema_id)
        for factory in self.factories:
            dec = factory.decoder_for(ch.message_encoding, schema)
            if dec is not None:
                return dec
        return None

    def decode(self, ch: Channel, msg: Message):
        dec = self.cache.get(ch.id)
        if dec is None:
            try:
                dec = self._decoder_for(ch)
            except Exception as err:  # noqa: BLE001
                raise InputError(self.src, f"bad schema: {err}", ch.topic) from None
            if dec is None:
                raise InputError(
                    self.src, f"cannot decode encoding '{ch.message_encoding}'", ch.topic
                )
            self.cache[ch.id] = dec
        try:
            return dec(msg.data)
        except Exception as err:  # noqa: BLE001 - truncated/garbled CDR
            raise InputError(
                self.src, f"undecodable message at log time {msg.log_time}: {err}", ch.topic
            ) from None


def _check_ours(raw: _Raw, src: str) -> dict[str, str]:
    meta = raw.metadata.get(METADATA_NAME, {})
    if meta.get("producer") != PRODUCER:
        if raw.truncated and raw.header is not None and not raw.metadata:
            raise InputError(src, "the recording is cut short before its metadata; nothing to read")
        found = meta.get("producer") or next(
            (m.get("producer") for m in raw.metadata.values() if "producer" in m), None
        )
        lib = raw.header.library if raw.header is not None else "?"
        raise InputError(
            src,
            f"not an rctag-robot recording (no '{METADATA_NAME}' metadata with producer "
            f"'{PRODUCER}'; producer: {found or 'none'}, library: {lib or 'none'})",
        )
    for ch in raw.channels.values():
        exp = message_table.expected_schema(ch.topic)
        if exp is None:
            continue
        schema = raw.schemas.get(ch.schema_id)
        name = schema.name if schema is not None else ""
        if name != exp or ch.message_encoding != "cdr":
            raise InputError(
                src, f"topic has type '{name}' ({ch.message_encoding}), expected '{exp}'", ch.topic
            )
    return meta


def read_recording(
    path: str | Path, include_images: bool = True, limits: ReadLimits | None = None
) -> Recording:
    """Read an rctag-robot recording (complete or crash-truncated) into our message
    dataclasses, in the order they were published (:meth:`Recording.by_time` sorts them by
    run time).  ``path`` is the ``.mcap`` or the rosbag2 bag folder holding it.

    ``include_images=False`` skips the JPEG payloads (``CameraFrame`` messages are then not
    returned), which is what a replay without ``--redetect`` wants.  ``limits`` bound what the
    file can make the reader do (default: :meth:`ReadLimits.from_env`).
    """
    from runtime.recording.rosbag2 import resolve_recording

    given = Path(path)
    path = resolve_recording(given)
    src = str(given)
    limits = ReadLimits.from_env() if limits is None else limits
    from plumbing.yaml_input import check_regular_file

    check_regular_file(path, "recording")  # not found / a directory / a device: one line
    size = path.stat().st_size
    if size > MAX_FILE_BYTES:
        raise InputError(src, f"file is {size} bytes (limit {MAX_FILE_BYTES})")
    if include_images and size > MAX_IN_MEMORY_BYTES:
        # everything is decoded into memory: hours of 5 × 30 fps video would not fit
        raise InputError(
            src,
            f"file is {size / 2**30:.1f} GiB: too large to load with its images "
            f"(limit {MAX_IN_MEMORY_BYTES / 2**30:.0f} GiB); read it with include_images=False",
        )

    def wanted(topic: str) -> bool:
        return message_table.reader_of(topic, include_images) is not None

    try:
        f = open(path, "rb")  # noqa: SIM115 - closed below
    except OSError as err:
        raise InputError(src, f"recording file cannot be opened: {err.strerror}") from None
    with f:
        if f.read(len(MAGIC)) != MAGIC:
            raise InputError(src, "not an MCAP file (bad magic bytes)")
        f.seek(0)
        raw = _read_indexed(f, _Raw(src, limits), size, wanted)
        if raw is None:
            raw = _read_linear(f, _Raw(src, limits), size, wanted)
    if raw.header is None:
        raise InputError(src, "not a readable MCAP file (no header record)")
    meta = _check_ours(raw, src)
    origin = metadata_int(
        meta.get("time_origin_ns", "0"), src, "metadata.rctag.time_origin_ns", 0, 2**63 - 1
    )
    seed_text = meta.get("seed", "")
    seed = (
        None
        if seed_text == ""
        else metadata_int(seed_text, src, "metadata.rctag.seed", 0, MAX_SEED)
    )
    try:
        messages = _convert(raw, _Decoders(raw, src), origin)
    except (AttributeError, TypeError, KeyError, IndexError, ValueError, RecursionError) as err:
        # A schema damaged inside a chunk without CRC can still parse, as another message
        # type: its decoded fields then don't match what this reader maps (a covariance that is
        # not 3 × 3, a JSON detail nested 100,000 deep, ...).
        raise InputError(
            src, f"a message does not match the recording's own schema ({type(err).__name__})"
        ) from None
    return Recording(
        path=given,
        messages=messages,
        attachments=raw.attachments,
        metadata=meta,
        topic_counts=dict(sorted(raw.topic_counts.items())),
        truncated=raw.truncated,
        complete_chunks=raw.complete_chunks,
        time_origin_ns=origin,
        profile=raw.header.profile,
        other_metadata={k: v for k, v in raw.metadata.items() if k != METADATA_NAME},
        damaged_chunks=raw.damaged_chunks,
        skipped_bytes=raw.skipped_bytes,
        damage=list(raw.damage),
        damaged_attachments=dict(raw.damaged_attachments),
        damaged_attachment_data=dict(raw.damaged_data),
        seed=seed,
        file_path=path,
    )


def _convert(raw: _Raw, dec: _Decoders, origin: int) -> list:
    """Each wanted message through its kind's ``from_ros``, in file order; what a kind can only
    build once the whole file is read (:class:`Later`) is built at the end, in its place."""
    ctx = ReadContext(origin)
    out: list = []
    routes: dict[int, tuple | None] = {}  # per channel, looked up once
    for ch, msg in raw.messages:
        route = routes.get(ch.id, False)
        if route is False:
            route = routes[ch.id] = message_table.reader_of(ch.topic)
        if route is None:
            continue
        kind, topic, params = route
        m = kind.from_ros(ctx, topic, params, msg, dec.decode(ch, msg))
        if m is not None:
            out.append(m)
    return [m.make() if isinstance(m, Later) else m for m in out]


__all__ = ["Recording", "read_recording"]
