"""``python -m runtime.recording.summary REC.mcap [--json]``: what a recording holds.

Prints the run's metadata, whether the file is complete or was cut short (and how many chunks
survived), the duration, the message count per topic and the attachments.  Works on files cut
short by a crash.  A file that is not one of ours: one line on stderr, exit status 2.
"""

from __future__ import annotations

import json
import sys

from plumbing.cli_parser import OneLineParser
from plumbing.errors import InputError, one_line
from runtime.recording.mcap_reader import Recording, read_recording


def summarize(rec: Recording) -> dict:
    return {
        "path": str(rec.path),
        "complete": not rec.truncated,
        "complete_chunks": rec.complete_chunks,
        "duration_s": round(rec.end_t, 3),
        "messages": rec.message_count,  # every topic: the sum of "topics"
        "decoded_messages": len(rec.messages),  # those read back into bus messages
        "damaged_chunks": rec.damaged_chunks,
        "skipped_bytes": rec.skipped_bytes,
        "damage": rec.damage,
        "damaged_attachments": rec.damaged_attachments,
        "metadata": rec.metadata,
        "topics": rec.topic_counts,
        "attachments": {k: len(v) for k, v in sorted(rec.attachments.items())},
        "filters": {k: len(v) for k, v in rec.estimates().items()},
    }


def main(argv: list[str] | None = None) -> int:
    p = OneLineParser(
        prog="python -m runtime.recording.summary",
        description="Summarize an rctag-robot MCAP recording (also one cut short by a crash).",
        epilog="example: python -m runtime.recording.summary recordings/cd-thesis-s1.mcap --json",
    )
    p.add_argument("recording", help="the .mcap file or its rosbag2 bag folder")
    p.add_argument("--json", action="store_true", help="machine-readable output")
    a = p.parse_args(argv)
    try:
        rec = read_recording(a.recording, include_images=False)
    except InputError as err:
        print(str(err), file=sys.stderr)
        return 2
    s = summarize(rec)
    if a.json:
        print(json.dumps(s, indent=2))
        return 0
    state = (
        "complete" if s["complete"] else f"CUT SHORT ({s['complete_chunks']} complete chunks read)"
    )
    print(f"{s['path']}: {state}, {s['duration_s']:.1f} s of run time, {s['messages']} messages")
    if rec.integrity_note():
        print("  " + rec.integrity_note())
    # Names and values come from the file: escaped, so a hostile one cannot add lines or send
    # terminal escape sequences.
    meta = ", ".join(
        f"{one_line(k)}={one_line(v)}" for k, v in s["metadata"].items() if k != "producer"
    )
    print(f"  metadata: {meta}")
    topics = {one_line(t): n for t, n in s["topics"].items()}
    width = max((len(t) for t in topics), default=10)
    for topic, n in topics.items():
        print(f"  {topic:<{width}}  {n:>8}")
    att = ", ".join(f"{one_line(k)} ({v} B)" for k, v in s["attachments"].items())
    print("  attachments: " + att)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
