"""Run a localization filter over a recording's filter calls (see :mod:`runtime.replay.inputs`).

``replay_filter(inputs, "thesis")`` builds the filter with :func:`make_filter`, resets it at the
site's start pose exactly as the live run did, then makes the recorded calls in their recorded
order, reading the estimate wherever the live run published one.  With the live run's config
and seed the result is the live run, bit for bit (``tests/runtime/test_replay_exact.py``).

``observations`` may replace the recorded detections (``--redetect``, counterfactual
placements): a dict ``{observation number: (ids, cameras[, sightings])}``; sightings are
:class:`~runtime.localization.sighting.Sighting`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from plumbing.errors import InputError
from runtime.localization.sighting import Observation, camera_views
from runtime.replay.inputs import Bump, EstimatePoint, Observe, Predict, ReplayInputs, truth_at


@dataclass
class FilterRun:
    name: str  # label in reports / topics
    config: object  # what was passed to make_filter
    seed: int
    t: np.ndarray  # (K,) estimate times
    mean: np.ndarray  # (K, 3)
    cov: np.ndarray  # (K, 3, 3)
    ess: np.ndarray  # (K,)
    spread: np.ndarray  # (K,)
    live: np.ndarray  # (K, 3) the live filter's means at the same points
    runtime_s: float  # time spent inside the filter's own calls
    calls: dict = field(default_factory=dict)
    particles: list = field(default_factory=list)  # (P, 3) arrays at some points, for Rerun
    weights: list = field(default_factory=list)
    markers: list = field(default_factory=list)  # the markers the filter was told about


def _warm_up(cfg, inputs: ReplayInputs, markers, seed: int) -> None:
    """Compile the filter's numba kernels before the clock starts: one call of each kind the
    recording makes, on a throwaway filter.  Otherwise the first filter of a process reports the
    JIT's compile time as its runtime (1.36 s against 0.09 s for an identical second one).
    The replayed filter is built afresh afterwards, so its results do not change."""
    from runtime.localization import make_filter

    filt = make_filter(cfg, inputs.site, markers, seed=seed, truth=lambda: inputs.start_pose)
    filt.reset(inputs.start_pose)
    views = camera_views(inputs.rig)
    done: set = set()
    for s in inputs.steps:
        kind = type(s)
        if kind in done:
            continue
        if isinstance(s, Predict):
            filt.predict(s.d_lin, s.d_ang, angle_source=s.source)
        elif isinstance(s, Bump):
            filt.update_bump(s.left, s.right)
        elif isinstance(s, Observe):
            if not s.cameras:
                continue
            # the same call the replay makes, so the model's own kernels compile here
            filt.update(Observation(tuple(s.sightings), tuple(s.cameras), views,
                                    ids_only=tuple(s.ids) if s.ids else None))  # fmt: skip
        elif isinstance(s, EstimatePoint):
            filt.estimate()
        done.add(kind)
        if len(done) == 4:
            break


def replay_filter(
    inputs: ReplayInputs,
    config=None,
    seed: int | None = None,
    name: str | None = None,
    markers=None,
    observations: dict | None = None,
    keep_particles_every: int = 0,
) -> FilterRun:
    """Replay ``config`` (default: the live run's) over the recording; see the module doc."""
    from runtime.localization import make_filter

    cfg = inputs.filter_config if config is None else config
    seed = inputs.seed if seed is None else int(seed)
    markers = inputs.placement.markers if markers is None else markers
    _warm_up(cfg, inputs, markers, seed)
    t_in = time.perf_counter()
    now = [0.0]

    def truth():  # the oracle's pose: the recorded ground truth at the replay's current time
        tr = truth_at(inputs.truth, now[0]) if len(inputs.truth) else None
        if tr is None:
            raise InputError(str(inputs.path), "the oracle needs /ground_truth", "--filter")
        return tr

    filt = make_filter(cfg, inputs.site, markers, seed=seed, truth=truth)
    filt.reset(inputs.start_pose)
    busy = time.perf_counter() - t_in
    views = camera_views(inputs.rig)
    ts, means, covs, ess, spread, live = [], [], [], [], [], []
    parts, weights = [], []
    calls = {"predict": 0, "bump": 0, "markers": 0, "estimate": 0}
    k_obs = 0
    for s in inputs.steps:
        if isinstance(s, Predict):
            t0 = time.perf_counter()
            filt.predict(s.d_lin, s.d_ang, angle_source=s.source)
            busy += time.perf_counter() - t0
            calls["predict"] += 1
        elif isinstance(s, Bump):
            t0 = time.perf_counter()
            filt.update_bump(s.left, s.right)
            busy += time.perf_counter() - t0
            calls["bump"] += 1
        elif isinstance(s, Observe):
            ids, cams, sightings = s.ids, s.cameras, s.sightings
            if observations is not None and k_obs in observations:
                alt = observations[k_obs]
                ids, cams = alt[0], alt[1]
                sightings = alt[2] if len(alt) > 2 else ()
            k_obs += 1
            if not cams:
                continue  # no camera delivered a frame: the live run made no update
            obs = Observation(
                tuple(sightings), tuple(cams), views, ids_only=tuple(ids) if ids else None
            )
            t0 = time.perf_counter()
            filt.update(obs)
            busy += time.perf_counter() - t0
            calls["markers"] += 1
        elif isinstance(s, EstimatePoint):
            now[0] = s.t
            t0 = time.perf_counter()
            e = filt.estimate()
            busy += time.perf_counter() - t0
            calls["estimate"] += 1
            ts.append(s.t)
            means.append(np.asarray(e.mean, dtype=float).copy())
            covs.append(np.asarray(e.cov, dtype=float).copy())
            ess.append(float(e.ess))
            spread.append(float(e.spread))
            live.append(s.live)
            if keep_particles_every and (calls["estimate"] - 1) % keep_particles_every == 0:
                parts.append(np.asarray(e.particles, dtype=np.float32).copy())
                weights.append(np.asarray(e.weights, dtype=np.float32).copy())
            else:
                parts.append(None)
                weights.append(None)
    k = len(ts)
    return FilterRun(
        name=name or (cfg if isinstance(cfg, str) else inputs.filter_name),
        config=cfg,
        seed=seed,
        t=np.asarray(ts, dtype=float),
        mean=np.asarray(means, dtype=float).reshape(k, 3),
        cov=np.asarray(covs, dtype=float).reshape(k, 3, 3),
        ess=np.asarray(ess, dtype=float),
        spread=np.asarray(spread, dtype=float),
        live=np.asarray(live, dtype=float).reshape(k, 3),
        runtime_s=busy,
        calls=calls,
        particles=parts,
        weights=weights,
        markers=list(markers),
    )
