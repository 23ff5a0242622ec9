"""The iRobot Create 1 driver: Open Interface bytes over pyserial (hardware or the emulator's pty).

Start-up: Start (128), then Safe (131) or Full (132), then Stream (148) of the packets we need.
If no valid stream frame arrives within ``stream_timeout_s`` the driver falls back to polling
with Query List (149) every ``poll_period_s``.  Stream frames are checked by
:class:`runtime.protocols.create_oi.StreamParser`: checksum (either convention, see that module),
length and packet ids; after garbage it resynchronises on the next valid frame and counts the
corrupt ones.

Motion is Drive (137) only: straight (radius 0x8000) or turn in place (radius ±1), the two
motions of the thesis's navigation.  ``stop()`` sends Drive 0 and is safe to call at any time
(it swallows a dead port: there is nothing else to do then).  The driver never drives blind: a
non-zero Drive is refused (Drive 0 goes out instead) unless a valid sensor frame arrived within
``fresh_s``, so no motion happens before the first frame nor while the data is stale.

Silence: a Create that sends no valid frame for ``restart_after_s`` (it never answered, it
stalled, or it reset to Off mode and dropped its stream) gets Start, Safe/Full and Stream again,
at most ``restart_attempts`` times in a row; then ``lost`` is set with ``lost_reason`` and the
run ends.  A lost serial link gets ``reconnect_attempts`` reopens, then the same.

Sensor values are totals kept by the driver (``distance_mm_total``, ``angle_deg_total``) plus the
latest frame; each frame is also published on the bus as :class:`runtime.messages.CreateSensors`
and handed to the registered listeners (odometry, watchdog) synchronously, in arrival order.
"""

from __future__ import annotations

import asyncio
import logging
import math
import struct
from collections.abc import Callable

from runtime.clock import sleep_aligned
from runtime.drivers.serial_port import CountingSerial
from runtime.messages import CreateSensors, DriveCommand, LogLine
from runtime.protocols import create_oi as oi

log = logging.getLogger(__name__)

# Bumps/wheel drops, distance, angle, battery (21-26) and the OI mode: 16 data bytes.
SENSOR_IDS: tuple[int, ...] = (7, 19, 20, 21, 22, 23, 24, 25, 26, 35)
QUERY_REPLY_LEN = sum(oi.packet_size(p) for p in SENSOR_IDS)
# The fastest wheel (500 mm/s) and the fastest in-place turn it gives (2 * 500 / 258 rad/s).
_MAX_MM_PER_S = oi.MAX_VELOCITY_MM_S
_MAX_DEG_PER_S = math.degrees(2.0 * oi.MAX_VELOCITY_MM_S / oi.WHEEL_BASE_MM)


class FixedStreamParser:
    """Stream (148) frames of one fixed packet list, checked and decoded in one ``struct`` call.

    Same rules as :class:`runtime.protocols.create_oi.StreamParser` (header 19, length, checksum
    in either convention, the requested ids in order; on any failure drop ONE byte and search
    again, counting it), but with the frame layout compiled once: the generic parser walks the
    packet table per frame, which was a third of the runtime's CPU in a simulated run.
    """

    def __init__(self, packet_ids) -> None:
        self.ids = tuple(packet_ids)
        self.n = sum(1 + oi.packet_size(p) for p in self.ids)
        fmt = ">"
        self.id_slots: list[tuple[int, int]] = []
        self.value_slots: list[tuple[int, int]] = []  # (position in the tuple, single id)
        k = 0
        for p in self.ids:
            fmt += "B"
            self.id_slots.append((k, p))
            k += 1
            for m in oi.members(p):
                fmt += oi.PACKETS[m].fmt[1:]
                self.value_slots.append((k, m))
                k += 1
        self.struct = struct.Struct(fmt)
        self.buf = bytearray()
        self.stats = oi.StreamStats()

    def feed(self, data: bytes):
        buf = self.buf
        buf += data
        n = self.n
        st = self.stats
        while True:
            i = buf.find(oi.STREAM_HEADER)
            if i < 0:
                st.skipped_bytes += len(buf)
                buf.clear()
                return
            if i:
                st.skipped_bytes += i
                del buf[:i]
            if len(buf) < 2:
                return
            if buf[1] != n:
                st.skipped_bytes += 1
                del buf[:1]
                continue
            if len(buf) < n + 3:
                return
            total = sum(buf[: n + 3]) & 0xFF
            # Checksum with the header (the manual's example, the hardware) or without it.
            if total != 0 and (total - oi.STREAM_HEADER) & 0xFF != 0:
                st.bad_checksum += 1
                st.skipped_bytes += 1
                del buf[:1]
                continue
            vals = self.struct.unpack_from(buf, 2)
            if any(vals[k] != p for k, p in self.id_slots):
                st.bad_body += 1
                st.skipped_bytes += 1
                del buf[:1]
                continue
            del buf[: n + 3]
            st.frames += 1
            yield {m: vals[k] for k, m in self.value_slots}


class CreateLost(RuntimeError):
    """The serial link to the Create is gone and the bounded reconnect gave up."""


STREAM_CHECK_S = 0.1  # the supervisor's period while streaming


class CreateDriver:
    def __init__(
        self,
        port: CountingSerial,
        clock,
        bus=None,
        mode: str = "safe",
        sensors: str = "stream",
        stream_timeout_s: float = 0.5,
        poll_period_s: float = 0.015,
        reconnect_attempts: int = 20,
        reconnect_period_s: float = 0.5,
        fresh_s: float = 0.5,
        restart_after_s: float = 1.0,
        restart_attempts: int = 5,
        checks=None,
    ) -> None:
        if mode not in ("safe", "full"):
            raise ValueError(f"mode must be safe or full, not {mode!r}")
        if sensors not in ("stream", "query"):
            raise ValueError(f"sensors must be stream or query, not {sensors!r}")
        self.port = port
        self.clock = clock
        self.bus = bus
        self.mode = mode
        self.sensors_mode = sensors
        self.stream_timeout_s = stream_timeout_s
        self.poll_period_s = poll_period_s
        self.reconnect_attempts = reconnect_attempts
        self.reconnect_period_s = reconnect_period_s
        self.parser = FixedStreamParser(SENSOR_IDS)
        self.listeners: list[Callable[[CreateSensors], None]] = []
        self.frames = 0
        self.last: CreateSensors | None = None
        self.last_frame_t = -1.0
        self.distance_mm_total = 0
        self.angle_deg_total = 0
        self.polling = sensors == "query"
        self.query_timeouts = 0
        self.query_corrupt = 0
        self._query_buf = bytearray()
        self._query_pending = False
        self.velocity = 0
        self.radius = oi.RADIUS_STRAIGHT
        self.lost = False
        self.lost_reason = ""
        self.reconnecting = False
        self.fresh_s = float(fresh_s)
        self.restart_after_s = float(restart_after_s)
        self.restart_attempts = int(restart_attempts)
        self.restarts = 0  # Start + Stream re-sent after silence, in all
        self._silent_restarts = 0  # ... since the last valid frame
        self._last_restart_t = -1.0
        self._started_t = -1.0
        self.blind_refusals = 0  # Drive commands refused for want of fresh sensor data
        self._refusing = False
        self._tasks: list[asyncio.Task] = []
        # runtime.periodic.PeriodicChecks: while the supervisor's period is theirs (streaming,
        # or polling every 0.1 s) its step is one of their callbacks; else it runs in a task
        self.checks = checks

    # -- life cycle ------------------------------------------------------------------------
    async def start(self) -> None:
        if not self.port.connected:
            self.port.open()
        self._init_sequence()
        self._started_t = self.clock.now()
        if not self.polling:
            got = await self._wait_frames(self.stream_timeout_s)
            if not got:
                self._log("warn", "no stream frames: falling back to Query List polling")
                self.polling = True
                self.port.write(oi.pause_resume_stream(False))
        if self.checks is not None and self._period() == self.checks.period_s:
            self.checks.add(self._check)
        else:  # its own period (Query List polling every 15 ms): its own loop, from now on
            self._tasks.append(asyncio.ensure_future(self._supervise()))
        if self.polling and self.frames == 0:
            await self._wait_frames(self.stream_timeout_s)  # the first replies to Query List

    def set_polling(self, on: bool, period_s: float | None = None) -> None:
        """Switch between Stream (148) and Query List (149) polling every ``period_s``.

        Used when the gyro is lost: the Create 1 truncates the angle on every report, so at the
        stream's 15 ms a slow turn reads as 0 degrees; polling every 0.1 s loses at most 1 degree
        per report instead (the fallback's extra heading noise goes to the filter).
        """
        if period_s is not None:
            self.poll_period_s = float(period_s)
        if on == self.polling:
            return
        self.polling = on
        self._query_pending = False
        self._query_buf.clear()
        if on:
            self.port.write(oi.stream([]))
        else:
            self.parser.buf.clear()
            self.port.write(oi.stream(SENSOR_IDS))
        self._log("info", "polling with Query List" if on else "back to Stream")

    def _init_sequence(self) -> None:
        self.port.write(oi.start())
        self.port.write(oi.safe() if self.mode == "safe" else oi.full())
        self.parser.buf.clear()
        if not self.polling:
            self.port.write(oi.stream(SENSOR_IDS))

    async def _wait_frames(self, timeout: float) -> bool:
        n0, t0 = self.frames, self.clock.now()
        while self.clock.now() - t0 < timeout:
            if self.frames > n0:
                return True
            await self.clock.sleep(0.005)
        return self.frames > n0

    def cancel_tasks(self) -> None:
        """Cancel the driver's own background tasks (the link supervisor); the port stays open."""
        for t in self._tasks:
            t.cancel()

    async def close(self) -> None:
        self.cancel_tasks()
        self.stop()
        if self.port.connected and not self.polling:
            self.port.write(oi.stream([]))
        self.port.close()

    # -- incoming bytes --------------------------------------------------------------------
    def poll(self) -> int:
        """Read and parse whatever bytes are waiting; returns the number of complete frames."""
        data = self.port.read_available()
        if not data:
            return 0
        if self.polling:
            return self._feed_query(data)
        n = 0
        for values in self.parser.feed(data):
            self._handle(values)
            n += 1
        return n

    def _feed_query(self, data: bytes) -> int:
        if not self._query_pending:
            return 0  # stray bytes (a late stream frame, garbage): nobody asked
        self._query_buf += data
        if len(self._query_buf) < QUERY_REPLY_LEN:
            return 0
        reply = bytes(self._query_buf[:QUERY_REPLY_LEN])
        self._query_buf.clear()
        self._query_pending = False
        values = oi.decode_sensors(SENSOR_IDS, reply)
        # Query replies carry no checksum: reject values no Create can report, so a device
        # that sends only noise is never taken for one that answers.
        if not self._plausible_reply(values):
            self.query_corrupt += 1
            return 0
        self._handle(values)
        return 1

    def _plausible_reply(self, v: dict[int, int]) -> bool:
        prev = self.last_frame_t if self.last_frame_t >= 0 else self._started_t
        dt = max(0.0, self.clock.now() - prev) + 0.2
        return (
            v[7] <= 0x1F
            and 1 <= v[35] <= 3  # an OI that answers was started: Passive, Safe or Full
            and v[22] <= 25_000  # mV: the 14.4 V pack stays below 20 V even on the charger
            and abs(v[19]) <= _MAX_MM_PER_S * dt
            and abs(v[20]) <= _MAX_DEG_PER_S * dt
        )

    @property
    def corrupt_frames(self) -> int:
        s = self.parser.stats
        return s.bad_checksum + s.bad_body + self.query_corrupt

    def accept(self, values: dict[int, int]) -> None:
        """One decoded sensor frame (packet id -> value).  The fast engine hands its frames
        here directly, without encoding and parsing the bytes."""
        self._handle(values)

    def _handle(self, v: dict[int, int]) -> None:
        bits = v[7]
        # Positional, in the fields' order: a named tuple built by keyword costs 2.2 µs, by
        # position 0.6 µs, once per frame.
        msg = CreateSensors(
            self.clock.now(),  # t
            bool(bits & oi.BUMP_LEFT),  # bump_left
            bool(bits & oi.BUMP_RIGHT),  # bump_right
            bool(bits & oi.WHEELDROP_ANY),  # wheel_drop
            int(v[19]),  # distance_mm
            int(v[20]),  # angle_deg
            int(v[35]),  # oi_mode
            int(v[25]),  # battery_charge_mah
            int(v[26]),  # battery_capacity_mah
            int(v[22]),  # voltage_mv
            int(v[23]),  # current_ma
            int(v[24]),  # temperature_c
            self.corrupt_frames,  # corrupt_frames
        )
        self.frames += 1
        self.last = msg
        self.last_frame_t = msg.t
        self._silent_restarts = 0
        self._refusing = False
        self.distance_mm_total += msg.distance_mm
        self.angle_deg_total += msg.angle_deg
        if msg.wheel_drop and self.velocity:
            self.stop()
        if self.bus is not None:
            self.bus.publish(msg)
        for fn in self.listeners:
            fn(msg)

    # -- outgoing commands -----------------------------------------------------------------
    def fresh(self) -> bool:
        """A valid sensor frame arrived within ``fresh_s`` of clock time."""
        return self.last_frame_t >= 0 and self.clock.now() - self.last_frame_t <= self.fresh_s

    def drive(self, velocity_mm_s: int, radius_mm: int) -> bool:
        """Drive (137); a motion without fresh sensor data is refused and Drive 0 sent instead
        (returns False): the robot never moves blind."""
        velocity_mm_s = int(max(-oi.MAX_VELOCITY_MM_S, min(oi.MAX_VELOCITY_MM_S, velocity_mm_s)))
        if velocity_mm_s != 0 and not self.fresh():
            self.blind_refusals += 1
            if not self._refusing:
                self._refusing = True
                self._log("warn", "no fresh sensor data: motion refused, motors stopped")
            self.drive(0, oi.RADIUS_STRAIGHT)
            return False
        self.velocity, self.radius = velocity_mm_s, radius_mm
        ok = self.port.write(oi.drive(velocity_mm_s, radius_mm))
        if self.bus is not None:
            self.bus.publish(DriveCommand(self.clock.now(), velocity_mm_s, int(radius_mm)))
        return ok

    def straight(self, velocity_mm_s: int) -> bool:
        return self.drive(velocity_mm_s, oi.RADIUS_STRAIGHT)

    def turn(self, velocity_mm_s: int, ccw: bool) -> bool:
        """Turn in place; ``velocity_mm_s`` is the wheel speed (positive)."""
        return self.drive(abs(velocity_mm_s), oi.RADIUS_TURN_CCW if ccw else oi.RADIUS_TURN_CW)

    def stop(self) -> bool:
        """Drive 0.  Always safe to call."""
        if not self.port.connected:
            self.velocity = 0
            return False
        return self.drive(0, oi.RADIUS_STRAIGHT)

    # -- supervision: query polling and bounded reconnect --------------------------------------
    async def _supervise(self) -> None:
        try:
            await self._supervise_loop()
        except CreateLost:
            self.stop()  # ``lost`` and ``lost_reason`` tell the run; nobody awaits this task

    async def _supervise_loop(self) -> None:
        while True:
            # Streaming needs no timer here but the link and silence checks; polling asks
            # every period.
            await sleep_aligned(self.clock, self._period())
            if not self.port.connected:
                await self._reconnect()
                continue
            self._supervise_step()

    def _period(self) -> float:
        return self.poll_period_s if self.polling else STREAM_CHECK_S

    def _supervise_step(self) -> None:
        """One period of supervision on a connected link: the silence check, and the next
        Query List when polling."""
        self._check_silence()
        if self.polling:
            if self._query_pending:
                self.query_timeouts += 1
                self._query_buf.clear()
            self.port.read_available()  # flush stray bytes so the reply stays aligned
            self._query_pending = True
            self.port.write(oi.query_list(SENSOR_IDS))

    def _hold(self, coro) -> None:
        """Supervision that has to wait, in a task; the checks skip this driver meanwhile."""
        self._tasks.append(self.checks.hold(self._check, coro))

    def _check(self) -> None:
        """The supervisor's period as a callback of the periodic checks (the same steps, at the
        same instants, as :meth:`_supervise_loop`).  What has to wait is held
        (:meth:`runtime.periodic.PeriodicChecks.hold`): a reconnect; or, once polling at
        another period than the checks', the loop itself (for the rest of the run)."""
        if self.lost:
            self.checks.discard(self._check)
            return
        if not self.port.connected:
            self._hold(self._supervise_reconnect())
            return
        try:
            self._supervise_step()
        except CreateLost:
            self.stop()
            self.checks.discard(self._check)
            return
        if self._period() != self.checks.period_s:
            # polling now at a period of its own: the loop, for the rest of the run, from the
            # next point of that period (this one's step is done, as the loop would have)
            self._hold(self._supervise())

    async def _supervise_reconnect(self) -> None:
        try:
            await self._reconnect()
        except CreateLost:
            self.stop()  # as _supervise: ``lost`` and ``lost_reason`` tell the run

    def _check_silence(self) -> None:
        """No valid frame for ``restart_after_s``: Start, mode and Stream again (bounded)."""
        now = self.clock.now()
        seen = max(self.last_frame_t, self._started_t)
        if now - max(seen, self._last_restart_t) < self.restart_after_s:
            return
        if self._silent_restarts >= self.restart_attempts:
            self.lost = True
            self.lost_reason = (
                f"{self.port.path}: no valid sensor data from the Create for {now - seen:.1f} s"
                f" (Start and Stream re-sent {self._silent_restarts} times)"
            )
            self._log("error", self.lost_reason)
            raise CreateLost(self.lost_reason)
        self._silent_restarts += 1
        self.restarts += 1
        self._last_restart_t = now
        self._log(
            "warn",
            f"no valid sensor data for {now - seen:.1f} s: Start and Stream again "
            f"({self._silent_restarts}/{self.restart_attempts})",
        )
        self.stop()
        self._query_pending = False
        self._query_buf.clear()
        self._init_sequence()

    async def _reconnect(self) -> None:
        self.reconnecting = True
        self._log("warn", f"serial link lost ({self.port.last_error}); reconnecting")
        for attempt in range(1, self.reconnect_attempts + 1):
            await self.clock.sleep(self.reconnect_period_s)
            if self.port.reopen():
                self._query_pending = False
                self._init_sequence()
                self._last_restart_t = self.clock.now()  # the silence check starts afresh
                self._log("info", f"serial link back after {attempt} attempt(s)")
                self.reconnecting = False
                return
        self.lost = True
        self.reconnecting = False
        self.lost_reason = (
            f"{self.port.path}: serial link lost ({self.port.last_error}); "
            f"gave up reconnecting after {self.reconnect_attempts} attempts"
        )
        self._log("error", self.lost_reason)
        raise CreateLost(self.lost_reason)

    def _log(self, level: str, text: str) -> None:
        getattr(log, "warning" if level == "warn" else level)("create: %s", text)
        if self.bus is not None:
            self.bus.publish(LogLine(self.clock.now(), level, "create", text))
