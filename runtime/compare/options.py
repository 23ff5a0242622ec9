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


PHASES = ("main", "held-out", "all")


@dataclass(frozen=True)
class StudyOptions:
    """A declared experiment (:mod:`runtime.compare.study`): the ``design`` (``two-sites`` or
    a YAML file), the report folder ``output`` (its ``runs/`` is the run cache), overrides of
    the design's ``engines``, ``seeds`` and ``held_out_seeds``, ``jobs`` runs at a time,
    ``waypoints`` (the first N of each route only: smoke tests), the ``phase`` to run,
    ``dry_run`` (the plan only), ``report_only`` (the report from the cache, nothing run),
    ``rerun_stale`` (make cached runs from other code again), ``held_out_placement`` (skip
    the choice), ``nice`` (robot-run's niceness), ``command`` (for the report)."""

    design: str | None = None
    output: Path = Path("experiment")
    engines: list[str] | None = None
    seeds: int | None = None
    held_out_seeds: int | None = None
    jobs: int = 2
    waypoints: int | None = None
    phase: str = "all"
    dry_run: bool = False
    report_only: bool = False
    rerun_stale: bool = False
    keep_recordings: bool = False
    held_out_placement: str | None = None
    nice: int = 0
    command: str = ""

    def check(self) -> None:
        for e in self.engines or []:
            _check_engine(e)
        if self.phase not in PHASES:
            raise InputError("<arg>", f"unknown phase {self.phase!r} (choose from "
                             f"{', '.join(PHASES)})", "--phase")  # fmt: skip
        for flag, v, lo, hi in (("--seeds", self.seeds, 1, 1000),
                                ("--held-out-seeds", self.held_out_seeds, 2, 1000),
                                ("--jobs", self.jobs, 1, 64),
                                ("--waypoints", self.waypoints, 2, 1000),
                                ("--nice", self.nice, 0, 19)):  # fmt: skip
            if v is not None and not lo <= v <= hi:
                raise InputError("<arg>", f"must be in {lo}..{hi}, got {v}", flag)
        if self.output.exists() and not self.output.is_dir():
            raise InputError(str(self.output), "not a directory", "--output")
        if self.dry_run and self.report_only:
            raise InputError("<arg>", "--dry-run and --report-only exclude each other",
                             "--dry-run")  # fmt: skip


def _check_engine(engine: str) -> None:
    if engine not in ENGINES:
        raise InputError("<arg>", f"unknown engine {engine!r} (choose from {', '.join(ENGINES)})",
                         "--engine")


__all__ = ["ENGINES", "PHASES", "CompareOptions", "ExperimentOptions", "Simulation", "StudyOptions"]
