"""The hardware code path (wall clock, event-loop serial readers, threaded webcam readers),
driven against the simulator running on its own in real time, as ``robot-sim create`` would
serve it.  No webcam exists here: the run must go on without them (logged, retried)."""

import asyncio

from placement.placement_file import load_placement
from runtime.pipeline.session import RunOptions, run_session
from runtime.pipeline.short_site import write_short_site
from runtime.robot_config import RobotConfig, default_robot_config
from runtime.sim.realtime import start_realtime
from runtime.sim.robot import SimRobot


def test_hardware_mode_against_a_free_running_simulator(tmp_path, monkeypatch):
    asked = []

    def operator(prompt=""):  # --measure: the operator types the hand-measured distance
        asked.append(prompt)
        return "0.12"

    monkeypatch.setattr("builtins.input", operator)
    placement = load_placement(write_short_site(tmp_path, route_x=(0.8, 1.8)))
    sim = SimRobot(placement.site, placement, seed=1)
    thread, stop = start_realtime(sim, speed=1.5)
    try:
        d = default_robot_config().model_dump()
        d["create"]["port"] = sim.create_port_path
        d["gyro"]["port"] = sim.gyro_port_path
        d["gyro"]["calibration_s"] = 1.0
        for i, c in enumerate(d["cameras"]):
            c["device"] = str(tmp_path / f"no-such-video{i}")  # distinct: duplicates are refused
        robot = RobotConfig.model_validate(d)
        opts = RunOptions(
            placement=placement,
            robot=robot,
            sim=False,
            rerun="off",
            mcap_path=tmp_path / "hw.mcap",
            handle_signals=False,
            measure=True,
        )
        rep = asyncio.run(asyncio.wait_for(run_session(opts), 120))
    finally:
        stop.set()
        thread.join(5)
        sim.close()
    assert rep.outcome.ok, rep.outcome.reason
    assert rep.sim is False
    assert len(asked) == 1 and "waypoint 1" in asked[0]
    assert rep.outcome.waypoints[-1].error_m == 0.12  # the hand measurement, recorded
    assert rep.counters["frames"] == 0 and rep.counters["camera_failures"] == {}
    assert rep.counters["create_frames"] > 100 and rep.counters["gyro_samples"] > 100
    x, y, _ = sim.truth_pose()
    # it drove there on odometry alone (wall-clock control: a loaded machine reacts late)
    assert abs(x - 1.8) < 0.5 and abs(y - 0.9) < 0.3
