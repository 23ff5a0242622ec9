"""The gyro driver against the Nano emulator over a pty: boot banner, bias calibration while
standing still, yaw integration, corrupt lines, and gyro loss -> the Create's angle."""

import asyncio
import math

import pytest

from runtime.bus import Bus
from runtime.clock import SimClock
from runtime.drivers.create import CreateDriver
from runtime.drivers.gyro import GyroDriver
from runtime.drivers.serial_port import CountingSerial
from runtime.lockstep import LockstepPump, PumpedPort
from runtime.periodic import PeriodicChecks
from runtime.pipeline.odometry import AngleFallback, OdometryFuser
from runtime.sim.config import SimConfig
from runtime.sim.default_world import corridor_site
from runtime.sim.robot import SimRobot


def run_robot(cfg, body, seed=0, max_s=60.0, checks=False):
    """``checks``: the drivers' supervisors and the heading fallback on the shared periodic
    checks, as robot-run wires them (else each in a task of its own)."""

    async def go():
        sim = SimRobot(corridor_site(width_m=3.0), config=cfg, seed=seed)
        clock, bus = SimClock(), Bus()
        shared = PeriodicChecks(clock) if checks else None
        cport = CountingSerial(sim.create_port_path, 57600, "create")
        gport = CountingSerial(sim.gyro_port_path, 115200, "gyro")
        create = CreateDriver(cport, clock, bus, checks=shared)
        gyro = GyroDriver(gport, clock, bus, calibration_s=2.0, reconnect_attempts=3, checks=shared)
        odom = OdometryFuser(gyro, bus)
        create.listeners.append(odom.on_create)
        pump = LockstepPump(
            sim,
            clock,
            [PumpedPort("create", cport, create.poll), PumpedPort("gyro", gport, gyro.poll)],
            bus,
        )

        async def main():
            ticker = asyncio.ensure_future(shared.run()) if shared is not None else None
            await create.start()
            await gyro.start()
            if shared is not None:
                shared.add(AngleFallback(gyro, create).check)
                fb = ticker
            else:
                fb = asyncio.ensure_future(AngleFallback(gyro, create).run(clock))
            try:
                return await body(create, gyro, odom, clock, sim)
            finally:
                fb.cancel()

        task = asyncio.ensure_future(main())
        try:
            await pump.run(task.done, max_sim_s=max_s)
            return task.result()
        finally:
            if not task.done():
                task.cancel()
            await create.close()
            await gyro.close()
            sim.close()

    return asyncio.run(go())


async def turn(create, clock, seconds, ccw=True):
    create.turn(100, ccw)
    await clock.sleep(seconds)
    create.stop()
    await clock.sleep(0.3)


def test_bias_is_calibrated_at_rest_and_the_yaw_follows_the_turn():
    cfg = SimConfig().model_copy(deep=True)
    cfg.gyro.bias_sigma_dps = 3.0  # a large per-run offset the driver must remove

    async def body(create, gyro, odom, clock, sim):
        true_bias = sim.gyro.bias_dps
        est_bias = gyro.bias_raw / gyro.lsb_per_dps
        th0 = sim.truth_pose()[2]
        await turn(create, clock, 3.0)
        th1 = sim.truth_pose()[2]
        return true_bias, est_bias, gyro.banner, gyro.yaw, th1 - th0, odom.source

    true_bias, est_bias, banner, yaw, true_turn, source = run_robot(cfg, body, seed=2)
    assert banner is not None and banner.rate_hz == 100
    assert abs(true_bias) > 0.3
    assert abs(est_bias - true_bias) < 0.1  # deg/s: 2 s of 100 Hz samples at 0.38 deg/s rms
    true_turn = math.atan2(math.sin(true_turn), math.cos(true_turn))
    assert abs(true_turn) > math.radians(60)
    assert abs(yaw - true_turn) < math.radians(3.0)  # the 1.5 % scale error and noise
    assert source == "gyro"


def test_corrupt_lines_are_counted_and_skipped():
    cfg = SimConfig().model_copy(deep=True)
    cfg.faults.gyro.corrupt_line_prob = 0.1

    async def body(create, gyro, odom, clock, sim):
        await clock.sleep(3.0)
        return gyro.errors, sim.corrupt_lines_sent, gyro.samples

    errors, sent, samples = run_robot(cfg, body, seed=4)
    assert sent > 20
    assert errors == sent
    assert samples > 400


@pytest.mark.parametrize("checks", [False, True], ids=["own-tasks", "shared-checks"])
def test_gyro_loss_falls_back_to_the_create_angle(checks):
    cfg = SimConfig().model_copy(deep=True)
    cfg.faults.gyro.disconnect_at_s = 6.0  # after boot (1.5 s) and calibration (2 s)

    async def body(create, gyro, odom, clock, sim):
        while clock.now() < 6.5:
            await clock.sleep(0.05)
        healthy_after_loss = gyro.healthy
        ang0 = odom.ang_total
        th0 = sim.truth_pose()[2]
        await turn(create, clock, 2.0)
        d_true = sim.truth_pose()[2] - th0
        _, d_ang, used_create = odom.take_delta()
        return (
            healthy_after_loss,
            odom.source,
            odom.ang_total - ang0,
            d_true,
            used_create,
            create.polling,
        )

    healthy, source, d_ang, d_true, used_create, polling = run_robot(
        cfg, body, seed=5, checks=checks
    )
    assert healthy is False
    assert polling is True  # reporting every 0.1 s so the truncated angle stays useful
    assert source == "create"
    assert used_create is True
    # The Create's own angle still measures the turn, only worse than the gyro did.
    assert abs(d_true) > math.radians(40)
    assert abs(d_ang - d_true) < 0.25 * abs(d_true)
