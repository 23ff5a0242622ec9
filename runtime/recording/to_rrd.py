"""``python -m runtime.recording.to_rrd REC.mcap [-o OUT.rrd]``: draw a recording into a .rrd.

The live ``.rrd`` of a run killed with ``kill -9`` has no footer (``rerun rrd verify`` rejects
it, although ``rerun.chunk.RrdReader(...).stream()`` still reads it); the MCAP keeps everything
up to the last second.  This re-draws the MCAP — the run's own recorded estimates, the truth,
frames, detections and events — through the same :class:`RerunLogger` and blueprint, into a
complete ``.rrd``.  Written to a temporary file and renamed, so a failure leaves no half file.
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

from plumbing.atomic import check_replaceable, write_atomic
from plumbing.cli_parser import OneLineParser
from plumbing.errors import InputError
from runtime.recording.context import load_run_context
from runtime.recording.mcap_reader import Recording, read_recording
from runtime.recording.rerun_logger import RerunLogger


def recording_to_rrd(recording: Recording, out: str | Path, rig=None) -> dict:
    """Draw ``recording`` into ``out`` (a new .rrd); returns the logger's stats."""
    out = Path(out)
    _check_output(out, recording.path)
    with tempfile.TemporaryDirectory() as tmp:
        site, placement, _robot, _filter = load_run_context(recording, tmp)
        stats: dict = {}

        def _draw(tmp_rrd: Path) -> None:
            run_id = recording.metadata.get("run_id") or None
            logger = RerunLogger(f"save:{tmp_rrd}", site, placement, rig, recording_id=run_id)
            for m in recording.messages:
                logger.handle(m)
            stats.update(logger.close())

        write_atomic(out, _draw, suffix=".tmp")  # a failure leaves no half file
    return stats


def _check_output(out: Path, recording: str | Path) -> None:
    """Refuse outputs that are not a (new or existing) regular file in an existing folder:
    replacing a directory, a device or the recording itself would be a user's loss."""
    parent = out.parent if str(out.parent) else Path(".")
    if not parent.is_dir():
        raise InputError(out, f"output folder {parent} does not exist", "-o")
    check_replaceable(out, "-o")
    if out.exists() and Path(recording).exists() and out.samefile(recording):
        raise InputError(out, "output would replace the recording itself", "-o")


def main(argv: list[str] | None = None) -> int:
    p = OneLineParser(
        prog="python -m runtime.recording.to_rrd",
        description="Draw an rctag-robot MCAP recording (also one cut short) into a Rerun .rrd.",
        epilog="example: python -m runtime.recording.to_rrd recordings/run.mcap -o run.rrd",
    )
    p.add_argument("recording", help="the .mcap file or its rosbag2 bag folder")
    p.add_argument("-o", "--out", help="output .rrd (default: the recording's name + .rrd)")
    a = p.parse_args(argv)
    out = Path(a.out) if a.out else Path(a.recording).with_suffix(".rrd")
    try:
        _check_output(out, a.recording)  # before reading minutes of recording
        rec = read_recording(a.recording)
        print(
            f"{rec.message_count} messages ({len(rec.messages)} decoded), "
            f"{rec.end_t:.1f} s of run time",
            file=sys.stderr,
        )
        if rec.integrity_note():
            print(rec.integrity_note(), file=sys.stderr)
        stats = recording_to_rrd(rec, out)
    except InputError as err:
        print(str(err), file=sys.stderr)
        return 2
    cut = " (the recording was cut short)" if rec.truncated else ""
    print(f"wrote {out}: {stats['logged']} items{cut}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
