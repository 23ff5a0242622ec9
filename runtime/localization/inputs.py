"""Checks of the filters' inputs, shared by every filter kind.

Defined behaviour for bad input (documented in the package docstring):

* NaN/inf odometry, a non-finite or non-positive ``noise_scale``, an unknown ``angle_source``:
  :class:`plumbing.errors.InputError` (a ValueError) naming the argument; the filter is unchanged.
  ``predict`` takes increments, not rates, so there is no dt to be zero or negative.
* A detection of an unknown marker ID: ignored, reported in ``UpdateInfo.unknown_ids`` and
  logged as a warning. A non-integer ID: InputError.
* An empty marker list: allowed; marker updates then carry no information (logged once).
* A duplicate marker ID or a non-finite marker pose in the list: InputError at construction.
"""

from __future__ import annotations

import logging
import math
import numbers

import numpy as np

from plumbing.errors import InputError

log = logging.getLogger("runtime.localization")


def check_odometry(d_lin, d_ang, noise_scale) -> tuple[float, float, float]:
    out = []
    for name, v in (("d_lin", d_lin), ("d_ang", d_ang), ("noise_scale", noise_scale)):
        if isinstance(v, bool) or not isinstance(v, numbers.Real):
            raise InputError("<odometry>", f"must be a number, got {v!r}", name)
        v = float(v)
        if not math.isfinite(v):
            raise InputError("<odometry>", f"must be finite, got {v}", name)
        out.append(v)
    if out[2] <= 0.0:
        raise InputError("<odometry>", f"must be positive, got {out[2]}", "noise_scale")
    return out[0], out[1], out[2]


def check_markers(markers) -> list:
    seen: dict[int, int] = {}
    out = list(markers)
    for i, m in enumerate(out):
        if not all(math.isfinite(float(v)) for v in (m.x, m.y, m.theta)):
            raise InputError("<markers>", "marker pose must be finite", f"markers.{i}")
        if m.id in seen:
            raise InputError("<markers>", f"duplicate marker ID {m.id}", f"markers.{i}.id")
        seen[m.id] = i
    if not out:
        log.info("localization: empty marker list; marker updates carry no information")
    return out


def parse_detections(detected_ids, id_index: dict[int, int]) -> tuple[np.ndarray, list[int]]:
    """(z per known marker as int8 0/1, sorted unknown IDs)."""
    if detected_ids is None:
        detected_ids = ()
    z = np.zeros(len(id_index), np.int8)
    unknown: set[int] = set()
    for v in detected_ids:
        if isinstance(v, bool) or not isinstance(v, numbers.Integral):
            raise InputError("<detections>", f"marker ID must be an integer, got {v!r}", "ids")
        j = id_index.get(int(v))
        if j is None:
            unknown.add(int(v))
        else:
            z[j] = 1
    if unknown:
        log.warning("localization: ignoring detections of unknown marker IDs %s", sorted(unknown))
    return z, sorted(unknown)


def check_pose(pose, cov, default_sigma) -> tuple[np.ndarray, np.ndarray]:
    p = np.asarray(pose, dtype=np.float64).reshape(-1)
    if p.shape != (3,) or not np.all(np.isfinite(p)):
        raise InputError("<reset>", f"pose must be three finite numbers, got {pose!r}", "pose")
    if cov is None:
        c = np.diag(np.square(np.asarray(default_sigma, dtype=np.float64)))
    else:
        c = np.asarray(cov, dtype=np.float64)
        if c.shape != (3, 3) or not np.all(np.isfinite(c)):
            raise InputError("<reset>", "cov must be a finite 3x3 matrix", "cov")
        if not np.allclose(c, c.T) or np.min(np.linalg.eigvalsh(c)) < -1e-12:
            raise InputError("<reset>", "cov must be symmetric positive semi-definite", "cov")
    return p, c
