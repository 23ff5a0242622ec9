"""What one entry of the message table declares: :class:`Topic` and :class:`MessageKind`.

A kind (one per bus message type, :mod:`runtime.recording.message_table`) says which topics
the recorder writes for it, with their ROS 2 types; ``to_ros`` writes them through the
recorder's :class:`Out` services; ``from_ros`` turns a decoded ROS message of one of its
``reads`` topics back into the bus message; ``rerun`` draws it.  The writer, the reader and the
Rerun logger only look the kind up by type or topic and call these.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, NamedTuple, Protocol

# the placeholders a topic template may hold, and what each matches in a file's topic
_PLACEHOLDERS = {
    "{i}": r"(?P<i>\d{1,3})",  # camera index
    # the filter prefix: "" or /filters/<name>
    "{prefix}": r"(?P<prefix>(?:/filters/[A-Za-z0-9_\-.]{1,64})?)",
}


@dataclass(frozen=True)
class Topic:
    """A recorded topic: its name (a template with ``{i}`` for the camera or ``{prefix}`` for
    the filter prefix) and its ROS 2 type (``pkg/msg/Type``, the schema name)."""

    template: str
    ros_type: str
    latched: bool = False  # transient_local: a late subscriber still gets the last one
    pattern: re.Pattern | None = field(default=None, compare=False, repr=False)

    def __post_init__(self) -> None:
        if "{" in self.template:
            rx = re.escape(self.template)
            for ph, group in _PLACEHOLDERS.items():
                rx = rx.replace(re.escape(ph), group)
            object.__setattr__(self, "pattern", re.compile(f"^{rx}$"))

    def name(self, i: int | None = None, prefix: str = "") -> str:
        if self.pattern is None:
            return self.template
        return self.template.replace("{i}", str(i)).replace("{prefix}", prefix)

    def match(self, topic: str) -> dict | None:
        """The placeholders' values if ``topic`` is this one (``{"i": 2}``, ``{"prefix": ""}``)."""
        if self.pattern is None:
            return {} if topic == self.template else None
        m = self.pattern.match(topic)
        if m is None:
            return None
        got = m.groupdict()
        if "i" in got:
            got["i"] = int(got["i"])
        return got


class Later(NamedTuple):
    """What ``from_ros`` returns for a message it can build only once the whole file is read
    (a frame's snapshot comes with its detections, which arrive later)."""

    make: Callable[[], Any]


class Out(Protocol):
    """The recorder's services a kind's ``to_ros`` writes through
    (:class:`runtime.recording.mcap_writer.McapRecorder`)."""

    cameras: dict  # camera index -> CameraGeometry (the rig)
    memo: dict  # what kinds remember between messages, under their own keys
    drives_tf: bool  # the run's own filter: its estimates give /tf map→odom
    particles_period_s: float
    particles_max: int

    def prefix_for(self, filter_name: str) -> str: ...

    def write(
        self, topic: Topic, msg: dict, ns: int, seq: int | None = None, name: str | None = None
    ) -> None: ...

    def write_tf(self, tf: dict, ns: int) -> None: ...

    def append_traj(
        self, path: Topic, points: Topic, prefix: str, ns: int, x: float, y: float, th: float
    ) -> None: ...

    def send_trajectories(self, ns: int, force: bool = False) -> None: ...


@dataclass
class ReadContext:
    """The reader's state while converting one file (``from_ros``'s first argument)."""

    origin_ns: int
    memo: dict = field(default_factory=dict)  # kinds' side tables, under their own keys

    def t_of(self, ns: int) -> float:
        return (ns - self.origin_ns) / 1e9


@dataclass(frozen=True)
class MessageKind:
    """One bus message type's whole mapping (see the module doc).

    ``to_ros(out, m, ns)``; ``from_ros(ctx, topic, params, record, ros)`` → message, ``Later``
    or None (``record``: the MCAP message record, for its log time and sequence);
    ``rerun(logger, m, t)`` (:class:`runtime.recording.rerun_logger.RerunLogger`)."""

    cls: type
    topics: tuple[Topic, ...]
    to_ros: Callable
    reads: tuple[Topic, ...] = ()
    from_ros: Callable | None = None
    rerun: Callable | None = None
    images: bool = False  # its reads carry the camera images (skipped by include_images=False)
