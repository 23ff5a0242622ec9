"""Hostile numbers and damaged attachments in a real recording: robot-replay and robot-place
compare give one line and exit 2, never a traceback, a hang or a wrong success.

Each case is the committed sample recording rewritten with one field changed (the run's start
event, a waypoint event, the seed metadata, the ground truth) or one attachment byte flipped.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest
from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer

from placement.cli import main as place_main
from runtime.cli.replay import main as replay_main
from runtime.recording import cdr, read_recording
from runtime.recording.context import load_run_context
from runtime.recording.geometry import quat_to_yaw
from runtime.recording.kinds.ros import pose2d

SAMPLE = Path(__file__).resolve().parents[2] / "recordings" / "sample" / "ecs-cd-s0.mcap"


def rewrite(dst: Path, *, meta=None, nav=None, truth=None) -> Path:
    """The sample, record for record, with ``meta(dict)``, ``nav(kind, waypoint, detail)`` →
    ``(waypoint, detail)`` and ``truth((x, y, theta))`` → pose applied."""
    from mcap_ros2.decoder import DecoderFactory

    dec = DecoderFactory()
    with open(SAMPLE, "rb") as f, open(dst, "wb") as out:
        r = make_reader(f)
        head = r.get_header()
        w = Writer(out, compression=CompressionType.LZ4)
        w.start(profile=head.profile, library=head.library)
        for md in r.iter_metadata():
            d = dict(md.metadata)
            w.add_metadata(md.name, meta(d) if meta and md.name == "rctag" else d)
        for a in r.iter_attachments():
            w.add_attachment(a.log_time, a.create_time, a.name, a.media_type, a.data)
        sids, cids, decoders = {}, {}, {}
        for schema, ch, msg in r.iter_messages(log_time_order=False):
            if schema.id not in sids:
                sids[schema.id] = w.register_schema(schema.name, schema.encoding, schema.data)
            if ch.id not in cids:
                cids[ch.id] = w.register_channel(ch.topic, "cdr", sids[schema.id], ch.metadata)
            data = msg.data
            if nav and ch.topic == "/nav_events" or truth and ch.topic == "/ground_truth":
                if ch.id not in decoders:
                    decoders[ch.id] = dec.decoder_for("cdr", schema)
                m = decoders[ch.id](data)
                stamp = {"sec": m.header.stamp.sec, "nanosec": m.header.stamp.nanosec}
                head_d = {"stamp": stamp, "frame_id": m.header.frame_id}
                if ch.topic == "/nav_events":
                    wp, detail = nav(m.kind, m.waypoint, json.loads(m.detail_json))
                    d = {
                        "header": head_d,
                        "t": m.t,
                        "kind": m.kind,
                        "waypoint": wp,
                        "detail_json": detail if isinstance(detail, str) else json.dumps(detail),
                    }
                else:
                    p = m.pose.position
                    d = {
                        "header": head_d,
                        "pose": pose2d(*truth((p.x, p.y, quat_to_yaw(m.pose.orientation)))),
                    }
                data = cdr.encoder(schema.name)(d)
            w.add_message(cids[ch.id], msg.log_time, data, msg.publish_time, msg.sequence)
        w.finish()
    return dst


def _start(detail_update):
    def nav(kind, wp, d):
        if kind == "start":
            d.update(detail_update)
        return wp, d

    return nav


def _first_waypoint(detail_update):
    seen = []

    def nav(kind, wp, d):
        if kind == "waypoint" and wp > 0 and not seen:
            seen.append(wp)
            d.update(detail_update)
        return wp, d

    return nav


def _one_line_exit_2(capsys, rc: int, path: Path, words: str) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2, err
    assert err and "Traceback" not in "\n".join(err), err
    last = err[-1]
    assert str(path) in last and words in last, last
    return last


def _compare(path: Path, tmp_path: Path, *extra: str) -> int:
    out = tmp_path / "rep"
    return place_main(["compare", str(path), "--sim-runs", "0", "-o", str(out), "-q", *extra])


@pytest.mark.parametrize(
    "name, kw, words",
    [
        ("wp-1e9", {"nav": _start({"waypoints": 1e9})}, "start at t="),
        ("wp-inf", {"nav": _start({"waypoints": math.inf})}, "waypoints: expected an integer"),
        ("wp-big-int", {"nav": _start({"waypoints": 10**9})}, "outside 1..14"),
        ("bumps-many", {"nav": _first_waypoint({"bumps": "many"})}, "bumps: expected an integer"),
        ("err-nan", {"nav": _first_waypoint({"error_m": math.nan})}, "error_m: expected a finite"),
        ("seed-sup2", {"meta": lambda d: {**d, "seed": "²"}}, "seed: expected an integer"),
        ("seed-5000", {"meta": lambda d: {**d, "seed": "9" * 5000}}, "seed: expected an integer"),
        ("seed-neg", {"meta": lambda d: {**d, "seed": "-7"}}, "seed: -7 is outside"),
        ("origin", {"meta": lambda d: {**d, "time_origin_ns": "1e9"}}, "time_origin_ns"),
    ],
)
def test_hostile_numbers_are_one_line_in_compare(tmp_path, capsys, name, kw, words):
    path = rewrite(tmp_path / f"{name}.mcap", **kw)
    last = _one_line_exit_2(capsys, _compare(path, tmp_path), path, words)
    assert len(last) < 400, last
    assert not (tmp_path / "rep" / "report.json").exists()


@pytest.mark.parametrize(
    "name, kw, words",
    [
        ("seed-sup2", {"meta": lambda d: {**d, "seed": "²"}}, "seed: expected an integer"),
        ("seed-5000", {"meta": lambda d: {**d, "seed": "9" * 5000}}, "seed: expected an integer"),
        ("seed-neg", {"meta": lambda d: {**d, "seed": "-7"}}, "seed: -7 is outside"),
        ("mode", {"meta": lambda d: {**d, "mode": "warp"}}, "unknown run mode"),
        ("truth-nan", {"truth": lambda p: (math.nan, p[1], p[2])}, "ground truth is not a finite"),
        (
            "predict-inf",
            {"nav": lambda k, wp, d: (wp, {**d, "d_lin": math.inf} if k == "predict" else d)},
            "d_lin: expected a finite number",
        ),
        (
            "deep-json",
            {"nav": lambda k, wp, d: (wp, "[" * 100_000 + "]" * 100_000 if k == "start" else d)},
            "does not match the recording's own schema (RecursionError)",
        ),
        (
            "wp-index",
            {"nav": lambda k, wp, d: (10**6 if k == "waypoint" else wp, d)},
            "waypoint: 1000000 is outside",
        ),
    ],
)
def test_hostile_numbers_are_one_line_in_replay(tmp_path, capsys, name, kw, words):
    path = rewrite(tmp_path / f"{name}.mcap", **kw)
    _one_line_exit_2(capsys, replay_main([str(path), "-q"]), path, words)


def test_the_rewrite_itself_keeps_the_recording_valid(tmp_path, capsys):
    """The control: an identity rewrite replays and compares like the sample."""
    path = rewrite(tmp_path / "same.mcap", meta=lambda d: d, nav=lambda k, wp, d: (wp, d))
    assert replay_main([str(path), "-q", "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert replay_main([str(SAMPLE), "-q", "--json"]) == 0
    ref = json.loads(capsys.readouterr().out)

    def same(r):  # what the recording decides (not the replay's own timing)
        return [
            {k: v for k, v in f.items() if "runtime" not in k and "speedup" not in k}
            for f in r["filters"]
        ]

    assert not rep["truncated"] and same(rep) == same(ref)  # the same run
    assert _compare(path, tmp_path) == 0


def _flip_in_attachment(dst: Path, name: str, needle: bytes, new: bytes) -> Path:
    data = bytearray(SAMPLE.read_bytes())
    with open(SAMPLE, "rb") as f:
        idx = next(a for a in make_reader(f).get_summary().attachment_indexes if a.name == name)
    rec = data[idx.offset : idx.offset + idx.length]
    k = rec.index(needle)
    data[idx.offset + k : idx.offset + k + len(new)] = new
    dst.write_bytes(bytes(data))
    return dst


def test_a_flipped_placement_byte_is_refused_unless_forced(tmp_path, capsys):
    """One flipped digit moved marker 2 by 1 m and replay said nothing: the attachment's CRC
    now fails, replay and compare refuse it in one line, ``--force`` replays it and says so."""
    text = read_recording(SAMPLE, include_images=False).attachments["placement.yaml"]
    line = next(ln for ln in text.splitlines() if b"x:" in ln)
    digit = line.split(b"x:")[1].strip()[:1]
    other = b"1" if digit != b"1" else b"2"
    path = _flip_in_attachment(
        tmp_path / "flip.mcap",
        "placement.yaml",
        line,
        line.replace(b"x: " + digit, b"x: " + other, 1),
    )
    rec = read_recording(path, include_images=False)
    assert rec.damaged_attachments == {"placement.yaml": "CRC mismatch"}
    assert "placement.yaml" not in rec.attachments
    assert "damaged attachment(s): placement.yaml (CRC mismatch)" in rec.integrity_note()
    words = "attachments.placement.yaml: attachment is damaged (CRC mismatch)"
    _one_line_exit_2(capsys, replay_main([str(path), "-q"]), path, words)
    _one_line_exit_2(capsys, _compare(path, tmp_path), path, words)
    assert replay_main([str(path), "-q", "--force", "--json"]) == 0
    cap = capsys.readouterr()
    assert json.loads(cap.out)["damaged_attachments"] == ["placement.yaml"]
    assert "integrity: damaged attachment(s): placement.yaml" in cap.err
    site, placement, _, _ = load_run_context(rec, tmp_path / "ctx", force=True)
    assert placement is not None  # what the damaged record holds, on request


def test_a_recording_with_no_readable_messages_is_not_a_run(tmp_path, capsys):
    """Header, metadata and attachments, then nothing: compare refuses it like replay does."""
    with open(SAMPLE, "rb") as f:
        s = make_reader(f).get_summary()
    first_chunk = min(c.chunk_start_offset for c in s.chunk_indexes)
    path = tmp_path / "empty-run.mcap"
    path.write_bytes(SAMPLE.read_bytes()[:first_chunk])
    rec = read_recording(path, include_images=False)
    assert rec.message_count == 0 and "placement.yaml" in rec.attachments
    _one_line_exit_2(capsys, _compare(path, tmp_path), path, "no readable run events")
    _one_line_exit_2(capsys, replay_main([str(path), "-q"]), path, "no filter estimates")


def test_nan_ground_truth_never_counts_as_reached(tmp_path):
    """The report's own guard: a non-finite error is not a reached waypoint."""
    from runtime.replay.engine import replay_filter
    from runtime.replay.inputs import load_inputs
    from runtime.replay.report import filter_report

    inputs = load_inputs(SAMPLE)
    run = replay_filter(inputs)
    good = filter_report(inputs, run)
    assert good["reached"] >= 2
    inputs.truth[:, 1] = math.nan  # what the reader now refuses, forced past it
    bad = filter_report(inputs, run)
    assert bad["reached"] == 0  # every error is NaN now: none of them is a success
