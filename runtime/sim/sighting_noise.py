"""Fit the geometric observation models' noise from rendered frames through the real detector.

    python -m runtime.sim.sighting_noise [--frames 600] [--json] [-o fit.json]

The bearing and range-bearing models (:mod:`runtime.localization.models`) need the noise of a
sighting's bearing and range.  They are measured, not guessed: in the empty calibration room of
:mod:`runtime.sim.calibrate` (no clutter, uniform light) a camera of each model looks along +x
and a tag stands at a random distance (0.6–5 m), a random bearing inside 90 % of the horizontal
field of view, turned by a random view angle (±60°), under a random light level (the thesis's
natural-light range 0.3–1.7).  Each frame is rendered with the camera's noise, blur and MJPG
compression and read by the camera's detector profile; every read of the tag's ID is turned into
bearing and range by :func:`runtime.localization.sighting.measure_sighting`, and compared with
the truth (the lens → tag-centre geometry the renderer used).

The fit (per camera model and pooled):

* bearing: the residual's bias and standard deviation, in degrees, and its 1 %/99 % quantiles;
* range: the relative residual e = (ρ − d)/d, fitted as σ_e(d)² = a² + (b·d)² by least squares
  on the per-distance-bin variances (a: a floor from the corner quantization and blur, b: the
  growth of the size-based range's error with distance, §range in the sighting module), plus the
  mean relative bias;
* the fraction of reads whose residual is outside 5 σ (what the models' uniform outlier term is
  for).

The committed fit is ``runtime/localization/data/sighting_noise.json``; the models' default
noise parameters are taken from it (the tests check that they agree).  Rerun this whenever the
detector or the renderer changes.
"""

from __future__ import annotations

import json
import math
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

FIT_PATH = Path(__file__).resolve().parents[1] / "localization" / "data" / "sighting_noise.json"


def collect(
    frames: int = 600, seed: int = 7, models=("MLC3000", "LC310"), progress=None
) -> dict[str, np.ndarray]:
    """Rows (d, bearing_true, view_angle, bearing_meas, range_meas, edge_px) per model."""
    import codec
    from runtime.camera_models import MODELS
    from runtime.localization.sighting import CameraView, Sighting, measure_sighting
    from runtime.sim.calibrate import CalibrationConfig, _calibration_scene
    from runtime.sim.camera_render import CameraRenderer

    cfg = CalibrationConfig()
    tag_id = int(codec.valid_ids()[7])
    scene = _calibration_scene(cfg, tag_id)
    base_tag = scene.tags[0]
    base_light = scene.light.copy()
    x0, y0 = 1.5, 8.0
    out: dict[str, np.ndarray] = {}
    for mi, name in enumerate(models):
        model = MODELS[name]
        view = CameraView(
            0, 0.0, 0.0, model.mount_height, model.width, model.height,
            tuple(float(v) for v in np.asarray(model.K).reshape(-1)), tuple(model.dist),
        )  # fmt: skip
        det = codec.Detector("rctag", profile=model.profile)
        ren = CameraRenderer(scene, model, seed=seed * 1000 + mi)
        rng = np.random.default_rng([seed, mi, 4242])
        half = 0.9 * model.hfov / 2.0
        rows = []
        for k in range(frames):
            d = float(rng.uniform(0.6, 5.0))
            b = float(rng.uniform(-half, half))
            a = math.radians(float(rng.uniform(-60.0, 60.0)))
            g = float(math.exp(rng.uniform(math.log(0.3), math.log(1.7))))
            cx, cy = x0 + d * math.cos(b), y0 + d * math.sin(b)
            th = math.pi + b + a  # facing the lens, turned by the view angle
            normal = np.array([math.cos(th), math.sin(th)])
            scene.light[...] = base_light * g
            scene.set_tags(
                [
                    replace(
                        base_tag,
                        center=np.array([cx, cy, cfg.tag_height]),
                        normal=normal,
                        right=np.array([-normal[1], normal[0]]),
                        gain=g,
                    )
                ]
            )
            frame = ren.render(x0, y0, 0.0)
            for dd in det.detect(frame):
                if dd.tag_id != tag_id:
                    continue
                s = Sighting(tag_id, 0, tuple(float(v) for v in np.asarray(dd.corners).ravel()))
                m, _ = measure_sighting(s, view, cfg.tag_size)
                if m is not None:
                    rows.append((d, b, a, m.bearing, m.range_m, m.edge_px))
            if progress and (k + 1) % 50 == 0:
                progress(f"{name}: {k + 1}/{frames} frames, {len(rows)} reads")
        out[name] = np.asarray(rows, dtype=float).reshape(-1, 6)
    scene.light[...] = base_light
    return out


def fit(rows: np.ndarray) -> dict:
    """The noise fit of one set of reads (see the module doc)."""
    d, b, _a, bm, rm = rows[:, 0], rows[:, 1], rows[:, 2], rows[:, 3], rows[:, 4]
    eb = np.degrees(np.arctan2(np.sin(bm - b), np.cos(bm - b)))
    er = (rm - d) / d
    # robust spread (MAD), so a few wild reads do not set the Gaussian's width
    def mad(x):
        return float(1.4826 * np.median(np.abs(x - np.median(x))))

    sb = mad(eb)
    bins = np.arange(0.5, 5.51, 0.5)
    cen, var = [], []
    for lo, hi in zip(bins[:-1], bins[1:]):
        sel = (d >= lo) & (d < hi)
        if sel.sum() >= 8:
            cen.append(float(np.mean(d[sel])))
            var.append(mad(er[sel]) ** 2)
    cen_a, var_a = np.asarray(cen), np.asarray(var)
    A = np.column_stack([np.ones_like(cen_a), cen_a**2])
    coef, *_ = np.linalg.lstsq(A, var_a, rcond=None)
    a2, b2 = max(float(coef[0]), 1e-8), max(float(coef[1]), 0.0)
    sig_e = np.sqrt(a2 + b2 * d**2)
    outl = (np.abs(eb - np.median(eb)) > 5 * sb) | (np.abs(er - np.median(er)) > 5 * sig_e)
    return {
        "reads": int(len(d)),
        "bearing_bias_deg": round(float(np.median(eb)), 4),
        "bearing_sigma_deg": round(sb, 4),
        "bearing_q01_q99_deg": [round(float(v), 3) for v in np.quantile(eb, [0.01, 0.99])],
        "range_rel_bias": round(float(np.median(er)), 5),
        "range_rel_sigma_floor": round(math.sqrt(a2), 5),
        "range_rel_sigma_per_m": round(math.sqrt(b2), 5),
        "range_rel_sigma_by_distance": [
            {"d_m": round(c, 2), "sigma_rel": round(math.sqrt(v), 5)} for c, v in zip(cen, var)
        ],
        "outlier_fraction_5sigma": round(float(outl.mean()), 5),
    }


def run(frames: int = 600, seed: int = 7, progress=None) -> dict:
    data = collect(frames, seed, progress=progress)
    res = {
        "what": "bearing/range noise of RCTag sightings, rendered frames through the detector",
        "command": f"python -m runtime.sim.sighting_noise --frames {frames} --seed {seed}",
        "frames_per_model": frames,
        "seed": seed,
        "per_model": {m: fit(r) for m, r in data.items()},
    }
    res["pooled"] = fit(np.concatenate(list(data.values())))
    return res


def main(argv: list[str] | None = None) -> int:
    from plumbing.atomic import write_atomic
    from plumbing.cli_parser import OneLineParser

    p = OneLineParser(
        prog="python -m runtime.sim.sighting_noise",
        description="Fit the sighting noise (bearing, range) from renders through the detector.",
        epilog="example: python -m runtime.sim.sighting_noise --frames 600 -o fit.json",
    )
    p.add_argument("--frames", type=int, default=600, help="frames per camera model")
    p.add_argument("--seed", type=int, default=7)
    p.add_argument("--json", action="store_true", help="print the fit as JSON")
    p.add_argument("-o", "--out", type=Path, default=None, help=f"write it (e.g. {FIT_PATH.name})")
    args = p.parse_args(argv)
    if not 10 <= args.frames <= 100_000 or args.seed < 0:
        print("<arg>: --frames must be 10..100000 and --seed >= 0", file=sys.stderr)
        return 2
    res = run(args.frames, args.seed, progress=lambda s: print(s, file=sys.stderr))
    text = json.dumps(res, indent=1)
    if args.out is not None:
        write_atomic(args.out, lambda tmp: tmp.write_text(text + "\n"))
    if args.json:
        print(text)
    else:
        for name, f in [*res["per_model"].items(), ("pooled", res["pooled"])]:
            print(
                f"{name:>8}: {f['reads']} reads; bearing bias {f['bearing_bias_deg']:+.3f}° "
                f"σ {f['bearing_sigma_deg']:.3f}°; range bias {100 * f['range_rel_bias']:+.2f} %"
                f", σ_rel(d) = sqrt({f['range_rel_sigma_floor']:.4f}² + "
                f"({f['range_rel_sigma_per_m']:.4f}·d)²); outliers "
                f"{100 * f['outlier_fraction_5sigma']:.2f} %"
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
