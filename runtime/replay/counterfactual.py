"""Counterfactual placements: how would a filter have done had the markers stood elsewhere?

Simulated recordings only (they carry the true pose).  For every observation the live run
made, the detections are drawn again from the fast sensor model
(:class:`runtime.simscore.sensor.FastSensor`: the calibrated detection table, each camera's
field of view, line of sight on the map) at the **true** pose of that moment, with the cameras
that delivered a frame then, for the alternative markers; the filter then runs with those
markers over the recorded odometry, gyro and bumps.

**Open loop**: the robot's path stays the recorded one.  With other markers the live robot
would have estimated, hence steered, differently; this answers "what would the filter have
believed along this path", not "where would the robot have gone".  The report says so.
"""

from __future__ import annotations

import numpy as np

from plumbing.errors import InputError
from runtime.replay.inputs import ReplayInputs

NOTE = (
    "detections re-simulated with the fast sensor model at the recorded TRUE poses, for the "
    "alternative markers; the robot's path is the recorded one (open loop: with these markers "
    "the live robot would have steered differently)"
)


def load_alternative(inputs: ReplayInputs, path: str):
    """The alternative placement's markers, checked against the recording's site."""
    from placement.placement_file import load_placement

    alt = load_placement(path, check_walls=False)
    a, b = alt.site.map, inputs.site.map
    if (
        a.shape != b.shape
        or abs(a.resolution - b.resolution) > 1e-9
        or not np.allclose(a.origin, b.origin)
    ):
        raise InputError(
            path,
            f"its site map ({a.shape}, {a.resolution} m) is not the recording's "
            f"({b.shape}, {b.resolution} m)",
            "site",
        )
    return alt


def resimulate(inputs: ReplayInputs, markers, seed: int = 0) -> tuple[dict, dict]:
    """``{observation number: (ids, cameras, sightings)}`` for the alternative markers (the
    fast sensor model's reads, with synthetic corners), and a summary."""
    from runtime.simscore.sensor import FastSensor

    if inputs.mode != "sim" or len(inputs.truth) == 0:
        raise InputError(
            str(inputs.path),
            "a counterfactual placement needs a simulated recording (with /ground_truth)",
            "--placement",
        )
    sensor = FastSensor(inputs.site, markers, inputs.rig)
    rng = np.random.Generator(np.random.SFC64(int(seed)))
    out: dict = {}
    n_ids = 0
    missing = 0
    for k, (obs, pose) in enumerate(inputs.observation_poses()):
        if pose is None:
            missing += 1
            ids: list[int] = []
            sightings: list = []
        else:
            ids, sightings = sensor.read_sightings(rng, pose, obs.cameras)
        out[k] = (tuple(ids), obs.cameras, tuple(sightings))
        n_ids += len(ids)
    return out, {
        "observations": len(out),
        "detections": n_ids,
        "observations_without_truth": missing,
        "markers": len(markers),
        "seed": int(seed),
        "note": NOTE,
    }
