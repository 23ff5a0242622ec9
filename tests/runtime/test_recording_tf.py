"""/tf in the recording: no frame pair ever repeats a stamp (tf2's TF_REPEATED_DATA)."""

from __future__ import annotations

import asyncio
from collections import defaultdict

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from placement.placement_file import load_placement
from runtime.messages import FilterEstimate, Odometry
from runtime.pipeline.session import RunOptions, run_session
from runtime.pipeline.short_site import write_short_site
from runtime.recording import McapRecorder, synthetic
from runtime.robot_config import default_robot_config


def tf_stamps(path) -> dict[tuple[str, str], list[tuple[int, tuple]]]:
    """Every /tf transform: (parent, child) -> [(stamp ns, (x, y, qz)), ...] in file order."""
    out: dict[tuple[str, str], list[tuple[int, tuple]]] = defaultdict(list)
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _, _, _, ros in reader.iter_decoded_messages(topics=["/tf"]):
            for tf in ros.transforms:
                st = tf.header.stamp.sec * 1_000_000_000 + tf.header.stamp.nanosec
                v = tf.transform
                out[(tf.header.frame_id, tf.child_frame_id)].append(
                    (st, (v.translation.x, v.translation.y, v.rotation.z))
                )
    return out


def repeated(stamps: dict) -> dict:
    counts = {pair: len(v) - len({s for s, _ in v}) for pair, v in stamps.items()}
    return {pair: n for pair, n in counts.items() if n}


def test_two_odometries_and_estimates_at_one_time_give_one_transform_each(tmp_path):
    site, placement = synthetic.make_site(tmp_path / "site")
    rec = McapRecorder(tmp_path / "r.mcap", site, placement, time_origin_ns=0)
    est = dict(cov=np.eye(3) * 0.01, ess=100.0, spread=0.1)
    msgs = [
        Odometry(1.0, 0.10, 0.0, 0.0, 0.10, 0.0, "gyro"),
        FilterEstimate(1.0, "thesis", np.array([1.0, 1.0, 0.0]), **est),
        # a bump: the fuser's catch-up odometry and a second estimate at the same run time
        Odometry(1.0, 0.12, 0.0, 0.0, 0.02, 0.0, "gyro"),
        FilterEstimate(1.0, "thesis", np.array([1.05, 1.0, 0.0]), **est),
        Odometry(1.015, 0.13, 0.0, 0.0, 0.01, 0.0, "gyro"),
        FilterEstimate(1.5, "thesis", np.array([1.1, 1.0, 0.0]), **est),
    ]
    for m in msgs:
        rec.handle(m)
    rec.close()
    stamps = tf_stamps(tmp_path / "r.mcap")
    assert repeated(stamps) == {}
    odom = stamps[("odom", "base_link")]
    assert [s for s, _ in odom] == [1_000_000_000, 1_015_000_000]
    assert odom[0][1][0] == pytest.approx(0.12)  # the latest value at that stamp wins
    assert len(stamps[("map", "odom")]) == 2


def test_a_recorded_run_with_bumps_repeats_no_tf_stamp(tmp_path):
    # the second waypoint sits against the corridor's end wall: the robot bumps into it
    placement = write_short_site(tmp_path / "site", route_x=(0.8, 4.05))
    mcap = tmp_path / "run.mcap"
    opts = RunOptions(
        placement=load_placement(placement),
        robot=default_robot_config(),
        seed=0,
        rerun="off",
        handle_signals=False,
        max_sim_s=300.0,
        mcap_path=mcap,
        record_frames=False,
    )
    rep = asyncio.run(run_session(opts))
    assert rep.outcome.bumps >= 1
    stamps = tf_stamps(mcap)
    assert len(stamps[("odom", "base_link")]) > 100 and len(stamps[("map", "odom")]) > 5
    assert repeated(stamps) == {}
