"""The typed arguments of :func:`runtime.compare.comparison.compare` and
:func:`runtime.compare.experiment.run_experiment` (``robot-place compare`` and ``experiment``
parse their command lines into these; nothing else here, so registering the commands stays
cheap).  ``check()`` refuses bad values with one :class:`InputError` naming the flag."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from plumbing.errors import InputError

ENGINES = ("robot-run", "fast")


@dataclass(frozen=True)
class Simulation:
    """Simulated runs: ``runs`` per placement on seeds ``seed .. seed+runs-1`` (the same
    simulated worlds for every placement).  ``engine`` ``robot-run`` runs the full simulator
    in ``jobs`` subprocesses at a time; ``fast`` the simulation scorer's closed-loop simulator
    on ``workers`` processes.  ``waypoints``: the first N waypoints of the route only."""

    runs: int
    engine: str = "robot-run"
    seed: int = 0
    workers: int | None = None
    jobs: int = 2
    waypoints: int | None = None


@dataclass(frozen=True)
class CompareOptions:
    """What to compare: ``recordings`` (bag folders or .mcap), or ``simulate`` runs of each of
    ``placements`` (files or bundled names); the report goes to ``output``."""

    recordings: list[Path] = field(default_factory=list)
    simulate: int | None = None
    placements: list[str] | None = None
    engine: str = "robot-run"
    seed: int = 0
    waypoints: int | None = None
    allow_mixed_sites: bool = False
    force: bool = False  # use placements from attachments whose CRC fails
    output: Path = Path("compare-report")
    sim_runs: int = 10  # runs of the sim scorer per placement (0: skip it)
    workers: int | None = None
    jobs: int = 2

    def check(self) -> None:
        _check_engine(self.engine)
        if self.simulate is None and not self.recordings:
            raise InputError("<arg>", "give recordings, or --simulate N", "compare")
        if self.simulate is not None and self.recordings:
            raise InputError("<arg>", "recordings and --simulate exclude each other", "--simulate")
        if self.simulate is not None and not 1 <= self.simulate <= 1000:
            raise InputError("<arg>", f"must be in 1..1000, got {self.simulate}", "--simulate")
        if self.sim_runs < 0:
            raise InputError("<arg>", "must be >= 0", "--sim-runs")
        if self.output.exists() and not self.output.is_dir():
            raise InputError(str(self.output), "not a directory", "--output")

    def simulation(self) -> Simulation:
        assert self.simulate is not None
        return Simulation(
            self.simulate, self.engine, self.seed, self.workers, self.jobs, self.waypoints
        )


@dataclass(frozen=True)
class ExperimentOptions:
    """The thesis experiment (see :mod:`runtime.compare.experiment`): ``runs`` per placement,
    ``goal_runs`` for the goal test, ``opt_runs`` sim-scorer runs per evaluation while
    optimizing and ``opt_evals`` evaluations of the sim-score hill climb (0: off)."""

    runs: int = 5
    goal_runs: int = 20
    engine: str = "fast"
    opt_runs: int = 8
    opt_evals: int = 24
    seed: int = 0
    waypoints: int | None = None
    output: Path = Path("compare-report")
    sim_runs: int = 10
    workers: int | None = None
    jobs: int = 2

    def check(self) -> None:
        _check_engine(self.engine)
        for flag, v, lo in (
            ("--runs", self.runs, 1),
            ("--goal-runs", self.goal_runs, 2),
            ("--opt-runs", self.opt_runs, 1),
            ("--sim-runs", self.sim_runs, 0),
            ("--opt-evals", self.opt_evals, 0),
        ):
            if v < lo:
                raise InputError("<arg>", f"must be at least {lo}, got {v}", flag)

    def simulation(self, runs: int, seed: int) -> Simulation:
        return Simulation(runs, self.engine, seed, self.workers, self.jobs, self.waypoints)


def _check_engine(engine: str) -> None:
    if engine not in ENGINES:
        raise InputError("<arg>", f"unknown engine {engine!r} (choose from {', '.join(ENGINES)})",
                         "--engine")


__all__ = ["ENGINES", "CompareOptions", "ExperimentOptions", "Simulation"]
