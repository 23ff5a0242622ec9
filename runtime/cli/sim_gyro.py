"""``robot-sim gyro``: serve the emulated Arduino Nano + ITG-3200 on a pseudo-terminal."""

from __future__ import annotations

from runtime.cli.sim_create import register_server

EPILOG = """examples:
  robot-sim gyro                   # prints the device path, then serves until killed
  robot-sim gyro --seed 4 --config sim.yaml

Opening the port "resets the Nano": after ~1.5 s the banner appears, then one line per sample:
  $GZ,<seq>,<t_us>,<raw_z>,<raw_temp>*<xor>   (see runtime/protocols/gyro_line.py)
"""


def register(subparsers) -> None:
    register_server(
        subparsers,
        "gyro",
        help="serve the emulated Arduino Nano + ITG-3200 gyro on a pty",
        description="Serve the emulated gyro (Arduino Nano + ITG-3200) on a pseudo-terminal.",
        epilog=EPILOG,
    )
