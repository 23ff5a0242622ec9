"""``robot-sim create``: serve the emulated iRobot Create 1 on a pseudo-terminal in real time."""

from __future__ import annotations

import argparse
import os
import signal
import sys
import threading
from pathlib import Path

EPILOG = """examples:
  robot-sim create                         # bundled placement (cd.yaml) or the ECS site
  robot-sim create --placement cd.yaml --seed 3
  robot-sim create --site my_site.yaml --config sim.yaml --speed 2

The first line of output is the device path (a stable symlink; open it with any Create 1
client at 57600 8N1, e.g. pyserial).  Runs until SIGINT/SIGTERM.
"""


def add_common(p: argparse.ArgumentParser) -> None:
    p.add_argument("--placement", help="placement YAML or bundled name (default: cd.yaml)")
    p.add_argument("--site", help="site YAML to use without markers (instead of --placement)")
    p.add_argument("--seed", type=int, default=0, help="seed of the simulated world")
    p.add_argument("--config", help="simulator YAML (SimConfig: error model, faults)")
    p.add_argument("--speed", type=float, default=1.0, help="sim seconds per wall second")
    p.add_argument("--port-dir", help="folder for the device symlinks (default: a temp dir)")


def register_server(subparsers, which: str, help: str, description: str, epilog: str) -> None:
    """Add the ``create`` or ``gyro`` subcommand: the same options, serving one device."""
    p = subparsers.add_parser(
        which,
        help=help,
        description=description,
        epilog=epilog,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    add_common(p)
    p.set_defaults(func=lambda args: serve(args, which))


def register(subparsers) -> None:
    register_server(
        subparsers,
        "create",
        help="serve the emulated Create 1 (Open Interface) on a pty",
        description="Serve the emulated iRobot Create 1 on a pseudo-terminal, in real time.",
        epilog=EPILOG,
    )


def check_port_dir(port_dir: Path) -> None:
    """Make sure ``--port-dir`` is (or can be made) a writable folder whose ``create`` and
    ``gyro`` entries, if any, are our old device symlinks: never replace a user's file."""
    from plumbing.errors import InputError

    if port_dir.exists() and not port_dir.is_dir():
        raise InputError("--port-dir", f"{port_dir} exists and is not a folder")
    try:
        port_dir.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise InputError("--port-dir", f"cannot create {port_dir}: {err.strerror}") from None
    if not os.access(port_dir, os.W_OK | os.X_OK):
        raise InputError("--port-dir", f"{port_dir} is not writable")
    for name in ("create", "gyro"):
        entry = port_dir / name
        if entry.exists() and not entry.is_symlink():
            raise InputError(
                "--port-dir", f"{entry} exists and is not a device link; not replacing it"
            )


def serve(args: argparse.Namespace, which: str) -> int:
    """Build the SimRobot, print the device path, pace it to the wall clock until a signal."""
    from plumbing.errors import InputError
    from runtime.sim.config import load_sim_config
    from runtime.sim.default_world import default_site_and_placement
    from runtime.sim.realtime import run_realtime
    from runtime.sim.robot import SimRobot

    if not (0.01 <= args.speed <= 1000.0):
        raise InputError("--speed", f"must be in [0.01, 1000], got {args.speed}")
    if args.port_dir is not None:
        check_port_dir(Path(args.port_dir))
    config = load_sim_config(args.config)
    site, placement, desc = default_site_and_placement(args.placement, args.site)
    robot = SimRobot(site, placement, config, seed=args.seed, port_dir=args.port_dir)
    path = robot.create_port_path if which == "create" else robot.gyro_port_path
    print(path, flush=True)
    other = robot.gyro_port_path if which == "create" else robot.create_port_path
    device = robot.create_port.device if which == "create" else robot.gyro_port.device
    print(
        f"robot-sim {which}: serving {path} -> {device} ({desc}, seed {args.seed}); "
        f"the {'gyro' if which == 'create' else 'Create'} is at {other}.  Stop with Ctrl-C.",
        file=sys.stderr,
        flush=True,
    )
    stop = threading.Event()

    def on_signal(signum, frame):
        stop.set()

    old = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    failed: list[BaseException] = []

    def serve_robot() -> None:
        try:
            run_realtime(robot, stop, args.speed)
        except BaseException as err:  # noqa: BLE001 -- reported by the main thread, exit 1
            failed.append(err)
            stop.set()

    worker = threading.Thread(target=serve_robot, name="robot-sim", daemon=True)
    worker.start()
    try:
        while not stop.is_set() and worker.is_alive():
            stop.wait(0.25)
    finally:
        stop.set()
        worker.join(timeout=5.0)
        robot.close()
        for s, h in old.items():
            signal.signal(s, h)
    if failed or worker.is_alive():
        # A device that died (or hangs) must not look like a clean stop to whoever started it.
        err = failed[0] if failed else None
        cause = f"{type(err).__name__}: {err}" if err else "did not stop within 5 s"
        print(
            f"robot-sim {which}: the serving thread failed at sim time {robot.now:.3f} s: {cause}",
            file=sys.stderr,
        )
        return 1
    print(f"robot-sim {which}: stopped at sim time {robot.now:.3f} s", file=sys.stderr)
    return 0
