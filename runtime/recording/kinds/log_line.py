"""LogLine: ``/rosout`` (rcl_interfaces/Log); Rerun logs it in the event log."""

from __future__ import annotations

from runtime.messages import LogLine
from runtime.recording.kinds.base import MessageKind, Topic
from runtime.recording.kinds.ros import stamp

ROSOUT = Topic("/rosout", "rcl_interfaces/msg/Log")
LOG_LEVELS = {"debug": 10, "info": 20, "warn": 30, "warning": 30, "error": 40, "fatal": 50}
LEVEL_NAMES = {10: "debug", 20: "info", 30: "warn", 40: "error", 50: "fatal"}
RERUN_LEVELS = {
    "debug": "DEBUG",
    "info": "INFO",
    "warn": "WARN",
    "warning": "WARN",
    "error": "ERROR",
}


def log(m: LogLine, ns: int) -> dict:
    return {
        "stamp": stamp(ns),
        "level": LOG_LEVELS.get(str(m.level).lower(), 20),
        "name": str(m.name),
        "msg": str(m.text),
    }


def to_ros(out, m: LogLine, ns: int) -> None:
    out.write(ROSOUT, log(m, ns), ns)


def from_ros(ctx, topic, params, record, r) -> LogLine:
    return LogLine(
        ctx.t_of(record.log_time), LEVEL_NAMES.get(int(r.level), "info"), str(r.name), str(r.msg)
    )


def rerun(lg, m: LogLine, t: float) -> None:
    import rerun as rr

    from runtime.recording.rerun_draw import EVENTS

    level = RERUN_LEVELS.get(str(m.level).lower(), "INFO")
    lg.log(EVENTS, rr.TextLog(f"[{m.name}] {m.text}", level=level))


KIND = MessageKind(LogLine, (ROSOUT,), to_ros, (ROSOUT,), from_ros, rerun)
