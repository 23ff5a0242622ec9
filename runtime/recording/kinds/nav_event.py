"""NavEvent: ``/nav_events`` (rctag_msgs/NavEvent: observe, bump, waypoint, failure, ...;
a waypoint, failure or done also re-sends the trajectories); Rerun logs it in the event log."""

from __future__ import annotations

import json

from runtime.messages import NavEvent
from runtime.recording.kinds.base import MessageKind, Topic
from runtime.recording.kinds.ros import MAP_FRAME, header, jsonable, loads_dict

NAV_EVENTS = Topic("/nav_events", "rctag_msgs/msg/NavEvent")
RESENDS = ("waypoint", "failure", "done")  # events after which the trajectories go out again


def nav_event(m: NavEvent, ns: int) -> dict:
    return {
        "header": header(ns, MAP_FRAME),
        "t": float(m.t),
        "kind": str(m.kind),
        "waypoint": int(m.waypoint),
        "detail_json": json.dumps(jsonable(m.detail), sort_keys=True),
    }


def to_ros(out, m: NavEvent, ns: int) -> None:
    out.write(NAV_EVENTS, nav_event(m, ns), ns)
    if m.kind in RESENDS:
        out.send_trajectories(ns, force=True)


def from_ros(ctx, topic, params, record, r) -> NavEvent:
    return NavEvent(float(r.t), str(r.kind), int(r.waypoint), loads_dict(r.detail_json))


def rerun(lg, m: NavEvent, t: float) -> None:
    import rerun as rr

    from runtime.recording.rerun_draw import EVENTS

    detail = " ".join(f"{k}={v}" for k, v in sorted(m.detail.items()))
    wp = f" waypoint {m.waypoint}" if m.waypoint >= 0 else ""
    level = "ERROR" if m.kind == "failure" else "INFO"
    lg.log(EVENTS, rr.TextLog(f"[nav] {m.kind}{wp} {detail}".rstrip(), level=level))


KIND = MessageKind(NavEvent, (NAV_EVENTS,), to_ros, (NAV_EVENTS,), from_ros, rerun)
