"""Physics + emulator speed: sim time per wall time, stepping at the real rates.

``physics_speed()`` builds a SimRobot on the bundled site (or the built-in corridor), opens both
ports with pyserial like a client, puts the Create in Full mode driving a slow arc with a
3-packet stream (every 15 ms) while the gyro prints 100 lines/s, and steps in 0.1 s chunks,
draining the clients between chunks.  The wall-clock ratio depends on how loaded the machine is;
``cpu_ratio_median`` (sim time per CPU second of this process) does not.  The figures include
the pty writes and the client reads.
``robot-sim bench`` (the camera helper's command) prints it next to the render speed.
"""

from __future__ import annotations

import statistics
import time


def _drain(ser) -> int:
    n = 0
    while True:
        d = ser.read(65536)
        if not d:
            return n
        n += len(d)


def physics_speed(seconds: float = 20.0, repeats: int = 3, seed: int = 0) -> dict:
    """Median sim-time / wall-time ratio of stepping world + Create + gyro (goal >= 100x)."""
    import serial

    from runtime.protocols import create_oi as oi
    from runtime.sim.default_world import corridor_site
    from runtime.sim.robot import SimRobot

    ratios, walls, physics_only, cpu_ratios = [], [], [], []
    for rep in range(repeats):
        site = corridor_site(length_m=12.0, width_m=12.0)
        start = (6.0, 5.0, 0.0)  # a 2 m circle around (6, 7): open floor, never a wall
        with SimRobot(site, seed=seed + rep, start_pose=start) as robot:
            c = serial.Serial(robot.create_port_path, oi.BAUD, timeout=0)
            g = serial.Serial(robot.gyro_port_path, 115200, timeout=0)
            try:
                c.write(oi.start() + oi.full() + oi.drive(250, 2000) + oi.stream([7, 19, 20]))
                c.flush()
                time.sleep(0.02)
                robot.step(0.005)
                t0 = time.perf_counter()
                c0 = time.process_time()
                t_end = robot.now + seconds
                while robot.now < t_end - 1e-9:
                    robot.step(min(0.1, t_end - robot.now))
                    _drain(c)
                    _drain(g)
                wall = time.perf_counter() - t0
                cpu = time.process_time() - c0
            finally:
                c.close()
                g.close()
            walls.append(wall)
            ratios.append(seconds / wall)
            cpu_ratios.append(seconds / max(cpu, 1e-9))
            # Physics alone (the world's step at the base tick), for comparison.
            w = robot.world
            w.set_pose(*start)
            # a gentle arc (wheel speeds 0.25 m/s ± 6.45 %): any curve exercises the physics
            w.set_wheel_command(0.25 * (1 - 0.129 / 2), 0.25 * (1 + 0.129 / 2))
            n = int(seconds / robot.config.tick_s)
            t0 = time.perf_counter()
            for _ in range(n):
                w.step(robot.config.tick_s)
            physics_only.append(seconds / (time.perf_counter() - t0))
    med = statistics.median(ratios)
    return {
        "sim_seconds": seconds,
        "repeats": repeats,
        "wall_seconds_median": statistics.median(walls),
        "realtime_ratio_median": med,
        "realtime_ratio_min": min(ratios),
        # sim time per CPU second of this process: the figure a loaded machine can't spoil
        "cpu_ratio_median": statistics.median(cpu_ratios),
        "physics_only_ratio_median": statistics.median(physics_only),
        "goal_ratio": 100.0,
        "meets_goal": med >= 100.0,
        "tick_s": 0.005,
        "stream_period_s": 0.015,
        "gyro_rate_hz": 100,
    }


__all__ = ["physics_speed"]
