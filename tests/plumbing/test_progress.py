"""The one progress line: throttled plain lines off a terminal, one redrawn line on it."""

from __future__ import annotations

import io

from plumbing.progress import ProgressLine


class Clock:
    def __init__(self) -> None:
        self.t = 0.0

    def __call__(self) -> float:
        return self.t


def test_plain_lines_are_throttled_and_the_final_one_is_always_shown():
    stream, clock = io.StringIO(), Clock()
    bar = ProgressLine("gh k=4", stream=stream, tty=False, plain_every=5.0, clock=clock)
    for done in range(100):  # 0.1 s apart
        clock.t = done * 0.1
        bar(done, 100)
    clock.t = 10.0
    bar(100, 100)
    bar(100, 100)  # the end once only
    bar.close()
    lines = stream.getvalue().splitlines()
    assert "\r" not in stream.getvalue()
    assert lines == ["gh k=4:   0.0% (0/100) 0.0 s", "gh k=4:  50.0% (50/100) 5.0 s",
                     "gh k=4: 100.0% (100/100) 10.0 s"]  # fmt: skip


def test_on_a_terminal_one_line_is_redrawn_padded_and_ended():
    stream, clock = io.StringIO(), Clock()
    line = ProgressLine(stream=stream, tty=True, tty_every=0.0, clock=clock)
    line.show("a long first text")
    line.show("short")
    line.close()
    line.close()
    assert stream.getvalue() == "\ra long first text\rshort            \n"


def test_a_new_key_is_never_throttled():
    stream, clock = io.StringIO(), Clock()
    line = ProgressLine(stream=stream, tty=False, plain_every=5.0, clock=clock)
    for k, t in enumerate((0.0, 0.1, 0.2)):
        clock.t = t
        line.show(f"waypoint {k}", key=k)
        line.show(f"waypoint {k} again", key=k)
    assert stream.getvalue().splitlines() == ["waypoint 0", "waypoint 1", "waypoint 2"]


def test_quiet_for_keeps_a_short_phase_silent_and_disabled_says_nothing():
    stream, clock = io.StringIO(), Clock()
    short = ProgressLine("candidates", stream=stream, tty=False, quiet_for=2.0, clock=clock)
    clock.t = 1.9
    short(10, 10)
    off = ProgressLine("x", enabled=False, stream=stream, tty=False, clock=clock)
    off(1, 1)
    off.show("y", final=True)
    assert stream.getvalue() == ""
    long = ProgressLine("candidates", stream=stream, tty=False, quiet_for=2.0, clock=clock)
    clock.t = 4.0
    long(5, 10)
    assert stream.getvalue() == "candidates:  50.0% (5/10) 2.1 s\n"
