"""The simulation-based placement scorer (thesis §6.2, last paragraphs): ``--scorer sim``.

A placement's score is how the robot does with it: the mean waypoint error over M simulated
runs of the waypoint procedure by the fast engine (:mod:`.closed_loop`: ``robot-run``'s own
runtime — navigator, executor, drivers, odometry, filter — on the simulator's world and device
models, with the fitted detection model instead of rendered frames and the detector), with
unreached waypoints of failed runs counted as a penalty (:mod:`.score`).  Lower is better, in
metres.

Registered for ``placement`` through the entry-point group ``rctag_robot.scorers``
(``sim = "runtime.simscore:factory"`` in ``pyproject.toml``), so ``robot-place optimize ...
--scorer sim`` works while ``placement`` never imports ``runtime``.  The M runs go through the
same executors as the sweep (:func:`placement.executors.make_executor`: local worker processes
by default, ``dask=ADDRESS`` for a cluster, ``workers=0`` in-process).  Run seeds are
``seed, seed+1, ...`` — common random numbers: every placement is scored on the same M worlds
(same wheel errors, gyro errors, start error), which makes score *differences* far less noisy
than the scores themselves.

Options (``factory(**opts)`` / ``SimScorer(...)``): ``runs`` (M, 20; environment
``RCTAG_SIM_RUNS`` when not given, as ``robot-place optimize`` passes no options), ``seed`` (0;
``RCTAG_SIM_SEED``), ``filter`` (``RCTAG_SIM_FILTER``, else robot-run's default filter,
``DEFAULT_FILTER``: a placement scored for the robot is scored with the filter it runs),
``penalty_m`` (4.0), ``workers`` (CPU count; 0 inline), ``dask`` (address), ``physics_dt``
(0.03 s).

Noise: ``python -m runtime.simscore.bench`` reports the standard error against M.
"""

from __future__ import annotations

import contextlib
import math
import os
from collections.abc import Sequence

from runtime.simscore.score import DEFAULT_PENALTY_M, run_score, summarize

ENV_RUNS = "RCTAG_SIM_RUNS"  # defaults for `robot-place optimize --scorer sim` (no options there)
ENV_SEED = "RCTAG_SIM_SEED"
ENV_ROUTE = "RCTAG_SIM_ROUTE_LIMIT"
ENV_WORKERS = "RCTAG_SIM_WORKERS"
ENV_FILTER = "RCTAG_SIM_FILTER"  # a filter name or YAML (default: robot-run's, DEFAULT_FILTER)


def _checked_filter(filter: str | dict | None) -> str | dict | None:
    """The scorer's filter: ``filter``, else ``RCTAG_SIM_FILTER``, else None (robot-run's
    default), checked here so that a bad name fails in one line before any worker starts
    (in a worker it broke the process pool with a traceback)."""
    from plumbing.errors import InputError
    from runtime.localization.config import DEFAULT_FILTER, load_filter_config

    source = None
    if filter is None and os.environ.get(ENV_FILTER, "").strip():
        filter, source = os.environ[ENV_FILTER].strip(), ENV_FILTER
    try:
        load_filter_config(DEFAULT_FILTER if filter is None else filter)
    except InputError as err:
        if source is None:
            raise
        raise InputError("environment", err.problem, f"{source}={filter}") from None
    return filter


class SimScorer:
    name = "sim"

    def __init__(
        self,
        runs: int | None = None,
        seed: int | None = None,
        filter: str | dict | None = None,
        penalty_m: float = DEFAULT_PENALTY_M,
        workers: int | None = None,
        dask: str | None = None,
        physics_dt: float = 0.03,
        route_limit: int | None = None,
        executor=None,
    ) -> None:
        if runs is None:
            runs = int(os.environ.get(ENV_RUNS, "20"))
        if runs < 1:
            raise ValueError("runs must be at least 1")
        self.runs = int(runs)
        self.seed = int(os.environ.get(ENV_SEED, "0")) if seed is None else int(seed)
        if workers is None and os.environ.get(ENV_WORKERS, "").isdigit():
            workers = int(os.environ[ENV_WORKERS])
        self.filter = _checked_filter(filter)
        self.penalty_m = float(penalty_m)
        self.workers = workers
        self.dask = dask
        self.options = {"physics_dt": float(physics_dt)}
        if route_limit is None and os.environ.get(ENV_ROUTE, "").isdigit():
            route_limit = int(os.environ[ENV_ROUTE])
        if route_limit is not None:  # the first N waypoints only (tests, quick looks)
            self.options["route_limit"] = int(route_limit)
        self._executor = executor
        self._stack: contextlib.ExitStack | None = None
        self.last: dict | None = None  # the last evaluation's summary (runs, stderr, ...)

    # -- executor (kept for the scorer's lifetime: optimizers call score() many times) -------
    def _get_executor(self):
        if self._executor is None:
            from placement.executors import make_executor

            n = self.workers
            if n is None:
                n = min(self.runs, max(1, os.cpu_count() or 1))
            self._stack = contextlib.ExitStack()
            self._executor = self._stack.enter_context(make_executor(n, self.dask))
        return self._executor

    def close(self) -> None:
        if self._stack is not None:
            self._stack.close()
            self._stack = None
            self._executor = None

    def __del__(self):
        with contextlib.suppress(Exception):
            self.close()

    def _n_batches(self) -> int:
        if self.dask:
            return self.runs
        n = self.workers if self.workers is not None else (os.cpu_count() or 1)
        return max(1, min(self.runs, n))

    # -- scoring -------------------------------------------------------------------------------
    def evaluate_markers(self, site, markers, runs: int | None = None, seed: int | None = None):
        """All run results (dicts) and their summary for a marker list on ``site``."""
        from runtime.simscore.runs import markers_tuple, run_batch

        m = self.runs if runs is None else int(runs)
        s0 = self.seed if seed is None else int(seed)
        seeds = list(range(s0, s0 + m))
        nb = max(1, min(m, self._n_batches()))
        batches = [seeds[i::nb] for i in range(nb)]
        ex = self._get_executor()
        mk = markers_tuple(markers)
        futs = [ex.submit(run_batch, site, mk, b, self.filter, self.options) for b in batches]
        results = [r for f in futs for r in f.result()]
        results.sort(key=lambda r: r["seed"])
        summary = summarize(results, self.penalty_m)
        self.last = summary
        return results, summary

    def markers_for(self, problem, indices: Sequence[int]):
        """Candidate indices → markers with valid RCTag IDs (ascending, like robot-place)."""
        import codec
        from placement.placement_file import Marker

        sel = sorted(int(i) for i in problem.check_selection(indices))
        ids = codec.valid_ids()
        if len(sel) > len(ids):
            raise ValueError(f"only {len(ids)} valid RCTag IDs exist")
        c = problem.candidates
        return [
            Marker(int(ids[k]), float(c[j, 0]), float(c[j, 1]), float(c[j, 2]))
            for k, j in enumerate(sel)
        ]

    def score(self, problem, indices: Sequence[int]) -> float:
        site = getattr(problem, "site", None)
        if site is None:
            raise ValueError("the sim scorer needs a PlacementProblem built from a site")
        _, summary = self.evaluate_markers(site, self.markers_for(problem, indices))
        v = summary["score"]
        return float(v) if math.isfinite(v) else float("inf")


def factory(**opts) -> SimScorer:
    """Entry point of ``rctag_robot.scorers``: ``sim``."""
    return SimScorer(**opts)


__all__ = ["SimScorer", "factory", "run_score", "summarize"]
