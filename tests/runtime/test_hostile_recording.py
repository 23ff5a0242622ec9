"""Hostile recordings: attached YAML bombs, escaping references, bad paths and arguments.

A recording's attachments are untrusted (a recording is a file someone hands you).  Every
failure is one line naming the recording (and the attachment), exit status 2, no output file.
"""

from __future__ import annotations

import os
import re
import struct
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from plumbing.errors import InputError
from runtime.recording import McapRecorder, load_run_context, read_recording, synthetic

BOMB = "a: &a [x, x, x, x, x, x, x, x, x]\n" + "".join(
    f"{c}: &{c} [*{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}]\n"
    for p, c in zip("abcdefgh", "bcdefghi")
)
DEEP = "site: site.yaml\nmarkers: " + "[" * 5000 + "]" * 5000 + "\n"


@pytest.fixture(scope="module")
def world(tmp_path_factory):
    return synthetic.make_site(tmp_path_factory.mktemp("site"))


def _record(path, world, attachments: dict[str, bytes]):
    site, placement = world
    rec = McapRecorder(path, site, placement, attachments=attachments)
    for m in synthetic.messages(0.5, n_particles=20):
        rec.handle(m)
    rec.close()
    return path


@pytest.mark.parametrize(
    "name, text, words",
    [
        ("placement.yaml", BOMB, "expand to more than"),
        ("placement.yaml", DEEP, "flow level|nests deeper"),
        ("site.yaml", BOMB, "expand to more than"),
        ("robot.yaml", BOMB, "expand to more than"),
        ("filter.yaml", DEEP, "flow level|nests deeper"),
        ("robot.yaml", "n: 1" + "0" * 5000 + "\nx: !!timestamp 2020-13-45\n", "malformed YAML"),
        ("placement.yaml", "site: /etc/passwd\nmarkers: []\n", "must refer to the 'site.yaml'"),
        ("site.yaml", "map: ../../x.yaml\n", "must refer to the 'map.yaml'"),
        ("placement.yaml", "site: site.yaml\nmarkers: [{id: 1, x: nan}]\n", "markers.0"),
        ("filter.yaml", "\xff\xfe", "not UTF-8"),
    ],
)
def test_hostile_attachment_is_one_line_naming_the_recording(tmp_path, world, name, text, words):
    data = text.encode("latin-1") if name == "filter.yaml" and "\xff" in text else text.encode()
    path = _record(tmp_path / "r.mcap", world, {name: data})
    rec = read_recording(path, include_images=False)
    with pytest.raises(InputError) as info:
        load_run_context(rec, tmp_path / "ctx")
    msg = str(info.value)
    assert len(msg.splitlines()) == 1 and msg.startswith(str(path)), msg
    # libyaml refuses deep flow nesting itself; the pure-Python parser meets our depth bound
    assert f"attachments.{name}" in msg and re.search(words, msg), msg


def test_to_rrd_refuses_bad_outputs_and_leaves_no_file(tmp_path, world, capsys):
    from runtime.recording.to_rrd import main

    path = _record(tmp_path / "r.mcap", world, {})
    (tmp_path / "dir.rrd").mkdir()
    os.mkfifo(tmp_path / "fifo.rrd")  # a device stand-in: never /dev/null (tests may run as root)
    cases = [
        (["-o", str(tmp_path / "dir.rrd")], "is a directory"),
        (["-o", str(tmp_path / "fifo.rrd")], "not a regular file"),
        (["-o", str(tmp_path / "no" / "x.rrd")], "does not exist"),
        (["-o", str(path)], "replace the recording itself"),
    ]
    before = sorted(p.name for p in tmp_path.iterdir())
    for extra, words in cases:
        assert main([str(path), *extra]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert words in err[-1] and "Traceback" not in "\n".join(err), err
    assert sorted(p.name for p in tmp_path.iterdir()) == before
    bomb = _record(tmp_path / "bomb.mcap", world, {"placement.yaml": BOMB.encode()})
    assert main([str(bomb), "-o", str(tmp_path / "b.rrd")]) == 2
    assert "expand to more than" in capsys.readouterr().err
    assert not any(p.name.startswith((".b.rrd", "b.rrd")) for p in tmp_path.iterdir())


@pytest.mark.parametrize("kind", ["missing", "dir", "fifo", "empty", "text"])
def test_summary_and_to_rrd_reject_non_recordings(tmp_path, capsys, kind):
    from runtime.recording import summary, to_rrd

    p = tmp_path / "x.mcap"
    if kind == "dir":
        p.mkdir()
    elif kind == "fifo":
        os.mkfifo(p)
    elif kind == "empty":
        p.write_bytes(b"")
    elif kind == "text":
        p.write_text("hello\nworld\n")
    for mod in (summary, to_rrd):
        assert mod.main([str(p)]) == 2
        err = capsys.readouterr().err
        assert len(err.splitlines()) == 1 and err.startswith(str(p)), err
    assert sorted(q.name for q in tmp_path.iterdir()) == ([] if kind == "missing" else ["x.mcap"])


@pytest.mark.parametrize(
    "module, argv",
    [
        ("summary", ["--bogus"]),
        ("to_rrd", []),
        ("bench", ["--seconds", "nan"]),
        ("bench", ["--seconds", "0"]),
        ("bench", ["--repeat", "0"]),
    ],
)
def test_bad_arguments_are_one_line_exit_2(capsys, module, argv):
    import importlib

    mod = importlib.import_module(f"runtime.recording.{module}")
    with pytest.raises(SystemExit) as stop:
        mod.main(argv)
    err = capsys.readouterr().err
    assert stop.value.code == 2 and len(err.splitlines()) == 1, err


def _chunk_payloads(data: bytearray) -> list[tuple[int, int]]:
    """(start, end) of each top-level Chunk's records, with the chunk CRC zeroed (MCAP: 0 means
    "not computed"), so flipped bytes reach the record loop and the CDR decoders instead of
    being caught by the CRC check the existing fuzz already exercises."""
    pos, spans = 8, []
    while pos + 9 <= len(data):
        op, length = struct.unpack_from("<BQ", data, pos)
        body = pos + 9
        if op == 0x06:  # Chunk: start, end, uncompressed size, CRC, compression, records
            crc_at = body + 24
            data[crc_at : crc_at + 4] = b"\0\0\0\0"
            (clen,) = struct.unpack_from("<I", data, crc_at + 4)
            rec_len_at = crc_at + 8 + clen
            (rlen,) = struct.unpack_from("<Q", data, rec_len_at)
            spans.append((rec_len_at + 8, rec_len_at + 8 + rlen))
        pos = body + length
    return spans


# A recording committed once (made by ``_plain_bytes`` at commit 3ec8bfa): the fuzz below also
# runs on these fixed bytes, so what it covers does not change with each commit's recording
# (the fresh one embeds the software version and the site's paths).
COMMITTED = Path(__file__).parent / "data" / "plain_recording.mcap"


def _plain_bytes(path: Path, world) -> bytes:
    """An uncompressed recording with the chunk CRCs zeroed (see :func:`_chunk_payloads`)."""
    site, placement = world
    # A fixed time origin: the same bytes every run, so the derandomized fuzz is repeatable.
    rec = McapRecorder(
        path, site, placement, compression="none", time_origin_ns=1_700_000_000_000_000_000
    )
    for m in synthetic.messages(1.5, cameras=1, n_particles=30):
        rec.handle(m)
    rec.close()
    data = bytearray(path.read_bytes())
    _chunk_payloads(data)
    return bytes(data)


@pytest.fixture(scope="module", params=["fresh", "committed"])
def plain_recording(request, tmp_path_factory, world):
    path = tmp_path_factory.mktemp("plain") / "p.mcap"
    if request.param == "fresh":
        path.write_bytes(_plain_bytes(path, world))
    else:
        path.write_bytes(COMMITTED.read_bytes())
    data = bytearray(path.read_bytes())
    spans = _chunk_payloads(data)
    assert bytes(data) == path.read_bytes()  # its CRCs are zeroed already
    assert spans and sum(b - a for a, b in spans) > 10_000
    n_full = len(read_recording(path).messages)
    assert n_full > 100  # the committed file still reads whole with this reader
    return path, spans, n_full  # a path, not the bytes: hypothesis prints its arguments


@settings(max_examples=60, deadline=None, database=None, derandomize=True)
@given(st.data())
def test_garbled_message_payloads_decode_or_fail_in_one_line(
    tmp_path_factory, plain_recording, data
):
    """Flipped bytes inside uncompressed, un-CRC'd chunks: the record loop and the CDR decoders
    see hostile lengths and values.  A recording (maybe shorter) or one InputError line."""
    source, spans, n_full = plain_recording
    buf = bytearray(source.read_bytes())
    a, b = data.draw(st.sampled_from(spans))
    # half the flips near the chunk start, where its schema and channel records are
    where = st.integers(a, min(b - 1, a + 3000)) | st.integers(a, b - 1)
    for _ in range(data.draw(st.integers(1, 8))):
        buf[data.draw(where)] = data.draw(st.integers(0, 255))
    path = tmp_path_factory.mktemp("g") / "g.mcap"
    path.write_bytes(bytes(buf))
    try:
        rec = read_recording(path)
    except InputError as err:
        assert len(str(err).splitlines()) == 1 and str(err).startswith(str(path))
    else:
        assert len(rec.messages) <= n_full


def test_summary_text_escapes_names_from_the_file(tmp_path, world, capsys):
    from runtime.recording import summary

    site, placement = world
    path = tmp_path / "r.mcap"
    rec = McapRecorder(
        path,
        site,
        placement,
        attachments={"evil\n\x1b[2J.yaml": b"a: 1\n"},
        metadata={"note\x1b]0;x\x07": "two\nlines"},
    )
    rec.close()
    assert summary.main([str(path)]) == 0
    out = capsys.readouterr().out
    assert "\x1b" not in out and "evil\\n\\x1b[2J.yaml" in out and "two\\nlines" in out
    assert all(line.startswith((str(path), "  ")) for line in out.splitlines())


if __name__ == "__main__":  # python tests/runtime/test_hostile_recording.py: remake COMMITTED
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        w = synthetic.make_site(Path(tmp) / "site")
        COMMITTED.parent.mkdir(exist_ok=True)
        COMMITTED.write_bytes(_plain_bytes(Path(tmp) / "p.mcap", w))
    print(COMMITTED, COMMITTED.stat().st_size, "bytes")
