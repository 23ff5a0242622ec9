"""The simulated robot as a :class:`~runtime.platform.base.Platform`.

A :class:`~runtime.sim.robot.SimRobot` serves the Create and the gyro on two pseudo-terminals,
the simulator's cameras render the site, time is a :class:`~runtime.clock.SimClock`, and the
:class:`~runtime.lockstep.LockstepPump` moves it only when the runtime is quiescent, so a
``--seed`` run is bit-identical and runs as fast as the CPU allows.
"""

from __future__ import annotations

import asyncio
import contextlib
from collections.abc import Callable, Coroutine

from runtime.clock import SimClock, sleep_aligned
from runtime.drivers.camera import SimCameraDevice
from runtime.drivers.serial_port import CountingSerial
from runtime.lockstep import LockstepPump, PumpedPort
from runtime.messages import GroundTruth


class SimPlatform:
    name = "sim"
    measure = None  # the simulator knows the truth: nobody measures by hand

    def __init__(
        self,
        site,
        placement,
        rig,
        bus,
        jobs=None,
        sim_config=None,
        seed: int = 0,
        camera_unplug: dict | None = None,
        tick_s: float = 0.005,
        realtime: bool = False,
        max_sim_s: float | None = None,
    ) -> None:
        from runtime.sim.robot import SimRobot

        self.clock = SimClock()
        self.robot = SimRobot(site, placement, sim_config, seed=seed)
        self.truth = self.robot.truth_pose
        self.rig = rig
        self.bus = bus  # the pump waits for it to be idle; the true pose is published on it
        self.jobs = jobs  # ... and for the detection jobs to be done
        self.seed = seed
        self.camera_unplug = dict(camera_unplug or {})  # {camera index: (t_unplug, t_replug|None)}
        self.tick_s = tick_s
        self.realtime = realtime
        self.max_sim_s = max_sim_s
        self.pump: LockstepPump | None = None
        self._ports: list[PumpedPort] = []

    def serial_port(self, name: str, baudrate: int) -> CountingSerial:
        path = {"create": self.robot.create_port_path, "gyro": self.robot.gyro_port_path}[name]
        return CountingSerial(path, baudrate, name)

    def serve(self, port: CountingSerial, poll: Callable[[], int]) -> None:
        # The pump reads the ports itself, in this order, every tick.
        self._ports.append(PumpedPort(port.name, port, poll))

    def cameras(self, on_log: Callable[[str, str], None]) -> list[SimCameraDevice]:
        from runtime.sim.camera_device import SimCamera

        devs = []
        for mount in self.rig:
            i = mount.index
            unplug = self.camera_unplug.get(i)

            def factory(i=i, unplug=unplug):
                kw = {}
                if unplug is not None:
                    kw["unplug_at"] = unplug[0]
                    if len(unplug) > 1 and unplug[1] is not None:
                        kw["replug_at"] = unplug[1]
                return SimCamera(self.robot, self.rig, i, seed=self.seed, **kw)

            devs.append(SimCameraDevice(i, factory, self.clock, on_log=on_log, pool=self.jobs))
        return devs

    def background(self) -> list[Coroutine]:
        return [self._publish_truth()]

    async def _publish_truth(self) -> None:
        # The true pose at 10 Hz for the recording (never read by the robot).
        while True:
            x, y, th = self.robot.truth_pose()
            self.bus.publish(GroundTruth(self.clock.now(), float(x), float(y), float(th)))
            await sleep_aligned(self.clock, 0.1)

    async def run(self, main: asyncio.Task, status: Callable[[], None]) -> list[str]:
        interrupted: list[str] = []
        self.pump = LockstepPump(
            self.robot,
            self.clock,
            self._ports,
            self.bus,
            self.jobs,
            tick=self.tick_s,
            realtime=self.realtime,
        )

        # Bus subscribers of the recorder/logger are ours to wait for; nothing else.
        def done() -> bool:
            # Every pump step: status keeps to its wall-clock rate itself.  (Counting steps
            # instead gave one line per 6-20 s with --realtime, where a step is one control
            # period of sim time and takes that long in wall time.)
            status()
            return main.done()

        pump_task = asyncio.ensure_future(self.pump.run(done, max_sim_s=self.max_sim_s))
        try:
            await asyncio.wait({main, pump_task}, return_when=asyncio.FIRST_COMPLETED)
        except asyncio.CancelledError:
            interrupted.append("cancelled")
            main.cancel()
        if pump_task.done() and not main.done():
            pump_task.result()  # raises PumpStalled
            main.cancel()  # max_sim_s reached
            interrupted.append(f"simulated time limit {self.max_sim_s} s")
            # Let it finish cancelling: result() of a task still cancelling raises
            # InvalidStateError (``--max-sim-s`` ended a run in that one-line error).
            await asyncio.wait({main}, timeout=5.0)
        elif not pump_task.done():
            pump_task.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await pump_task
        return interrupted

    def deliver_stop(self) -> None:
        with contextlib.suppress(Exception):
            self.robot.poll_input()  # the emulator takes the stop before it is torn down

    def timings(self) -> dict:
        if self.pump is None:
            return {}
        ps = self.pump.stats
        return {
            "pump_ticks": ps.ticks,
            "pump_steps": ps.steps,
            "pump_drain_waits": ps.drain_waits,
            "pump_step_s": round(ps.step_s, 3),
            "pump_drain_s": round(ps.drain_s, 3),
            "pump_settle_s": round(ps.settle_s, 3),
        }

    def close(self) -> None:
        self.robot.close()
