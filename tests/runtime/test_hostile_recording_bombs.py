"""Decompression bombs, message floods and damaged chunks: the reader's work is bounded by
what a real run produces, and one damaged chunk never loses the intact chunks after it.

The bombs are hand-built MCAP records (a chunk that claims 100 bytes and holds 13 MB, three
honest 1 GiB zstd chunks); they are read in a child process whose peak memory is checked.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from collections import Counter
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from mcap.data_stream import RecordBuilder
from mcap.reader import make_reader
from mcap.records import Chunk, DataEnd, Header, Metadata
from mcap.stream_reader import breakup_chunk

from plumbing.errors import InputError
from runtime.messages import NavEvent
from runtime.recording import McapRecorder, read_recording, synthetic
from runtime.recording.kinds.nav_event import NAV_EVENTS, nav_event
from runtime.recording.limits import ENV_CHUNK, ENV_RATE, ENV_TOTAL

ROOT = Path(__file__).resolve().parents[2]
SAMPLE = ROOT / "recordings" / "sample" / "ecs-cd-s0.mcap"
MAGIC = b"\x89MCAP0\r\n"
OURS = {"producer": "rctag-robot", "time_origin_ns": "0"}


def _mcap(path: Path, chunks: list[Chunk]) -> Path:
    b = RecordBuilder()
    b.write(MAGIC)
    Header(profile="ros2", library="hostile").write(b)
    Metadata(name="rctag", metadata=OURS).write(b)
    for c in chunks:
        c.write(b)
    DataEnd(0).write(b)
    path.write_bytes(b.end())  # no footer: the linear scan reads it
    return path


def _chunk(size: int, compression: str, data: bytes) -> Chunk:
    return Chunk(
        message_start_time=0,
        message_end_time=0,
        uncompressed_size=size,
        uncompressed_crc=0,
        compression=compression,
        data=data,
    )


def _lz4_liar(path: Path) -> Path:
    import lz4.frame

    data = lz4.frame.compress(b"\0" * 13_000_000)
    return _mcap(path, [_chunk(100, "lz4", data)])


def _zstd_gib(path: Path, n: int = 3) -> Path:
    import zstandard

    z = zstandard.ZstdCompressor(level=1).compressobj(size=2**30)
    block = b"\0" * 2**24
    data = b"".join(z.compress(block) for _ in range(64)) + z.flush()
    return _mcap(path, [_chunk(2**30, "zstd", data) for _ in range(n)])


PEAK_SCRIPT = """
import json, resource, sys
from plumbing.errors import InputError
from runtime.recording import read_recording
# read an honest recording first: whatever it loads lazily (a cold numba cache compiles
# kernels, hundreds of MiB on a fresh clone) is in the baseline, not charged to the bombs
read_recording(sys.argv[1])
base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
out = {"base_mib": base}
for p in sys.argv[2:]:
    try:
        r = read_recording(p)
        out[p] = {"damaged": r.damaged_chunks, "messages": r.message_count, "why": r.damage}
    except InputError as err:
        out[p] = {"error": str(err)}
out["peak_mib"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
print(json.dumps(out))
"""


def test_decompression_bombs_stay_small(tmp_path):
    """13 MB of lz4 claiming 100 bytes reached 1.7 GB; three honest 1 GiB zstd chunks 4.2 GB.
    Now the liar is a damaged chunk (decompression stops at the claimed size) and the giants
    are skipped unread (over the per-chunk limit, which the report names)."""
    files = [_lz4_liar(tmp_path / "liar.mcap"), _zstd_gib(tmp_path / "gib.mcap")]
    res = subprocess.run(
        [sys.executable, "-c", PEAK_SCRIPT, str(SAMPLE), *map(str, files)],
        capture_output=True,
        text=True,
        cwd=ROOT,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
        timeout=300,
        check=True,
    )
    out = json.loads(res.stdout)
    liar, gib = out[str(files[0])], out[str(files[1])]
    assert liar["damaged"] == 1 and "uncompressed size mismatch" in liar["why"][0], liar
    assert gib["damaged"] == 3 and all(ENV_CHUNK in w for w in gib["why"]), gib
    # the bombs reached 1.7-4.5 GB; now reading them adds little to what an honest file needs
    assert out["peak_mib"] - out["base_mib"] < 450, out


def test_limits_come_from_the_environment(tmp_path, monkeypatch):
    path = tmp_path / "r.mcap"
    site, placement = synthetic.make_site(tmp_path / "site")
    rec = McapRecorder(path, site, placement)
    for m in synthetic.messages(2.0, cameras=1, n_particles=10):
        rec.handle(m)
    rec.close()
    full = read_recording(path)
    monkeypatch.setenv(ENV_CHUNK, "0.001")  # 1 KiB: every chunk but the tiniest is skipped
    small = read_recording(path)
    assert small.damaged_chunks >= 2 and small.message_count < full.message_count
    assert ENV_CHUNK in small.integrity_note()
    monkeypatch.setenv(ENV_CHUNK, "128")
    monkeypatch.setenv(ENV_TOTAL, "0.000001")
    with pytest.raises(InputError, match=f"set {ENV_TOTAL} to raise"):
        read_recording(path)
    monkeypatch.setenv(ENV_TOTAL, "many")
    with pytest.raises(InputError, match=rf"^\${ENV_TOTAL}: expected a positive number"):
        read_recording(path)


def _flood(path: Path, world, n: int) -> Path:
    """``n`` tiny /nav_events within one second of run time (the 3,000,000-event case, scaled)."""
    site, placement = world
    rec = McapRecorder(path, site, placement, time_origin_ns=0, flush_period_s=1e9)
    ev = NavEvent(0.5, "predict", 0, {"d_lin": 0.0, "d_ang": 0.0, "source": "gyro"})
    rec.write(NAV_EVENTS, nav_event(ev, 5 * 10**8), 5 * 10**8)
    cid, enc = rec.declare(NAV_EVENTS)
    data = enc(nav_event(ev, 5 * 10**8))
    for i in range(n):
        rec._w.add_message(cid, 5 * 10**8 + i, data, 5 * 10**8 + i, i)
    rec.close()
    return path


@pytest.fixture(scope="module")
def world(tmp_path_factory):
    return synthetic.make_site(tmp_path_factory.mktemp("site"))


def test_a_message_flood_is_refused_by_the_recordings_own_duration(tmp_path, world):
    path = _flood(tmp_path / "flood.mcap", world, 200_000)
    with pytest.raises(InputError) as info:  # complete: the index's counts refuse it up front
        read_recording(path)
    msg = str(info.value)
    assert "/nav_events" in msg and "the index lists 200001 messages" in msg and ENV_RATE in msg
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(path.read_bytes()[:-100])  # no summary: the scan counts as it goes
    with pytest.raises(InputError, match=r"/nav_events: \d+ messages in 0\.5 s of recording"):
        read_recording(cut)


def _chunked(path: Path, world, seconds: float = 6.0) -> Path:
    """A complete, indexed recording; the recorder closes a chunk per second of run time."""
    site, placement = world
    rec = McapRecorder(path, site, placement, time_origin_ns=0)
    for m in synthetic.messages(seconds, cameras=2, n_particles=30):
        rec.handle(m)
    rec.close()
    return path


@pytest.fixture(scope="module")
def chunked(tmp_path_factory, world):
    path = _chunked(tmp_path_factory.mktemp("chunked") / "c.mcap", world)
    with open(path, "rb") as f:
        s = make_reader(f).get_summary()
    idx = sorted(s.chunk_indexes, key=lambda c: c.chunk_start_offset)
    return path, idx, read_recording(path)


def test_recorder_closes_a_chunk_per_second_of_run_time(chunked):
    """A simulated run is faster than the wall clock: chunks still span at most ~1 s of it."""
    _, idx, full = chunked
    # each chunk ends at most ~1 s of run time after the one before (a message may carry an
    # earlier stamp, e.g. a /tf written one step late, so spans are not the measure)
    ends = [c.message_end_time / 1e9 for c in idx]
    steps = [b - a for a, b in zip(ends, ends[1:])]
    assert len(idx) >= 6 and max(steps) < 1.01, ends


def _messages_in(path: Path, c) -> int:
    with open(path, "rb") as f:
        f.seek(c.chunk_start_offset + 9)
        from mcap.data_stream import ReadDataStream

        chunk = Chunk.read(ReadDataStream(f))
    return sum(1 for r in breakup_chunk(chunk) if type(r).__name__ == "Message")


def _flip(path: Path, dst: Path, at: int) -> Path:
    data = bytearray(path.read_bytes())
    data[at] ^= 0x10
    dst.write_bytes(bytes(data))
    return dst


@pytest.mark.parametrize("indexed", [True, False])
@pytest.mark.parametrize("where", ["data", "length"])
def test_one_damaged_chunk_keeps_the_chunks_after_it(tmp_path, chunked, indexed, where):
    """A flipped bit in chunk 2 of a complete file dropped every chunk after it.  Now: with
    the index the damaged chunk is skipped; without (the summary cut off) the scan skips it
    when its length is sound and resynchronises on the next chunk when it is not."""
    path, idx, full = chunked
    c = idx[2]
    at = c.chunk_start_offset + (c.chunk_length // 2 if where == "data" else 5)
    bad = _flip(path, tmp_path / "bad.mcap", at)
    if not indexed:
        first_summary = max(x.chunk_start_offset + x.chunk_length for x in idx)
        bad.write_bytes(bad.read_bytes()[: first_summary + 64])  # the footer and index gone
    r = read_recording(bad)
    if indexed and where == "length":  # the index knows the length: nothing is damaged
        assert r.damaged_chunks == 0 and r.message_count == full.message_count
        return
    lost = _messages_in(path, c)
    assert r.damaged_chunks == 1 and r.skipped_bytes >= c.chunk_length - 64
    assert r.message_count == full.message_count - lost
    assert r.end_t == full.end_t  # the last chunk is there
    assert "1 damaged chunk(s) skipped" in r.integrity_note()
    kept = Counter((type(m).__name__, m.t) for m in r.messages)
    assert not Counter((type(m).__name__, m.t) for m in full.messages if m.t > 3.5) - kept


@settings(max_examples=25, deadline=None, database=None, derandomize=True)
@given(st.data())
def test_random_flips_never_lose_intact_later_chunks(tmp_path_factory, chunked, data):
    """Over random flips anywhere in chunk 2 (the issue: 39 of 50 lost the chunks after it)."""
    path, idx, full = chunked
    c = idx[2]
    at = data.draw(st.integers(c.chunk_start_offset, c.chunk_start_offset + c.chunk_length - 1))
    bad = _flip(path, tmp_path_factory.mktemp("f") / "f.mcap", at)
    r = read_recording(bad)
    later = Counter((type(m).__name__, m.t) for m in full.messages if m.t > 3.5)
    assert not later - Counter((type(m).__name__, m.t) for m in r.messages)
    assert r.damaged_chunks <= 1


def test_a_flood_of_channel_records_is_refused(tmp_path):
    """Channel definitions cost memory too: 5000 of them (a run has about 40) in one chunk."""
    from mcap.records import Channel

    b = RecordBuilder()
    for i in range(5000):
        Channel(id=i + 1, topic=f"/t{i}", message_encoding="cdr", schema_id=0, metadata={}).write(b)
    data = b.end()
    path = _mcap(tmp_path / "channels.mcap", [_chunk(len(data), "", data)])
    with pytest.raises(InputError, match="more than 4096 channels"):
        read_recording(path)


def test_a_lying_attachment_index_reads_nothing_big(tmp_path, chunked):
    """An attachment index entry claiming a multi-gigabyte record is a damaged attachment."""
    import struct as st_

    path, _idx, full = chunked
    data = bytearray(path.read_bytes())
    with open(path, "rb") as f:
        s = make_reader(f).get_summary()
    a = next(x for x in s.attachment_indexes if x.name == "site.yaml")
    # the AttachmentIndex record: opcode 0x0A, length, offset, length, ... — find it by offset
    needle = st_.pack("<QQ", a.offset, a.length)
    at = data.rindex(needle)
    data[at + 8 : at + 16] = st_.pack("<Q", 5 * 2**30)
    bad = tmp_path / "lying.mcap"
    bad.write_bytes(bytes(data))
    r = read_recording(bad)
    assert r.damaged_attachments == {"site.yaml": "the index points to no attachment record"}
    assert r.message_count == full.message_count
