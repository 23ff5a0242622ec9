"""SimRobot: the world, the Create emulator and the gyro emulator behind two pseudo-terminals.

Stepping contract (what the runtime's lockstep pump relies on)
--------------------------------------------------------------
``robot = SimRobot(site, placement, config, seed)``

* ``robot.create_port_path`` / ``robot.gyro_port_path`` -- stable symlink paths that pyserial
  opens (they are re-pointed to a new pty after a simulated re-plug).
* ``robot.poll_input()`` -- read every command byte currently readable on both masters into the
  emulators' input queues, and notice clients opening the ports (a gyro open resets the Nano).
  Never advances time; never blocks.  Returns the number of bytes read.
* ``robot.step(dt)`` -- advance sim time by ``dt`` seconds, in base ticks of ``config.tick_s``
  (5 ms; a remainder becomes one shorter tick).  ``poll_input()`` runs once at the start of the
  call (and after a scheduled event).  Each tick: apply scripted events and port faults due at
  its start, execute the queued commands, integrate physics,
  then queue the stream frames (every 15 ms) and gyro lines (every 10 ms) that fell due; all
  queued bytes are written to the masters when ``step`` returns (one write per port per call,
  so a pump that steps 5 ms at a time sees them tick by tick).  Time is kept in integer
  microseconds, so it never drifts.
* ``robot.bytes_emitted`` / ``robot.bytes_consumed`` -- ``{"create": n, "gyro": n}`` totals of
  bytes written to / read from each master (garbage counts as emitted, dropped bytes do not).
  Also ``robot.create_port.bytes_emitted`` etc.  A pump that has received ``bytes_emitted``
  bytes and sees ``bytes_consumed`` equal to what it wrote knows nothing is in flight (pty flip
  buffers deliver with a small delay, so counters decide, not ``select()``).
* ``robot.connected`` -- ``{"create": bool, "gyro": bool}`` (False between unplug and re-plug).
* ``robot.now`` (s), ``robot.truth_pose()`` -> (x, y, theta), ``robot.truth_velocity()`` ->
  (v, omega), ``robot.world`` (map, markers, pose, bumpers; what the camera renderer reads),
  ``robot.site``, ``robot.markers``.
* ``robot.close()`` (or use it as a context manager).

Determinism: one ``SeedSequence(seed)`` is split into independent streams for the world, the gyro
and each port's faults, so the same seed and config give the same bytes -- as long as the client
is also deterministic about *when* (in sim time) its commands arrive, which is the pump's job.
The object is not thread-safe: call it from one thread (``run_realtime`` owns it while running).
"""

from __future__ import annotations

import contextlib
import math
import shutil
import tempfile
from pathlib import Path

import numpy as np

from runtime.sim.config import PortFaults, SimConfig
from runtime.sim.create_emulator import CreateEmulator
from runtime.sim.gyro_emulator import GyroEmulator
from runtime.sim.pty_port import PtyPort
from runtime.sim.world import World


class _PortSchedule:
    """Disconnect / reconnect times of one port (from its PortFaults)."""

    def __init__(self, faults: PortFaults):
        self.disconnect_at = faults.disconnect_at_s
        self.reconnect_at = (
            None
            if faults.disconnect_at_s is None or faults.reconnect_after_s is None
            else faults.disconnect_at_s + faults.reconnect_after_s
        )
        self.done_disconnect = False
        self.done_reconnect = False


class SimRobot:
    def __init__(
        self,
        site,
        placement=None,
        config: SimConfig | None = None,
        seed: int = 0,
        port_dir: str | Path | None = None,
        start_pose: tuple[float, float, float] | None = None,
    ):
        self.config = config or SimConfig()
        self.site = site
        self.placement = placement
        self.markers = list(placement.markers) if placement is not None else []
        self.seed = int(seed)
        ss = np.random.SeedSequence(self.seed)
        s_world, s_gyro, s_fc, s_fg, s_ff = ss.spawn(5)
        self.world = World(
            site.map,
            start_pose if start_pose is not None else site.start,
            self.config,
            np.random.default_rng(s_world),
            self.markers,
        )
        self.create = CreateEmulator(self.world, self.config.create)
        self.gyro = GyroEmulator(self.config.gyro, np.random.default_rng(s_gyro))
        self._fault_rng = np.random.default_rng(s_ff)
        self._own_dir = port_dir is None
        self.port_dir = Path(port_dir or tempfile.mkdtemp(prefix="robot-sim-"))
        self.port_dir.mkdir(parents=True, exist_ok=True)
        f = self.config.faults
        self.create_port = PtyPort(self.port_dir / "create", f.create, np.random.default_rng(s_fc))
        self.gyro_port = PtyPort(self.port_dir / "gyro", f.gyro, np.random.default_rng(s_fg))
        self._sched = {"create": _PortSchedule(f.create), "gyro": _PortSchedule(f.gyro)}
        if f.create.bad_checksum_prob > 0.0:
            self.create.frame_filter = self._bad_checksum
        if f.gyro.corrupt_line_prob > 0.0:
            self.gyro.line_filter = self._corrupt_line
        self.bad_checksums_sent = 0
        self.corrupt_lines_sent = 0
        self._events = sorted(self.config.events, key=lambda e: e.t)
        self._next_event = 0
        self._now_us = 0
        self._next_due = self._due_time()
        self._tick_us = max(1, int(round(self.config.tick_s * 1e6)))
        self._closed = False

    # --- the contract -------------------------------------------------------------------------
    @property
    def now(self) -> float:
        return self._now_us / 1e6

    @property
    def create_port_path(self) -> str:
        return self.create_port.path

    @property
    def gyro_port_path(self) -> str:
        return self.gyro_port.path

    @property
    def bytes_emitted(self) -> dict[str, int]:
        return {"create": self.create_port.bytes_emitted, "gyro": self.gyro_port.bytes_emitted}

    @property
    def bytes_consumed(self) -> dict[str, int]:
        return {"create": self.create_port.bytes_consumed, "gyro": self.gyro_port.bytes_consumed}

    @property
    def connected(self) -> dict[str, bool]:
        return {"create": self.create_port.connected, "gyro": self.gyro_port.connected}

    def truth_pose(self) -> tuple[float, float, float]:
        return self.world.truth_pose()

    def truth_velocity(self) -> tuple[float, float]:
        """True (forward speed m/s, yaw rate rad/s) over the last tick (camera motion blur)."""
        return self.world.speed, self.world.yaw_rate

    def poll_input(self) -> int:
        n = 0
        self.create_port.check_client()
        data = self.create_port.read_available()
        if data:
            self.create.feed(data)
            n += len(data)
        was_open = self.gyro_port.client_open
        if self.gyro_port.check_client() and not was_open:
            self.gyro.reset(self.now)  # opening the port resets the Nano (DTR)
        # The Nano sketch ignores its input; read it so the counters stay truthful.
        n += len(self.gyro_port.read_available())
        return n

    def step(self, dt: float) -> None:
        if self._closed:
            raise RuntimeError("SimRobot is closed")
        remaining = int(round(dt * 1e6))
        # Input is read once per call, before its first tick: a lock-step client is blocked
        # while step() runs, so nothing can arrive mid-call that a per-tick read would catch.
        first = True
        while remaining > 0:
            h = min(self._tick_us, remaining)
            self._tick(h, first)
            first = False
            remaining -= h
        self.create_port.flush()
        self.gyro_port.flush()

    def run_until(self, t: float) -> None:
        """Step until ``now >= t`` (no client pumping; for tests and benchmarks)."""
        self.step(max(0.0, t - self.now))

    # --- internals --------------------------------------------------------------------------
    def _tick(self, h_us: int, poll: bool = True) -> None:
        t = self._now_us / 1e6
        h = h_us / 1e6
        if t >= self._next_due:
            self._apply_events(t)
            self._apply_port_schedule(t)
            self._next_due = self._due_time()
            poll = True  # a port may have come back
        if poll:
            self.poll_input()
        out_c = self.create.tick(t, h)
        out_g = self.gyro.tick(t, h, self.world.yaw_rate)
        if out_c:
            self.create_port.send(out_c)
        if out_g:
            self.gyro_port.send(out_g)
        self._now_us += h_us

    def _apply_events(self, t: float) -> None:
        while self._next_event < len(self._events) and self._events[self._next_event].t <= t:
            ev = self._events[self._next_event]
            drops = set(ev.wheel_drop)
            self.world.set_wheel_drop("left" in drops, "right" in drops, "caster" in drops)
            self._next_event += 1

    def _apply_port_schedule(self, t: float) -> None:
        for name, port in (("create", self.create_port), ("gyro", self.gyro_port)):
            s = self._sched[name]
            if s.disconnect_at is not None and not s.done_disconnect and t >= s.disconnect_at:
                s.done_disconnect = True
                port.disconnect()
                if name == "gyro":
                    self.gyro.power_cycle(t)  # USB power is gone too
            if s.reconnect_at is not None and not s.done_reconnect and t >= s.reconnect_at:
                s.done_reconnect = True
                port.connect()
                if name == "gyro":
                    self.gyro.power_cycle(t)

    def _due_time(self) -> float:
        """Earliest sim time at which a scripted event or port fault is pending."""
        due = [math.inf]
        if self._next_event < len(self._events):
            due.append(self._events[self._next_event].t)
        for s in self._sched.values():
            if s.disconnect_at is not None and not s.done_disconnect:
                due.append(s.disconnect_at)
            if s.reconnect_at is not None and not s.done_reconnect:
                due.append(s.reconnect_at)
        return min(due)

    def unplug(self, which: str) -> None:
        """Disconnect a port now (tests; the config's ``disconnect_at_s`` does it on schedule)."""
        port = self.create_port if which == "create" else self.gyro_port
        port.disconnect()
        if which == "gyro":
            self.gyro.power_cycle(self.now)

    def replug(self, which: str) -> None:
        port = self.create_port if which == "create" else self.gyro_port
        port.connect()
        if which == "gyro":
            self.gyro.power_cycle(self.now)

    def _bad_checksum(self, frame: bytes) -> bytes:
        if self._fault_rng.random() < self.config.faults.create.bad_checksum_prob:
            self.bad_checksums_sent += 1
            # A wrong byte that is wrong under BOTH checksum conventions (header in or out),
            # so a reader that accepts either still rejects every injected fault.
            good = frame[-1]
            alt = (good + frame[0]) & 0xFF
            bad = good
            while bad in (good, alt):
                bad = int(self._fault_rng.integers(0, 256))
            return frame[:-1] + bytes([bad])
        return frame

    def _corrupt_line(self, line: bytes) -> bytes:
        if self._fault_rng.random() < self.config.faults.gyro.corrupt_line_prob:
            self.corrupt_lines_sent += 1
            star = line.index(b"*")
            i = int(self._fault_rng.integers(1, star))
            new = bytearray(line)
            choices = [c for c in b"0123456789,-" if c != new[i]]
            new[i] = choices[int(self._fault_rng.integers(0, len(choices)))]
            return bytes(new)
        return line

    # --- lifetime -----------------------------------------------------------------------------
    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        self.create_port.close()
        self.gyro_port.close()
        if self._own_dir:
            shutil.rmtree(self.port_dir, ignore_errors=True)

    def __enter__(self) -> SimRobot:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __del__(self):
        with contextlib.suppress(Exception):
            self.close()


def heading_error(a: float, b: float) -> float:
    """Smallest signed difference of two angles, rad."""
    return math.atan2(math.sin(a - b), math.cos(a - b))


__all__ = ["SimRobot", "heading_error"]
