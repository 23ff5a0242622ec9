"""Hostile recordings: attached YAML bombs, escaping references, bad paths and arguments.

A recording's attachments are untrusted (a recording is a file someone hands you).  Every
failure is one line naming the recording (and the attachment), exit status 2, no output file.
"""

from __future__ import annotations

import os
import re

import pytest

from codec.errors import InputError
from runtime.bus import Bus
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
    rec = McapRecorder(path, Bus(), site, placement, attachments=attachments)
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
