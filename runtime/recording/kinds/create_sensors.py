"""CreateSensors: ``/create/state`` (rctag_msgs/CreateState: bumps, wheel drop, OI mode,
battery, the raw distance/angle replay needs); Rerun logs bumps and wheel drops as they start."""

from __future__ import annotations

from runtime.messages import CreateSensors
from runtime.recording.kinds.base import MessageKind, Topic
from runtime.recording.kinds.ros import BASE_FRAME, stamp

CREATE_STATE = Topic("/create/state", "rctag_msgs/msg/CreateState")
_FIELDS = (
    ("bump_left", bool),
    ("bump_right", bool),
    ("wheel_drop", bool),
    ("distance_mm", int),
    ("angle_deg", int),
    ("oi_mode", int),
    ("battery_charge_mah", int),
    ("battery_capacity_mah", int),
    ("voltage_mv", int),
    ("current_ma", int),
    ("temperature_c", int),
    ("corrupt_frames", int),
)
CONTACTS = "create.contacts"  # memo key of the logger: the contacts of the last state


# the CDR types of (sec, nanosec, t, *_FIELDS) for the template (runtime.recording.cdr_template)
_FORMATS = ("<i", "<I", "<d", "?", "?", "?", "<i", "<i", "<B", "<i", "<i", "<i", "<i", "<i", "<I")
_NAMES = tuple(name for name, _ in _FIELDS)


def _create_state(sec: int, nanosec: int, t: float, *fields) -> dict:
    msg = {"header": {"stamp": {"sec": sec, "nanosec": nanosec}, "frame_id": BASE_FRAME}, "t": t}
    msg.update(zip(_NAMES, fields))
    return msg


def _values(m: CreateSensors, ns: int) -> tuple:
    s = stamp(ns)
    return (s["sec"], s["nanosec"], float(m.t), *(conv(getattr(m, n)) for n, conv in _FIELDS))


def create_state(m: CreateSensors, ns: int) -> dict:
    return _create_state(*_values(m, ns))


def to_ros(out, m: CreateSensors, ns: int) -> None:
    # 67 a second: patched into template bytes (the same bytes as encoding create_state())
    out.write_fixed(CREATE_STATE, _create_state, _FORMATS, _values(m, ns), ns)


def from_ros(ctx, topic, params, record, r) -> CreateSensors:
    return CreateSensors(t=float(r.t), **{name: conv(getattr(r, name)) for name, conv in _FIELDS})


def rerun(lg, m: CreateSensors, t: float) -> None:
    """Log bumps and wheel drops when they start (the Create streams every 15 ms)."""
    import rerun as rr

    from runtime.recording.rerun_draw import EVENTS

    now = {"bump_left": m.bump_left, "bump_right": m.bump_right, "wheel_drop": m.wheel_drop}
    before = lg.memo.get(CONTACTS, {})
    new = [k for k, v in now.items() if v and not before.get(k, False)]
    lg.memo[CONTACTS] = now
    if new:
        lg.log(EVENTS, rr.TextLog(f"[create] {' '.join(new)}", level="WARN"))


KIND = MessageKind(CreateSensors, (CREATE_STATE,), to_ros, (CREATE_STATE,), from_ros, rerun)
