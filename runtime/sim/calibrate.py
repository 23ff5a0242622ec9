"""Calibration against the thesis (§3.3.3–3.3.4, fig. 3.16): where can a camera read an RCTag?

The thesis photographed a printed tag at several distances and angles, fifty images in
artificial and fifty in natural light per point, and read off the annulus sector
α = 30°, r = 0.7 m, R = 4.5 m.  We do the same with rendered frames:

1. an empty 16 m × 16 m room (no clutter, no doors or windows, so nothing else is in view); the
   camera at its model's mounting height looks along +x; a printed tag (``tag_size``, centre at
   ``tag_height``) stands on the optical axis at distance ``d``, turned by the view angle ``a``
   about its vertical axis;
2. per grid point ``frames`` noisy frames, alternating the two lighting conditions of the
   thesis: *artificial* (light gain 1) and *natural* (a log-uniform gain in [0.3, 1.7] for the
   whole scene, the camera's auto-exposure then amplifies the noise in the dark ones), with a
   small random jitter of the camera pose (±1 cm, ±0.5°) so aliasing differs frame to frame;
3. the real detector (``codec.Detector('rctag', profile=<model>)``) on each full frame; a frame
   counts when it contains the tag's ID;
4. the rate maps (per model and their mean: the thesis "encapsulates both cameras into a single
   sector") and the sector estimate, see :func:`estimate_sector`.

Where the thesis is open we chose (and made configurable):

* ``r`` and ``R``: where the on-axis (0°) detection rate crosses ``p`` (default 0.5) going up and
  coming down — fig. 3.16a's "significant drop-offs before 0.7 and after 4.5 meters".  Linear
  interpolation between grid distances.
* ``α``: the thesis says recognition "begins to fail at around 30° … at certain distances", and
  the sector is where the tag is "consistently recognized".  The rendered detection region is
  not a sector: its half-width shrinks from ~70° at 2 m to ~20° near R (a tag turned away
  leaves fewer pixels, and closer than 0.9 m its near edge grows out of the vertical field of
  view).  We take, for each distance in [r, R], the largest angle up to which the rate stays
  ≥ ``p`` on both sides of 0°, and α is the largest angle that holds over at least
  ``alpha_coverage`` (default 0.9) of the distance range [r, R] (weighted by distance, so the
  finer grid steps below 1 m do not count extra).  The per-model estimates and the median
  half-width are reported too, so the choice is visible.

Result of the full run (the committed ``placement/data/detection_table.npz``; camera lenses at
0.11 m, tag centre at the site default 0.30 m, 15.5 cm tag): combined α = 30°, r = 0.70 m,
R = 4.25 m (thesis 30°, 0.7 m, 4.5 m: 0%, 0%, −6%).  Per model: MLC3000 26°, 0.65 m, 3.88 m;
LC310 34°, 0.75 m, 4.60 m (table regenerated after the detector's sub-pixel corners).
The median per-distance half-width is ~65° for both: the rendered detector reads turned
tags further than the thesis's did, except near r and R, so α depends on
the estimator above (the 80% coverage gives 40°).  R comes from the codec's 500 px² minimum
quad area (the thesis's) at 640×480; r from the vertical field of view.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass, field, replace

import numpy as np

from placement.detection_table import DetectionTable
from runtime.camera_models import MODELS, CameraModel

FULL_DISTANCES = tuple(
    [round(0.3 + 0.1 * i, 2) for i in range(8)] + [round(1.25 + 0.25 * i, 2) for i in range(20)]
)  # 0.3 .. 1.0 by 0.1, then 1.25 .. 6.0 by 0.25
FULL_ANGLES = tuple(range(-80, 81, 10))
THESIS = {"alpha_deg": 30.0, "r": 0.7, "R": 4.5}


@dataclass(frozen=True)
class CalibrationConfig:
    distances: tuple[float, ...] = FULL_DISTANCES
    angles_deg: tuple[float, ...] = FULL_ANGLES
    frames: int = 6  # per grid point and model (half artificial, half natural light)
    models: tuple[str, ...] = ("MLC3000", "LC310")
    tag_size: float = 0.155
    tag_height: float = 0.30
    seed: int = 0
    p: float = 0.5  # detection rate that bounds the sector
    alpha_coverage: float = 0.9  # share of [r, R] over which the angle must hold
    natural_gain: tuple[float, float] = (0.3, 1.7)
    jitter_xy: float = 0.01
    jitter_yaw_deg: float = 0.5
    model_overrides: dict = field(default_factory=dict)  # name -> CameraModel

    def model(self, name: str) -> CameraModel:
        return self.model_overrides.get(name) or MODELS[name]


@dataclass
class SectorEstimate:
    alpha_deg: float
    r: float
    R: float
    median_half_width: float = math.nan  # median over [r, R] of the per-distance half-width

    def to_dict(self) -> dict:
        return {"alpha_deg": round(self.alpha_deg, 2), "r": round(self.r, 3), "R": round(self.R, 3)}

    def relative_errors(self) -> dict:
        d = {"alpha_deg": self.alpha_deg, "r": self.r, "R": self.R}
        return {k: round((d[k] - THESIS[k]) / THESIS[k], 4) for k in THESIS}


@dataclass
class CalibrationResult:
    cfg: CalibrationConfig
    rates: dict[str, np.ndarray]  # model -> (nd, na)
    tag_id: int

    @property
    def combined(self) -> np.ndarray:
        return np.mean([self.rates[m] for m in self.cfg.models], axis=0)

    def estimate(self, model: str | None = None) -> SectorEstimate:
        rate = self.combined if model is None else self.rates[model]
        return estimate_sector(
            np.array(self.cfg.distances),
            np.array(self.cfg.angles_deg, float),
            rate,
            self.cfg.p,
            self.cfg.alpha_coverage,
        )

    def table(self) -> DetectionTable:
        c = self.cfg
        meta = {
            "tag_size": c.tag_size,
            "tag_height": c.tag_height,
            "frames": c.frames,
            "seed": c.seed,
            "tag_id": self.tag_id,
            "cameras": {m: c.model(m).to_dict() for m in c.models},
            "estimate": self.estimate().to_dict(),
        }
        prob = np.stack([self.rates[m] for m in c.models])
        return DetectionTable(c.models, np.array(c.distances), np.array(c.angles_deg), prob, meta)

    def to_json(self) -> dict:
        est = self.estimate()
        return {
            "thesis": THESIS,
            "estimate": est.to_dict(),
            "relative_error": est.relative_errors(),
            "per_model": {m: self.estimate(m).to_dict() for m in self.cfg.models},
            "p": self.cfg.p,
            "alpha_coverage": self.cfg.alpha_coverage,
            "median_half_width_deg": {
                m: round(self.estimate(m).median_half_width, 2) for m in self.cfg.models
            },
            "tag_size": self.cfg.tag_size,
            "tag_height": self.cfg.tag_height,
            "camera_heights": {m: self.cfg.model(m).mount_height for m in self.cfg.models},
            "frames_per_point": self.cfg.frames,
            "distances": list(self.cfg.distances),
            "angles_deg": list(self.cfg.angles_deg),
            "rates": {m: np.round(self.rates[m], 4).tolist() for m in self.cfg.models},
        }


def _crossings(x: np.ndarray, y: np.ndarray, p: float) -> tuple[float, float]:
    """First up-crossing and last down-crossing of level p (linear interpolation)."""
    above = y >= p
    if not above.any():
        return math.nan, math.nan
    i0 = int(np.argmax(above))
    i1 = len(y) - 1 - int(np.argmax(above[::-1]))
    if i0 == 0:
        lo = float(x[0])
    else:
        lo = float(np.interp(p, [y[i0 - 1], y[i0]], [x[i0 - 1], x[i0]]))
    if i1 == len(y) - 1:
        hi = float(x[-1])
    else:
        hi = float(np.interp(p, [y[i1 + 1], y[i1]], [x[i1 + 1], x[i1]]))
    return lo, hi


def half_width(angles_deg: np.ndarray, row: np.ndarray, p: float) -> float:
    """Largest |angle| up to which the rate stays >= p on both sides of 0 (interpolated)."""
    i0 = int(np.argmin(np.abs(angles_deg)))
    if row[i0] < p:
        return 0.0
    widths = []
    for step in (1, -1):
        i = i0
        while 0 <= i + step < len(row) and row[i + step] >= p:
            i += step
        j = i + step
        if not 0 <= j < len(row):
            widths.append(abs(float(angles_deg[i])))
        else:
            widths.append(
                abs(float(np.interp(p, [row[j], row[i]], [angles_deg[j], angles_deg[i]])))
            )
    return min(widths)


def estimate_sector(
    distances: np.ndarray,
    angles_deg: np.ndarray,
    rate: np.ndarray,
    p: float = 0.5,
    alpha_coverage: float = 0.9,
) -> SectorEstimate:
    """α, r, R of the annulus sector from a (distance × angle) detection-rate map.

    See the module docstring: r, R where the 0° rate crosses ``p``; α the largest angle read at
    rate ≥ ``p`` over at least ``alpha_coverage`` of [r, R] (distance-weighted).
    """
    distances = np.asarray(distances, float)
    angles_deg = np.asarray(angles_deg, float)
    i0 = int(np.argmin(np.abs(angles_deg)))
    r, R = _crossings(distances, rate[:, i0], p)
    if not math.isfinite(r):
        return SectorEstimate(0.0, math.nan, math.nan)
    idx = np.flatnonzero((distances >= r) & (distances <= R))
    if len(idx) == 0:
        return SectorEstimate(0.0, r, R)
    widths = np.array([half_width(angles_deg, rate[k], p) for k in idx])
    weights = np.gradient(distances)[idx] if len(distances) > 1 else np.ones(len(idx))
    order = np.argsort(widths)[::-1]  # widest first
    covered = np.cumsum(weights[order]) / weights.sum()
    k = int(np.searchsorted(covered, alpha_coverage - 1e-9))
    alpha = float(widths[order][min(k, len(order) - 1)])
    return SectorEstimate(alpha, r, R, float(np.median(widths)))


def _calibration_scene(cfg: CalibrationConfig, tag_id: int):
    from placement.occupancy import OccupancyMap
    from placement.placement_file import Marker
    from runtime.sim.camera_render import SceneConfig, build_scene
    from runtime.sim.lighting import LightingConfig

    res = 0.05
    n = int(16.0 / res)
    free = np.zeros((n, n), bool)
    free[2:-2, 2:-2] = True
    occ = OccupancyMap.from_free_mask(free, res)
    scfg = SceneConfig(
        clutter=False,
        doors=False,
        windows=False,
        snap_to_wall=0.0,
        lighting=LightingConfig(uniform=True),
    )
    scene = build_scene(
        occ,
        [Marker(tag_id, 8.0, 8.0, math.pi)],
        tag_size=cfg.tag_size,
        tag_height=cfg.tag_height,
        cfg=scfg,
        seed=12345,
    )
    return scene


class _Bench:
    """The calibration room, one camera model's renderer and detector: one frame at a time."""

    X0, Y0 = 1.5, 8.0  # the lens, looking along +x at the tag

    def __init__(self, cfg: CalibrationConfig, tag_id: int, seed_offset: int = 0) -> None:
        self.cfg, self.tag_id = cfg, tag_id
        self.scene = _calibration_scene(cfg, tag_id)
        self.base_tag = self.scene.tags[0]
        self.base_light = self.scene.light.copy()
        self.seed_offset = seed_offset

    def camera(self, mi: int, name: str):
        import codec
        from runtime.sim.camera_render import CameraRenderer

        model = self.cfg.model(name)
        det = codec.Detector("rctag", profile=model.profile)
        ren = CameraRenderer(self.scene, model, seed=self.cfg.seed * 1000 + mi + self.seed_offset)
        return ren, det

    def read(self, ren, det, rng, d: float, a: float, k: int) -> bool:
        """Frame ``k`` of a tag at distance ``d`` turned by view angle ``a`` (deg): read?
        Odd frames are natural light (a log-uniform overall level), with a small pose jitter."""
        cfg = self.cfg
        th = math.pi + math.radians(a)
        normal = np.array([math.cos(th), math.sin(th)])
        g = 1.0
        if k % 2 == 1:
            lo, hi = cfg.natural_gain
            g = float(math.exp(rng.uniform(math.log(lo), math.log(hi))))
        self.scene.light[...] = self.base_light * g
        self.scene.set_tags(
            [
                replace(
                    self.base_tag,
                    center=np.array([self.X0 + d, self.Y0, cfg.tag_height]),
                    normal=normal,
                    right=np.array([-normal[1], normal[0]]),
                    gain=g,
                )
            ]
        )
        jx, jy = rng.uniform(-cfg.jitter_xy, cfg.jitter_xy, 2)
        jyaw = math.radians(rng.uniform(-cfg.jitter_yaw_deg, cfg.jitter_yaw_deg))
        frame = ren.render(self.X0 + jx, self.Y0 + jy, jyaw)
        return any(dd.tag_id == self.tag_id for dd in det.detect(frame))

    def restore(self) -> None:
        self.scene.light[...] = self.base_light


def calibrate(cfg: CalibrationConfig = CalibrationConfig(), progress=None) -> CalibrationResult:
    """Render and detect over the grid; returns the rate maps."""
    import codec

    tag_id = int(codec.valid_ids()[7])
    bench = _Bench(cfg, tag_id)
    dists, angs = cfg.distances, cfg.angles_deg
    total = len(cfg.models) * len(dists) * len(angs)
    done = 0
    rates: dict[str, np.ndarray] = {}
    for mi, name in enumerate(cfg.models):
        ren, det = bench.camera(mi, name)
        rng = np.random.default_rng([cfg.seed, mi, 99])
        rate = np.zeros((len(dists), len(angs)))
        for i, d in enumerate(dists):
            for j, a in enumerate(angs):
                hits = sum(bench.read(ren, det, rng, d, a, k) for k in range(cfg.frames))
                rate[i, j] = hits / cfg.frames
                done += 1
                if progress:
                    progress(done, total, name, d, a)
        rates[name] = rate
    bench.restore()
    return CalibrationResult(cfg, rates, tag_id)


def validate(
    table: DetectionTable,
    points: int = 60,
    frames: int = 6,
    seed: int = 1,
    cfg: CalibrationConfig = CalibrationConfig(),
    progress=None,
) -> dict:
    """How well the table predicts the renderer + detector away from its grid.

    ``points`` random (distance, view angle) per camera model, uniform over the table's range
    (0.3-6 m, ±80°), ``frames`` fresh frames each (other renderer seeds and jitter than the
    calibration's): the observed read rate against the table's interpolated probability.
    Reported per model and pooled: the mean absolute error |p − rate|, the part of it that
    ``frames`` Bernoulli draws alone would give (the same statistic simulated from the
    predictions), the Brier score of the per-frame reads against p and against the pooled
    read rate (a model that knows nothing), and a reliability table (p in tenths: mean p,
    observed rate, frames)."""
    import codec

    tag_id = int(codec.valid_ids()[7])
    bench = _Bench(cfg, tag_id, seed_offset=7919 * (seed + 1))
    rng = np.random.default_rng([seed, 4242])
    rows = []  # model, d, a, p, hits
    total = len(table.models) * points
    for mi, name in enumerate(table.models):
        ren, det = bench.camera(mi, name)
        lo_d, hi_d = float(table.distances[0]), float(table.distances[-1])
        lo_a, hi_a = float(table.angles_deg[0]), float(table.angles_deg[-1])
        for k in range(points):
            d = float(rng.uniform(lo_d, hi_d))
            a = float(rng.uniform(lo_a, hi_a))
            p = float(table.probability(name, d, math.radians(a)))
            hits = sum(bench.read(ren, det, rng, d, a, f) for f in range(frames))
            rows.append((name, d, a, p, hits))
            if progress:
                progress(mi * points + k + 1, total, name, d, a)
    bench.restore()

    def stats(sel) -> dict:
        p = np.array([r[3] for r in sel])
        hits = np.array([r[4] for r in sel], dtype=float)
        rate = hits / frames
        sim = np.random.default_rng(0).binomial(frames, np.repeat(p[None], 200, 0)) / frames
        base = hits.sum() / (frames * len(sel))
        # per-frame Brier: hits frames with outcome 1, the rest 0
        brier = float(np.sum(hits * (1 - p) ** 2 + (frames - hits) * p**2) / (frames * len(sel)))
        brier0 = float(base * (1 - base))
        rel = []
        for b in range(10):
            m = (p >= b / 10) & ((p < (b + 1) / 10) | (b == 9))
            if m.any():
                rel.append(
                    {
                        "p_bin": [b / 10, (b + 1) / 10],
                        "mean_p": round(float(p[m].mean()), 3),
                        "read_rate": round(float(hits[m].sum() / (frames * m.sum())), 3),
                        "frames": int(frames * m.sum()),
                    }
                )
        return {
            "points": len(sel),
            "mae": round(float(np.mean(np.abs(p - rate))), 4),
            "mae_from_sampling_alone": round(float(np.mean(np.abs(p[None] - sim))), 4),
            "brier": round(brier, 4),
            "brier_no_skill": round(brier0, 4),
            "reliability": rel,
        }

    out = {"points_per_model": points, "frames": frames, "seed": seed, "models": {}}
    for name in table.models:
        out["models"][name] = stats([r for r in rows if r[0] == name])
    out["pooled"] = stats(rows)
    return out


def stderr_progress(done: int, total: int, name: str, d: float, a: float) -> None:
    if done == total or done % 10 == 0:
        sys.stderr.write(f"\rcalibrate: {done}/{total}  {name} d={d:.2f} m a={a:+.0f}°   ")
        if done == total:
            sys.stderr.write("\n")
        sys.stderr.flush()


def format_maps(res: CalibrationResult) -> str:
    """Text detection-rate maps (rows: distance, columns: angle), like fig. 3.16."""
    c = res.cfg
    lines = []
    maps = [(m, res.rates[m]) for m in c.models] + [("combined", res.combined)]
    for name, rate in maps:
        lines.append(f"{name}: detection rate (%) — rows distance m, columns view angle °")
        lines.append("   d \\ a " + "".join(f"{a:>5.0f}" for a in c.angles_deg))
        for i, d in enumerate(c.distances):
            lines.append(f"{d:8.2f} " + "".join(f"{100 * v:5.0f}" for v in rate[i]))
        lines.append("")
    for m in c.models:
        e = res.estimate(m)
        lines.append(f"{m:>9}: alpha={e.alpha_deg:5.1f}°  r={e.r:.2f} m  R={e.R:.2f} m")
    e = res.estimate()
    rel = e.relative_errors()
    lines.append(
        f" combined: alpha={e.alpha_deg:5.1f}°  r={e.r:.2f} m  R={e.R:.2f} m   "
        f"(thesis 30°, 0.7 m, 4.5 m; errors {100 * rel['alpha_deg']:+.0f}%, "
        f"{100 * rel['r']:+.0f}%, {100 * rel['R']:+.0f}%)"
    )
    return "\n".join(lines)


def plot_maps(res: CalibrationResult, path) -> None:
    """Save a PNG: on-axis rate vs distance (fig. 3.16a) and the rate maps per model."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    c = res.cfg
    d = np.array(c.distances)
    a = np.array(c.angles_deg, float)
    i0 = int(np.argmin(np.abs(a)))
    fig, axes = plt.subplots(1, 1 + len(c.models), figsize=(5 * (1 + len(c.models)), 4))
    ax = axes[0]
    for m in c.models:
        ax.plot(d, 100 * res.rates[m][:, i0], marker="o", ms=3, label=m)
    ax.axhline(100 * c.p, color="grey", lw=0.8, ls="--")
    e = res.estimate()
    for x in (e.r, e.R):
        ax.axvline(x, color="k", lw=0.8)
    ax.set_xlabel("distance (m)")
    ax.set_ylabel("detected (%)")
    ax.set_title("marker at 0° (cf. thesis fig. 3.16a)")
    ax.legend()
    for k, m in enumerate(c.models):
        ax = axes[k + 1]
        im = ax.pcolormesh(a, d, 100 * res.rates[m], shading="nearest", vmin=0, vmax=100)
        em = res.estimate(m)
        ax.plot([-em.alpha_deg, -em.alpha_deg], [em.r, em.R], "w-")
        ax.plot([em.alpha_deg, em.alpha_deg], [em.r, em.R], "w-")
        ax.axhline(em.r, color="w", lw=0.8)
        ax.axhline(em.R, color="w", lw=0.8)
        ax.set_xlabel("view angle (°)")
        ax.set_ylabel("distance (m)")
        ax.set_title(f"{m} (cf. fig. 3.16b–c)")
        fig.colorbar(im, ax=ax, label="detected (%)")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
