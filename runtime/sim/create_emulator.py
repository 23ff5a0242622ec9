"""An iRobot Create 1 emulator speaking the Open Interface (OI v2) byte for byte.

The emulator is transport-free: :meth:`CreateEmulator.feed` takes the bytes a client sent,
:meth:`CreateEmulator.tick` advances it by one physics tick and returns the bytes the robot sends
back (sensor replies and stream frames).  :class:`runtime.sim.robot.SimRobot` moves those bytes
over a pseudo-terminal.

Behaviour, following the Create Open Interface manual (v2)
----------------------------------------------------------
* Modes: the robot powers up in Off and ignores everything but Start (128).  Start -> Passive;
  Safe (131, and the legacy Control 130) -> Safe; Full (132) -> Full; Safe/Full need Start first.
  Passive accepts sensor, stream, song-definition, script and wait commands but ignores
  actuator commands (Drive, Drive Direct, LEDs, Play, low-side drivers, outputs, IR).
  Entering Passive stops the wheels.
* Safe mode: a wheel drop stops the wheels and drops the OI to Passive (the manual: "If a safety
  condition occurs ... Create stops all motors and reverts to the Passive mode").  Full mode
  ignores wheel drops.
* Drive (137): velocity -500..500 mm/s, radius -2000..2000 mm, 0x8000 and 0x7FFF straight,
  1 / -1 turn in place CCW / CW (see :func:`runtime.protocols.create_oi.wheel_velocities`).
  Drive Direct (145): right, then left wheel velocity.
* Sensors (142), Query List (149) and Stream (148): every packet 7..42 and groups 0..6.
  Stream frames go out every ``stream_period_s`` (15 ms) of sim time; an empty Stream command
  stops it; Pause/Resume (150) pauses and resumes it.
* Distance (19) and angle (20) are "since the last request": the emulator integrates encoder
  travel as floats and a request (a Sensors/Query List reply or a stream frame containing the
  packet) reports the value truncated toward zero and saturated to +-32767 (the packet's
  range: -32768..32767).  Angle = (right - left) mm * 180 / (pi * 258), from the encoders,
  so wheel-base error and slip make it wrong; and like the Create 1 firmware the fractional
  remainder of the angle is lost on every request (``angle_keep_remainder: false``), so a slow
  turn polled often reads too small, even 0.  Distance keeps its remainder by default.
* Scripts: Script (152) stores up to 100 bytes; Play Script (153) pushes them in front of the
  input queue (the manual: it "loads a previously defined OI script into the serial input
  queue"); Show Script (154) sends ``[n][bytes]``.
* Waits 155-158 (time in 0.1 s, distance mm, angle deg, event): until the condition holds the
  OI does not act on further input (it stays queued); streams keep flowing and Safe-mode
  safety still acts.  Wait Distance / Wait Angle reset the distance / angle reported by
  packets 19 and 20 (as the manual notes).  Negative events wait for the inverse.
* Battery (21-26): charge drains at idle current plus a term proportional to wheel speed;
  voltage falls linearly with charge; current is negative while discharging.
* Wall (8) and wall signal (27): a ray along the right-side IR sensor (75 deg right of ahead);
  "wall" within 5 cm, signal 4095 * exp(-d / 4 cm).  Cliff sensors always see carpet.
* Bytes that are not an opcode are ignored, as the Create does.  Baud (129) is accepted and
  ignored (the pty has no line rate).  Demo/Spot/Cover/Cover-and-Dock are accepted and ignored.
"""

from __future__ import annotations

import math

from runtime.protocols import create_oi as oi
from runtime.protocols.create_oi import Mode, Opcode
from runtime.sim.config import CreateConfig
from runtime.sim.world import World

_ACTUATOR_OPS = {
    Opcode.DRIVE,
    Opcode.DRIVE_DIRECT,
    Opcode.LEDS,
    Opcode.PLAY,
    Opcode.LOW_SIDE_DRIVERS,
    Opcode.PWM_LOW_SIDE_DRIVERS,
    Opcode.DIGITAL_OUTPUTS,
    Opcode.SEND_IR,
}
DEG_PER_MM = 180.0 / (math.pi * oi.WHEEL_BASE_MM)  # rad = (right - left) / 258 mm
_CLIFF_SIGNALS = {28: 1210, 29: 1365, 30: 1342, 31: 1188}  # carpet seen by the cliff sensors
MAX_INPUT_BYTES = 1 << 16
# Commands executed per tick at most.  A script that plays itself (153 inside its own body, the
# OI manual's way to loop a script) would otherwise spin forever inside one tick and freeze the
# simulator; with the budget it loops across ticks, as on the robot.  At 57600 baud a client
# can send ~30 bytes per 5 ms tick, so real traffic never meets the limit.
MAX_COMMANDS_PER_TICK = 256
_BASE_VALUES = {**{i: 0 for i in oi.PACKETS}, **_CLIFF_SIGNALS}
# Module constants for the per-tick mode tests: an IntEnum member read from its class costs
# 80 ns in Python 3.11, three times a global's, and the tick reads four 30 000 times a run
_OFF, _SAFE = Mode.OFF, Mode.SAFE
_DRIVING = (Mode.SAFE, Mode.FULL)
_NOT_CHARGING = int(oi.ChargingState.NOT_CHARGING)


def _s16(b: bytes | bytearray, i: int) -> int:
    v = (b[i] << 8) | b[i + 1]
    return v - 0x10000 if v >= 0x8000 else v


class CreateEmulator:
    def __init__(self, world: World, config: CreateConfig | None = None):
        self.world = world
        self.config = config or CreateConfig()
        self.mode = Mode.OFF
        self.inbuf = bytearray()
        self.now = 0.0
        # distance / angle since the last request, float mm / deg
        self.distance_acc = 0.0
        self.angle_acc = 0.0
        # waits
        self._wait: tuple | None = None
        self._wait_dist = 0.0
        self._wait_angle = 0.0
        # stream
        self.stream_ids: tuple[int, ...] = ()
        self.stream_paused = False
        self._next_stream: float | None = None
        # actuators
        self.req_velocity = 0
        self.req_radius = 0
        self.req_right = 0
        self.req_left = 0
        self.led_bits = 0
        self.power_color = 0
        self.power_intensity = 0
        self.songs: dict[int, list[tuple[int, int]]] = {}
        self.song_number = 0
        self._song_end = -1.0
        self.script = b""
        # battery
        self.charge_mah = min(self.config.battery_initial_mah, self.config.battery_capacity_mah)
        self.current_ma = -self.config.idle_current_ma
        # hook for fault injection: called with each stream frame, may return altered bytes
        self.frame_filter = None
        self.commands_seen = 0
        self._applied = (0, 0)
        self._encoders: dict[tuple, tuple] = {}
        # Unframed delivery (the fast engine): a list that receives each stream frame's packet
        # values (the dict a driver decodes from the frame) instead of the frame's bytes.
        self.unframed: list | None = None

    # --- input ------------------------------------------------------------------------------
    def feed(self, data: bytes) -> None:
        self.inbuf += data
        if len(self.inbuf) > MAX_INPUT_BYTES:  # a real UART would overrun; keep the newest
            del self.inbuf[: len(self.inbuf) - MAX_INPUT_BYTES]

    # --- one tick -------------------------------------------------------------------------
    def tick(self, now: float, dt: float) -> bytes:
        """Apply queued commands at ``now``, integrate ``dt`` of physics, return output bytes."""
        self.now = now
        out = bytearray()
        if self.inbuf:  # nothing to parse in most ticks: the call is skipped
            self._process_input(out)
        self._apply_wheels()
        self.world.step(dt)
        w = self.world
        dl_mm = w.enc_left * 1000.0
        dr_mm = w.enc_right * 1000.0
        dd = 0.5 * (dl_mm + dr_mm)
        da = (dr_mm - dl_mm) * DEG_PER_MM
        self.distance_acc += dd
        self.angle_acc += da
        self._wait_dist += dd
        self._wait_angle += da
        self._drain_battery(dt)
        self.now = now + dt
        self._safety()
        nxt = self._next_stream
        if self.streaming and (nxt is None or self.now + 1e-9 >= nxt):
            if self.unframed is not None:
                enc, want, consume = self._encoder(self.stream_ids)
                self.unframed.append(self.sensor_values(consume, want))
            else:
                frame = self._stream_frame()
                if self.frame_filter is not None:
                    frame = self.frame_filter(frame)
                out += frame
            # First frame at the end of the tick that started the stream, then every period.
            period = self.config.stream_period_s
            nxt = self.now + period if nxt is None else nxt + period
            if nxt < self.now:  # never burst to catch up
                nxt = self.now + period
            self._next_stream = nxt
        return bytes(out) if out else b""

    @property
    def streaming(self) -> bool:
        """A stream is on: its frames go out every ``stream_period_s``."""
        return bool(self.stream_ids) and not self.stream_paused and self.mode != _OFF

    def wheel_request(self) -> tuple[int, int]:
        """The wheel speeds (mm/s, left and right) the mode lets the last Drive have."""
        return (self.req_left, self.req_right) if self.mode in _DRIVING else (0, 0)

    def wheels_applied(self) -> bool:
        """The world's wheel command is :meth:`wheel_request` (no tick has to set it)."""
        return self.wheel_request() == self._applied

    def _apply_wheels(self) -> None:
        want = self.wheel_request()
        if want != self._applied:
            self._applied = want
            self.world.set_wheel_command(want[0] / 1000.0, want[1] / 1000.0)

    def _drain_battery(self, dt: float) -> None:
        c = self.config
        w = self.world
        speed = 0.5 * (abs(w.v_left) + abs(w.v_right))
        self.current_ma = -(c.idle_current_ma + c.drive_current_ma_per_m_s * speed)
        self.charge_mah = max(0.0, self.charge_mah + self.current_ma * dt / 3600.0)

    def _safety(self) -> None:
        if self.mode == _SAFE and self.world.lifted:
            self._stop()
            self.mode = Mode.PASSIVE

    def _stop(self) -> None:
        self.req_velocity = self.req_radius = self.req_left = self.req_right = 0
        self._applied = (0, 0)
        self.world.set_wheel_command(0.0, 0.0)

    # --- command parsing ---------------------------------------------------------------------
    def _process_input(self, out: bytearray) -> None:
        buf = self.inbuf
        executed = 0
        while buf and executed < MAX_COMMANDS_PER_TICK:
            if self._wait is not None and not self._wait_done():
                return
            self._wait = None
            n = oi.command_length(buf, 0)
            if n == -1:  # not an opcode: the Create ignores it
                del buf[:1]
                continue
            if n is None or len(buf) < n:
                return
            cmd = bytes(buf[:n])
            del buf[:n]
            self.commands_seen += 1
            executed += 1
            self._execute(cmd, out)

    def _execute(self, cmd: bytes, out: bytearray) -> None:
        op = cmd[0]
        m = self.mode
        if op == Opcode.START:
            self._enter_passive()
            return
        if m == Mode.OFF:
            return
        if op in _ACTUATOR_OPS and m == Mode.PASSIVE:
            return
        if op in (Opcode.SAFE, Opcode.CONTROL):
            self.mode = Mode.SAFE
        elif op == Opcode.FULL:
            self.mode = Mode.FULL
        elif op == Opcode.DRIVE:
            v = _s16(cmd, 1)
            r = (cmd[3] << 8) | cmd[4]
            left, right = oi.wheel_velocities(v, r)
            self.req_velocity = max(-500, min(500, v))
            self.req_radius = r - 0x10000 if r >= 0x8000 else r
            self.req_left, self.req_right = int(round(left)), int(round(right))
        elif op == Opcode.DRIVE_DIRECT:
            self.req_right = max(-500, min(500, _s16(cmd, 1)))
            self.req_left = max(-500, min(500, _s16(cmd, 3)))
            self.req_velocity = (self.req_right + self.req_left) // 2
            self.req_radius = 0
        elif op == Opcode.LEDS:
            self.led_bits, self.power_color, self.power_intensity = cmd[1], cmd[2], cmd[3]
        elif op == Opcode.SONG:
            num = cmd[1] & 0x0F
            count = cmd[2]
            if 1 <= count <= 16:
                self.songs[num] = [(cmd[3 + 2 * i], cmd[4 + 2 * i]) for i in range(count)]
        elif op == Opcode.PLAY:
            num = cmd[1] & 0x0F
            if num in self.songs and self.now >= self._song_end:
                self.song_number = num
                self._song_end = self.now + sum(d for _, d in self.songs[num]) / 64.0
        elif op == Opcode.SENSORS:
            if cmd[1] in oi.GROUPS or cmd[1] in oi.PACKETS:
                out += self._read_packets((cmd[1],))
        elif op == Opcode.QUERY_LIST:
            ids = [p for p in cmd[2:] if p in oi.GROUPS or p in oi.PACKETS]
            out += self._read_packets(ids)
        elif op == Opcode.STREAM:
            ids, size = [], 0
            for p in cmd[2:]:
                if p in oi.GROUPS or p in oi.PACKETS:
                    size += 1 + oi.packet_size(p)
                    if size > 255:  # a frame's length byte cannot say more
                        break
                    ids.append(p)
            self.stream_ids = tuple(ids)
            self.stream_paused = False
            self._next_stream = None  # first frame at the end of this tick
        elif op == Opcode.PAUSE_RESUME_STREAM:
            self.stream_paused = cmd[1] == 0
            if not self.stream_paused:
                self._next_stream = None
        elif op == Opcode.SCRIPT:
            self.script = cmd[2:]
        elif op == Opcode.PLAY_SCRIPT:
            self.inbuf[:0] = self.script
            if len(self.inbuf) > MAX_INPUT_BYTES:  # a script playing itself mid-body grows it
                del self.inbuf[MAX_INPUT_BYTES:]
        elif op == Opcode.SHOW_SCRIPT:
            out += bytes([len(self.script)]) + self.script
        elif op == Opcode.WAIT_TIME:
            self._wait = ("time", self.now + cmd[1] / 10.0)
        elif op == Opcode.WAIT_DISTANCE:
            self._wait_dist = 0.0
            self.distance_acc = 0.0
            self._wait = ("distance", _s16(cmd, 1))
        elif op == Opcode.WAIT_ANGLE:
            self._wait_angle = 0.0
            self.angle_acc = 0.0
            self._wait = ("angle", _s16(cmd, 1))
        elif op == Opcode.WAIT_EVENT:
            ev = cmd[1] - 256 if cmd[1] >= 128 else cmd[1]
            self._wait = ("event", ev)
        # Baud, Demo, Spot, Cover, Cover and Dock, low-side drivers, outputs, IR: accepted, no-op.

    def _enter_passive(self) -> None:
        self._stop()
        self.mode = Mode.PASSIVE

    def _wait_done(self) -> bool:
        kind, arg = self._wait
        if kind == "time":
            return self.now + 1e-9 >= arg
        if kind == "distance":
            return self._wait_dist >= arg if arg >= 0 else self._wait_dist <= arg
        if kind == "angle":
            return self._wait_angle >= arg if arg >= 0 else self._wait_angle <= arg
        ev = arg
        state = self._event_state(abs(ev))
        return (not state) if ev < 0 else state

    def _event_state(self, ev: int) -> bool:
        w = self.world
        E = oi.Event
        table = {
            E.WHEEL_DROP: w.lifted,
            E.FRONT_WHEEL_DROP: w.wheel_drop["caster"],
            E.LEFT_WHEEL_DROP: w.wheel_drop["left"],
            E.RIGHT_WHEEL_DROP: w.wheel_drop["right"],
            E.BUMP: w.bump_left or w.bump_right,
            E.LEFT_BUMP: w.bump_left,
            E.RIGHT_BUMP: w.bump_right,
            E.OI_MODE_PASSIVE: self.mode == Mode.PASSIVE,
        }
        return bool(table.get(ev, False))

    # --- sensor values ------------------------------------------------------------------------
    def sensor_values(
        self, consume: tuple[int, ...] = (), want: frozenset[int] | set[int] = frozenset(oi.PACKETS)
    ) -> dict[int, int]:
        """Values of the single packets 7..42; 19/20 are reset if listed in ``consume``.

        ``want`` lists the packets that will be sent, so costly ones (the wall sensor's ray)
        are only computed when asked for."""
        w = self.world
        c = self.config
        bits = 0
        if w.bump_right:
            bits |= oi.BUMP_RIGHT
        if w.bump_left:
            bits |= oi.BUMP_LEFT
        if w.lifted:  # a wheel dropped (World.set_wheel_drop sets both)
            drop = w.wheel_drop
            if drop["right"]:
                bits |= oi.WHEELDROP_RIGHT
            if drop["left"]:
                bits |= oi.WHEELDROP_LEFT
            if drop["caster"]:
                bits |= oi.WHEELDROP_CASTER
        frac = self.charge_mah / c.battery_capacity_mah
        voltage = c.voltage_empty_mv + frac * (c.voltage_full_mv - c.voltage_empty_mv)
        voltage += 0.25 * self.current_ma  # internal resistance ~0.25 ohm
        v = self.packet_values(
            bits,
            self._report("distance", 19 in consume),
            self._report("angle", 20 in consume),
            int(round(voltage)),
            int(round(self.current_ma)),
            int(self.charge_mah),
            self.now,
        )
        if 8 in want or 27 in want:
            # Right-side IR wall sensor: "wall seen" within ~5 cm; the analog signal falls off
            # with distance (0..4095).
            d = w.wall_sensor_range()
            v[8] = 1 if d <= 0.05 else 0
            v[27] = 0 if d == math.inf else int(4095 * math.exp(-d / 0.04))
        return v

    def packet_values(
        self,
        bits: int,
        distance: int,
        angle: int,
        voltage_mv: int,
        current_ma: int,
        charge_mah: int,
        now: float,
    ) -> dict[int, int]:
        """The single packets 7..42 of a report at ``now`` (without the wall sensor's 8 and
        27), given the values that change from tick to tick; the rest is the emulator's state
        and its config.  Shared by :meth:`sensor_values` and the fast engine's compiled tick
        (:mod:`runtime.simscore.device_kernel`), which computes the changing ones itself."""
        c = self.config
        v = dict(_BASE_VALUES)
        v[7] = bits
        v[17] = 255  # no IR character received
        v[19] = distance
        v[20] = angle
        v[21] = _NOT_CHARGING
        v[22] = voltage_mv
        v[23] = current_ma
        v[24] = int(round(c.battery_temp_c))
        v[25] = charge_mah
        v[26] = int(round(c.battery_capacity_mah))
        v[35] = int(self.mode)
        v[36] = self.song_number
        v[37] = 1 if now < self._song_end else 0
        v[38] = len(self.stream_ids)
        v[39] = self.req_velocity
        v[40] = self.req_radius
        v[41] = self.req_right
        v[42] = self.req_left
        return v

    def _report(self, which: str, consume: bool) -> int:
        acc = self.distance_acc if which == "distance" else self.angle_acc
        val = int(acc)  # toward zero, then saturated to the packet's int16
        if val > 32767:
            val = 32767
        elif val < -32768:
            val = -32768
        if consume:
            keep = (
                self.config.distance_keep_remainder
                if which == "distance"
                else self.config.angle_keep_remainder
            )
            rest = acc - val if keep and -32768 < val < 32767 else 0.0
            if which == "distance":
                self.distance_acc = rest
            else:
                self.angle_acc = rest
        return val

    def _encoder(self, ids) -> tuple[oi.FrameEncoder, frozenset[int], tuple[int, ...]]:
        key = tuple(ids)
        got = self._encoders.get(key)
        if got is None:
            enc = oi.FrameEncoder(key, oi.CHECKSUM_INCLUDES_HEADER)
            want = frozenset(enc.singles)
            got = (enc, want, tuple(s for s in (19, 20) if s in want))
            # Cached: the few short lists a client streams or polls again and again.  A long
            # one (up to 255 groups, 13 000 values) is built when asked, so the cache stays
            # small whatever a client sends.
            if len(self._encoders) < 256 and len(key) <= 32:
                self._encoders[key] = got
        return got

    def _read_packets(self, ids) -> bytes:
        enc, want, consume = self._encoder(ids)
        return enc.data(self.sensor_values(consume, want))

    def _stream_frame(self) -> bytes:
        enc, want, consume = self._encoder(self.stream_ids)
        return enc.frame(self.sensor_values(consume, want))


__all__ = ["CreateEmulator"]
