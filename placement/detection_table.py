"""The robot's measured sensor model: P(detect | camera model, distance, view angle).

``robot-sim calibrate`` renders a tag at a grid of distances and view angles in front of each
camera model, runs the real detector and saves the detection rates here
(``placement/data/detection_table.npz``).  The fast engine's sensor samples this table instead
of rendering frames, and the ``ekf-measured`` placement scorer weighs each sighting by it.  It
lives in ``placement`` because the scorer needs it and ``placement`` never imports ``runtime``.

* ``distance``: metres from the camera lens to the tag centre, measured on the floor plane.
* ``angle``: the *view angle*, between the tag's facing direction and the direction from the tag
  to the camera (the α of the thesis's annulus sector, §3.3.4), radians, signed or not (the
  table covers −80°..80°; |angle| beyond the grid is 0).
* The tag is on the camera's optical axis in the calibration; whether a tag is inside the
  horizontal field of view at all is the caller's business (``CameraModel.hfov``).

Outside the measured distances the probability is 0 (beyond 6 m nothing is detected; closer than
0.3 m the tag does not fit the frame).  Inside, values are bilinearly interpolated.

The file is a plain ``.npz`` read with ``allow_pickle=False``; its size is bounded on load.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from plumbing.atomic import write_atomic
from plumbing.errors import InputError

DEFAULT_PATH = Path(__file__).parent / "data" / "detection_table.npz"
MAX_TABLE_BYTES = 20_000_000


@dataclass
class DetectionTable:
    models: tuple[str, ...]
    distances: np.ndarray  # (nd,) metres, increasing
    angles_deg: np.ndarray  # (na,) degrees, increasing
    prob: np.ndarray  # (nm, nd, na) detection rate in [0, 1]
    meta: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.distances = np.asarray(self.distances, np.float64)
        self.angles_deg = np.asarray(self.angles_deg, np.float64)
        self.prob = np.asarray(self.prob, np.float64)
        self.models = tuple(str(m) for m in self.models)

    # --- queries -------------------------------------------------------------------------
    def model_index(self, model_name: str) -> int:
        try:
            return self.models.index(model_name)
        except ValueError:
            raise InputError(
                "<arg>",
                f"unknown camera model {model_name!r} (table has {list(self.models)})",
                "model",
            ) from None

    def probability(self, model_name: str, distance, angle) -> np.ndarray | float:
        """Detection probability; ``distance`` m and ``angle`` rad broadcast (vectorised); a
        float for scalar arguments."""
        p = self.prob[self.model_index(model_name)]
        d = np.asarray(distance, np.float64)
        a = np.degrees(np.asarray(angle, np.float64))
        d, a = np.broadcast_arrays(d, a)
        # a convex combination of values in [0, 1] can round 1 ulp past 1 (4 in 1000 random
        # points did), and numpy's binomial refuses p > 1: robot-sim calibrate --validate
        # failed on it
        out = np.clip(_bilinear(self.distances, self.angles_deg, p, d, a), 0.0, 1.0)
        return out if out.ndim else float(out)

    def sample(self, rng: np.random.Generator, model_name: str, distance, angle) -> np.ndarray:
        """Bernoulli draws of "detected" with :meth:`probability`."""
        p = np.asarray(self.probability(model_name, distance, angle))
        return rng.random(p.shape) < p

    def rig_probability(self, rig, robot_pose, markers: np.ndarray) -> np.ndarray:
        """P(at least one camera of ``rig`` reads each marker) from robot pose (x, y, θ).

        ``markers``: (M, 3) x, y, θ (facing direction).  Each camera counts only markers whose
        centre bearing is inside its horizontal field of view, and the cameras are taken as
        independent.  Line of sight (walls in between) is the caller's business.
        """
        mk = np.atleast_2d(np.asarray(markers, np.float64))
        miss = np.ones(len(mk))
        for i, mount in enumerate(rig):
            cx, cy, _, yaw = rig.camera_pose(robot_pose, i)
            dx, dy = mk[:, 0] - cx, mk[:, 1] - cy
            dist = np.hypot(dx, dy)
            bearing = np.angle(np.exp(1j * (np.arctan2(dy, dx) - yaw)))
            # view angle: between the marker's facing direction and the direction to the lens
            view = np.angle(np.exp(1j * (np.arctan2(-dy, -dx) - mk[:, 2])))
            p = np.asarray(self.probability(mount.model.name, dist, view), np.float64)
            p = np.where(np.abs(bearing) <= mount.model.hfov / 2.0, p, 0.0)
            miss *= 1.0 - p
        return 1.0 - miss

    # --- files ---------------------------------------------------------------------------
    def save(self, path: str | Path = DEFAULT_PATH) -> Path:
        def _write(tmp: Path) -> None:
            np.savez_compressed(  # the .npz suffix of tmp: numpy would append one otherwise
                tmp,
                models=np.array(self.models, dtype="U32"),
                distances=self.distances,
                angles_deg=self.angles_deg,
                prob=self.prob,
                meta=np.array(json.dumps(self.meta, sort_keys=True)),
            )

        return write_atomic(path, _write, suffix=".npz")

    @classmethod
    def load(cls, path: str | Path = DEFAULT_PATH) -> DetectionTable:
        path = Path(path)
        if not path.is_file():
            raise InputError(path, "detection table not found (run `robot-sim calibrate`)")
        if path.stat().st_size > MAX_TABLE_BYTES:
            raise InputError(path, f"detection table is larger than {MAX_TABLE_BYTES} bytes")
        try:
            with np.load(path, allow_pickle=False) as z:
                models = tuple(str(m) for m in z["models"])
                dist = z["distances"]
                ang = z["angles_deg"]
                prob = z["prob"]
                meta = json.loads(str(z["meta"])) if "meta" in z else {}
        except (ValueError, KeyError, OSError) as err:
            raise InputError(path, f"not a detection table: {err}") from None
        nd, na = dist.shape[0], ang.shape[0]
        if prob.shape != (len(models), nd, na):
            raise InputError(path, f"prob has shape {prob.shape}, expected {(len(models), nd, na)}")
        if not (np.all(np.diff(dist) > 0) and np.all(np.diff(ang) > 0)):
            raise InputError(path, "distances and angles must be increasing")
        if not np.all(np.isfinite(prob)) or prob.min() < 0 or prob.max() > 1:
            raise InputError(path, "probabilities must be finite and in [0, 1]", "prob")
        return cls(models, dist, ang, prob, meta)


def _bilinear(xs, ys, grid, x, y) -> np.ndarray:
    """Bilinear interpolation on a rectilinear grid; 0 outside it."""
    inside = (x >= xs[0]) & (x <= xs[-1]) & (y >= ys[0]) & (y <= ys[-1])
    xc = np.clip(x, xs[0], xs[-1])
    yc = np.clip(y, ys[0], ys[-1])
    i = np.clip(np.searchsorted(xs, xc, side="right") - 1, 0, len(xs) - 2)
    j = np.clip(np.searchsorted(ys, yc, side="right") - 1, 0, len(ys) - 2)
    tx = (xc - xs[i]) / (xs[i + 1] - xs[i])
    ty = (yc - ys[j]) / (ys[j + 1] - ys[j])
    v = (
        grid[i, j] * (1 - tx) * (1 - ty)
        + grid[i + 1, j] * tx * (1 - ty)
        + grid[i, j + 1] * (1 - tx) * ty
        + grid[i + 1, j + 1] * tx * ty
    )
    return np.where(inside, v, 0.0)


__all__ = ["DEFAULT_PATH", "DetectionTable"]
