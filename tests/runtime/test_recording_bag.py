"""The rosbag2 bag folder: ``<name>/metadata.yaml`` + ``<name>/<name>_0.mcap``, opened by rosbags
in folder mode, and accepted by every command that takes a recording."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from plumbing.errors import InputError
from runtime.recording import McapRecorder, read_recording, synthetic
from runtime.recording.rosbag2 import bag_paths, resolve_recording

BAG_INFO = "rosbag2_bagfile_information:"
SAMPLE = Path(__file__).resolve().parents[2] / "recordings" / "sample" / "ecs-cd-s0.mcap"


@pytest.fixture(scope="module")
def bag(tmp_path_factory):
    site, placement = synthetic.make_site(tmp_path_factory.mktemp("site"))
    out = tmp_path_factory.mktemp("runs")
    folder, mcap = bag_paths(out, "run-1")
    rec = McapRecorder(mcap, site, placement, metadata={"seed": 3})
    assert yaml.safe_load((folder / "metadata.yaml").read_text())  # there from the start
    for m in synthetic.messages(2.0, cameras=2, n_particles=20):
        rec.handle(m)
    stats = rec.close()
    return folder, mcap, stats


def test_the_bag_opens_in_rosbags_folder_mode_and_every_message_decodes(bag):
    from rosbags.highlevel import AnyReader

    folder, mcap, stats = bag
    meta = yaml.safe_load((folder / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["storage_identifier"] == "mcap" and meta["relative_file_paths"] == [mcap.name]
    counts = {
        t["topic_metadata"]["name"]: t["message_count"] for t in meta["topics_with_message_count"]
    }
    assert counts == stats["topics"] and meta["message_count"] == stats["messages"]
    types = {
        t["topic_metadata"]["name"]: t["topic_metadata"]["type"]
        for t in meta["topics_with_message_count"]
    }
    assert types["/odom"] == "nav_msgs/msg/Odometry"
    qos = yaml.safe_load(
        next(
            t
            for t in meta["topics_with_message_count"]
            if t["topic_metadata"]["name"] == "/tf_static"
        )["topic_metadata"]["offered_qos_profiles"]
    )
    assert qos[0]["durability"] == 1  # latched
    assert meta["duration"]["nanoseconds"] > 1.9e9
    with AnyReader([folder]) as r:
        assert r.message_count == stats["messages"]
        n = 0
        for conn, _t, raw in r.messages():
            r.deserialize(raw, conn.msgtype)
            n += 1
    assert n == stats["messages"]


def test_every_command_takes_the_bag_folder(bag, tmp_path, capsys):
    from runtime.recording import summary

    folder, mcap, stats = bag
    by_folder, by_file = read_recording(folder), read_recording(mcap)
    assert by_folder.message_count == by_file.message_count == stats["messages"]
    assert by_folder.path == folder and by_folder.seed == 3
    assert summary.main([str(folder), "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    # the summary's count is the sum of its per-topic counts (and the recorder's)
    assert s["messages"] == sum(s["topics"].values()) == stats["messages"]


def test_replay_and_compare_take_the_bag_folder(tmp_path, capsys):
    """The sample as a bag folder (its file moved into one, a metadata.yaml beside it)."""
    from placement.cli import main as place_main
    from runtime.cli.replay import main as replay_main
    from runtime.recording.rosbag2 import metadata_dict, write_metadata

    folder, mcap = bag_paths(tmp_path, "sample")
    folder.mkdir()
    mcap.write_bytes(SAMPLE.read_bytes())
    write_metadata(folder, metadata_dict(mcap.name, [], 0, 0))
    assert replay_main([str(folder), "-q", "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["recording"] == str(folder) and rep["filters"][0]["estimates"] > 0
    out = tmp_path / "rep"
    assert place_main(["compare", str(folder), "--sim-runs", "0", "-o", str(out), "-q"]) == 0


def test_to_rrd_counts_the_same_messages_as_the_summary(bag, tmp_path):
    folder, _mcap, stats = bag
    res = subprocess.run(
        [
            sys.executable,
            "-m",
            "runtime.recording.to_rrd",
            str(folder),
            "-o",
            str(tmp_path / "x.rrd"),
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert res.returncode == 0, res.stderr
    assert res.stderr.startswith(f"{stats['messages']} messages ("), res.stderr


@pytest.mark.parametrize(
    "text, words",
    [
        (None, "a folder without metadata.yaml"),
        ("rosbag2_bagfile_information: {storage_identifier: sqlite3}", "is not mcap"),
        (
            f"{BAG_INFO} {{storage_identifier: mcap, relative_file_paths: [../x.mcap]}}",
            "is not an .mcap file name",
        ),
        (
            f"{BAG_INFO} {{storage_identifier: mcap, relative_file_paths: [a.mcap, b.mcap]}}",
            "split bag",
        ),
        ("a: &a [x, x]\nb: [*a, *a, *a]\nrosbag2_bagfile_information: 7", "expected a mapping"),
    ],
)
def test_a_hostile_bag_folder_is_one_line(tmp_path, text, words):
    folder = tmp_path / "b"
    folder.mkdir()
    if text is not None:
        (folder / "metadata.yaml").write_text(text)
    with pytest.raises(InputError) as info:
        resolve_recording(folder)
    assert words in str(info.value) and len(str(info.value).splitlines()) == 1


def test_robot_run_lays_out_a_bag_with_the_rrd_and_summary_beside_it(tmp_path):
    from runtime.cli.run import build_parser, prepare

    args = build_parser().parse_args(
        ["--placement", "cd.yaml", "--out", str(tmp_path / "runs"), "--name", "r1"]
    )
    opts, name = prepare(args)
    assert name == "r1" and opts.mcap_path == tmp_path / "runs" / "r1" / "r1_0.mcap"
    assert opts.rrd_path == tmp_path / "runs" / "r1.rrd"
    assert args.summary_json == str(tmp_path / "runs" / "r1.summary.json")
    assert not (tmp_path / "runs").exists()  # nothing is written before the run
    (tmp_path / "runs").mkdir()
    (tmp_path / "runs" / "r1").write_text("a file where the bag goes")
    with pytest.raises(InputError, match="exists and is not a folder"):
        prepare(
            build_parser().parse_args(
                ["--placement", "cd.yaml", "--out", str(tmp_path / "runs"), "--name", "r1"]
            )
        )
