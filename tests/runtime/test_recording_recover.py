"""A robot-run killed with kill -9, recovered into a complete, indexed MCAP: mcap's indexed
reader, rosbags and ``rerun mcap convert`` read every message that was on disk before the cut.
"""

from __future__ import annotations

import contextlib
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from mcap.reader import make_reader

from plumbing.errors import InputError
from runtime.recording import read_recording
from runtime.recording.recover import find_cut_recordings, is_cut, recover

ROOT = Path(__file__).resolve().parents[2]
RERUN = Path(sys.executable).parent / "rerun"
STATUS = re.compile(rb"sim +([0-9.]+) s")


def _killed_run(out: Path, name: str) -> Path:
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "runtime.cli.run",
            "--placement",
            "cd.yaml",
            "--out",
            str(out),
            "--name",
            name,
            "--seed",
            "2",
            "--rerun",
            "off",
            "--status-every",
            "0.5",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        start_new_session=True,  # kill -9 takes the run and its recording process at once
        cwd=ROOT,
    )
    try:
        os.set_blocking(proc.stderr.fileno(), False)
        buf, deadline = b"", time.monotonic() + 240
        while time.monotonic() < deadline:
            assert proc.poll() is None, proc.stderr.read()
            buf += proc.stderr.read() or b""
            found = STATUS.findall(buf)
            if found and float(found[-1]) >= 8.0:
                break
            time.sleep(0.1)
        else:
            raise AssertionError(buf[-400:].decode(errors="replace"))
        time.sleep(1.5)  # past a recorder flush
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=10)
    finally:
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(proc.pid, signal.SIGKILL)
    return out / name


@pytest.fixture(scope="module")
def killed(tmp_path_factory):
    out = tmp_path_factory.mktemp("runs")
    bag = _killed_run(out, "killed")
    return out, bag, read_recording(bag, include_images=False)


def test_the_killed_run_is_a_cut_bag_that_robot_run_points_at(killed, capsys):
    from runtime.cli.run import _point_at_cut_recordings

    out, bag, rec = killed
    assert (bag / "metadata.yaml").is_file() and is_cut(bag / "killed_0.mcap")
    assert rec.truncated and rec.message_count > 1000
    assert find_cut_recordings(out) == [bag]
    _point_at_cut_recordings(out, "next-run")
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [
        f"robot-run: {bag} is cut short (a killed run, or one still "
        f"recording); to make it whole: "
        f"robot-replay --recover {bag} -o {out / 'killed-recovered'}"
    ]
    # what the outside tools said before (mcap raises one of several types)
    with open(bag / "killed_0.mcap", "rb") as f, pytest.raises(Exception):  # noqa: B017, PT011
        make_reader(f).get_summary()


def test_recovered_file_opens_in_three_outside_readers(killed, tmp_path):
    from rosbags.highlevel import AnyReader

    from runtime.cli.replay import main as replay_main

    _out, bag, rec = killed
    fixed = tmp_path / "fixed.mcap"
    assert replay_main(["--recover", str(bag), "-o", str(fixed)]) == 0
    assert not is_cut(fixed)
    want = rec.topic_counts  # every message read from the cut file, every topic
    with open(fixed, "rb") as f:
        reader = make_reader(f)  # the indexed (seeking) reader
        summary = reader.get_summary()
        assert summary is not None and summary.chunk_indexes
        got: dict[str, int] = {}
        for _schema, ch, _msg in reader.iter_messages():
            got[ch.topic] = got.get(ch.topic, 0) + 1
        assert {a.name for a in reader.iter_attachments()} >= {"placement.yaml", "site.yaml"}
        assert {m.name for m in reader.iter_metadata()} >= {"rctag"}
    assert got == want
    with AnyReader([fixed]) as r:
        n = 0
        for conn, _t, raw in r.messages():
            r.deserialize(raw, conn.msgtype)
            n += 1
    assert n == sum(want.values())
    rrd = tmp_path / "fixed.rrd"
    res = subprocess.run(
        [str(RERUN), "mcap", "convert", str(fixed), "-o", str(rrd)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert res.returncode == 0 and "Failed" not in res.stderr, res.stderr
    import rerun.chunk as rc

    paths = set(rc.RrdReader(rrd).store().schema().entity_paths())
    assert any(p.startswith("/odom") for p in paths), sorted(paths)[:20]
    again = read_recording(fixed, include_images=False)
    assert not again.truncated and again.topic_counts == want
    assert again.attachments == rec.attachments and again.metadata == rec.metadata


def test_recover_into_a_bag_folder_opens_in_rosbags_folder_mode(killed, tmp_path):
    from rosbags.highlevel import AnyReader

    _out, bag, rec = killed
    fixed = tmp_path / "fixed-run"
    info = recover(bag, fixed)
    assert info["was_cut"] and info["messages"] == rec.message_count
    with AnyReader([fixed]) as r:
        assert r.message_count == rec.message_count
        assert sum(1 for _ in r.messages()) == rec.message_count


def test_recover_refuses_bad_outputs_and_leaves_nothing(killed, tmp_path, capsys):
    from runtime.cli.replay import main as replay_main

    _out, bag, _rec = killed
    (tmp_path / "full").mkdir()
    (tmp_path / "full" / "x").write_text("keep")
    cases = [
        (["--recover", str(bag)], "--recover needs -o"),
        (["--recover", str(bag), "-o", str(bag / "killed_0.mcap")], "overwrite the recording"),
        (["--recover", str(bag), "-o", str(tmp_path / "full")], "exists"),
        (["--recover", str(bag), "-o", str(tmp_path / "y.mcap"), "--filter", "kld"], "takes no"),
    ]
    before = sorted(p.name for p in tmp_path.iterdir())
    for argv, words in cases:
        assert replay_main(argv) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and words in err[0], err
    assert sorted(p.name for p in tmp_path.iterdir()) == before
    with pytest.raises(InputError, match="not an MCAP"):
        (tmp_path / "t.mcap").write_text("text")
        recover(tmp_path / "t.mcap", tmp_path / "o.mcap")
    assert not (tmp_path / "o.mcap").exists()
