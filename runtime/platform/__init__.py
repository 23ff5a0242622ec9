"""What a run runs on: the simulator or the robot (:class:`Platform`), and the run's figures.

See :mod:`runtime.platform.base` for the seam, :mod:`runtime.platform.sim` and
:mod:`runtime.platform.hardware` for its two sides, :mod:`runtime.platform.run_stats` for the
run summary's counters.
"""

from runtime.platform.base import Platform
from runtime.platform.hardware import HardwarePlatform
from runtime.platform.run_stats import RunStats
from runtime.platform.sim import SimPlatform

__all__ = ["HardwarePlatform", "Platform", "RunStats", "SimPlatform"]
