"""Corner accuracy and IPPE range error, rctag vs cv2.aruco (AprilTag 36h11), by width and angle.

The localization filters turn corners into bearing and range, so their noise models need the
corner error of the detector actually used.  Each frame is made twice from one background, pose
and set of degradations (defocus blur, sensor noise, JPEG): once with an RCTag, once with an
AprilTag 36h11 of the same black-square size (:func:`codec.synth.scene`).  The truth is the
projection of the black square's corners; range truth is the IPPE-square pose of the true
corners (exact on noise-free corners), so the figure isolates the detector.

Methods: ``rctag`` (our default detector) and ``cv2.aruco`` with ``cornerRefinementMethod``
SUBPIX and CONTOUR.  Errors are reported on the frames where *every* method found the tag (so
all are measured on the same poses) and, separately, each method's detection rate.
"""

from __future__ import annotations

import cv2
import numpy as np

from codec.code_table import valid_ids
from codec.detection import Detector, tag_object_points
from codec.synth import FOCAL_PX, FRAME, TAG_SIZE_M, Effects, scene, width_to_distance

WIDTHS = (24, 32, 40, 48, 64, 96, 128)
ANGLES = (0, 30, 45, 60)
CAMERA = np.array([[FOCAL_PX, 0, FRAME[0] / 2], [0, FOCAL_PX, FRAME[1] / 2], [0, 0, 1.0]])
METHODS = ("rctag", "aruco_subpix", "aruco_contour")


def corner_effects(rng: np.random.Generator) -> Effects:
    """Blur and noise of a webcam frame (no lighting tricks: those test recall, not corners)."""
    return Effects(
        blur_sigma=float(rng.uniform(0.3, 1.0)),
        noise_std=float(rng.uniform(1.0, 5.0)),
        jpeg_quality=int(rng.integers(80, 96)),
    )


def _detectors() -> dict[str, Detector]:
    return {
        "rctag": Detector("rctag"),
        "aruco_subpix": Detector(
            "apriltag36h11", cornerRefinementMethod=cv2.aruco.CORNER_REFINE_SUBPIX
        ),
        "aruco_contour": Detector(
            "apriltag36h11", cornerRefinementMethod=cv2.aruco.CORNER_REFINE_CONTOUR
        ),
    }


def _range(corners: np.ndarray) -> float | None:
    ok, _r, t = cv2.solvePnP(
        tag_object_points(TAG_SIZE_M),
        corners.astype(np.float64),
        CAMERA,
        np.zeros(5),
        flags=cv2.SOLVEPNP_IPPE_SQUARE,
    )
    return float(np.linalg.norm(t)) if ok else None


def _match(dets: list, tag_id: int, truth: np.ndarray, width: float) -> np.ndarray | None:
    centre = truth.mean(axis=0)
    for d in dets:
        if d.tag_id == tag_id and np.linalg.norm(d.center - centre) < 0.5 * width:
            return d.corners.astype(np.float64)
    return None


def run(
    reps: int = 6,
    seed: int = 11,
    widths: tuple[int, ...] = WIDTHS,
    angles: tuple[int, ...] = ANGLES,
) -> dict:
    """Per (width, angle) cell: corner RMS (px), median and 90th-percentile |range error| (%)."""
    ids = valid_ids()
    dets = _detectors()
    cells: dict[str, dict] = {}
    pooled: dict[str, dict[str, list]] = {
        m: {"sq": [], "rng": [], "sq40": [], "rng40": []} for m in METHODS
    }
    for width in widths:
        for angle in angles:
            sq = {m: [] for m in METHODS}
            rerr = {m: [] for m in METHODS}
            found = dict.fromkeys(METHODS, 0)
            for r in range(reps):
                per: dict[str, np.ndarray | None] = {}
                truths = {}
                for family in ("rctag", "apriltag36h11"):
                    # IDs from their own stream, so both families get the same pose draws
                    pick = np.random.default_rng([seed, width, angle, r, 1])
                    tag_id = (
                        int(ids[pick.integers(len(ids))])
                        if family == "rctag"
                        else int(pick.integers(587))
                    )
                    rng = np.random.default_rng([seed, width, angle, r])
                    eff = corner_effects(rng)
                    sign = 1 if r % 2 == 0 else -1
                    img, truth = scene(
                        rng, family, tag_id, width_to_distance(width), sign * angle, eff
                    )
                    names = ("rctag",) if family == "rctag" else METHODS[1:]
                    for m in names:
                        truths[m] = truth
                        per[m] = _match(dets[m].detect(img), tag_id, truth, width)
                for m in METHODS:
                    found[m] += per[m] is not None
                if any(per[m] is None for m in METHODS):
                    continue
                for m in METHODS:
                    truth = truths[m]
                    true_range = _range(truth)
                    e2 = ((per[m] - truth) ** 2).sum(axis=1)
                    rg = _range(per[m])
                    re = abs(rg - true_range) / true_range * 100 if rg is not None else 100.0
                    sq[m].extend(e2.tolist())
                    rerr[m].append(re)
                    pooled[m]["sq"].extend(e2.tolist())
                    pooled[m]["rng"].append(re)
                    if width >= 40:
                        pooled[m]["sq40"].extend(e2.tolist())
                        pooled[m]["rng40"].append(re)
            cells[f"{width}x{angle}"] = {
                "width_px": width,
                "angle_deg": angle,
                "frames": reps,
                "common_frames": len(rerr["rctag"]),
                **{
                    m: {
                        "found": found[m] / reps,
                        "corner_rms_px": _rms(sq[m]),
                        "range_err_median_pct": _pct(rerr[m], 50),
                        "range_err_p90_pct": _pct(rerr[m], 90),
                    }
                    for m in METHODS
                },
            }
    summary = {
        m: {
            "corner_rms_px": _rms(pooled[m]["sq"]),
            "corner_rms_px_ge40": _rms(pooled[m]["sq40"]),
            "range_err_median_pct": _pct(pooled[m]["rng"], 50),
            "range_err_median_pct_ge40": _pct(pooled[m]["rng40"], 50),
            "range_err_p90_pct_ge40": _pct(pooled[m]["rng40"], 90),
        }
        for m in METHODS
    }
    rc = summary["rctag"]
    best_aruco = min(summary[m]["corner_rms_px"] for m in METHODS[1:])
    by_width = _by(cells, "width_px", widths, pooled_cells=True)
    return {
        "effects": "blur sigma U(0.3,1.0) px, noise U(1,5) gray levels, JPEG q 80-95",
        "camera": {"focal_px": FOCAL_PX, "frame": list(FRAME), "tag_size_m": TAG_SIZE_M},
        "widths_px": list(widths),
        "angles_deg": list(angles),
        "reps": reps,
        "summary": summary,
        "by_width": by_width,
        "by_angle": _by(cells, "angle_deg", angles, pooled_cells=True),
        "cells": cells,
        "goals": {
            "corner_rms_le_aruco": rc["corner_rms_px"] <= best_aruco,
            "range_err_le_5pct_ge40": bool(rc["range_err_p90_pct_ge40"] <= 5.0),
        },
    }


def _by(cells: dict, key: str, values: tuple, pooled_cells: bool) -> dict:
    """Corner RMS pooled over the cells of one width (or angle), weighted by common frames."""
    out = {}
    for v in values:
        sel = [c for c in cells.values() if c[key] == v and c["common_frames"]]
        row = {}
        for m in METHODS:
            n = sum(c["common_frames"] for c in sel)
            ms = sum(c["common_frames"] * c[m]["corner_rms_px"] ** 2 for c in sel)
            row[m] = float(np.sqrt(ms / n)) if n else float("nan")
        out[str(v)] = row
    return out


def _rms(sq: list) -> float:
    return float(np.sqrt(np.mean(sq))) if sq else float("nan")


def _pct(vals: list, q: float) -> float:
    return float(np.percentile(vals, q)) if vals else float("nan")


def format_report(out: dict) -> str:
    lines = [
        f"corner accuracy ({out['effects']}), frames where every method found the tag",
        f"{'':24}" + "".join(f"{m:>15}" for m in METHODS),
    ]
    s = out["summary"]
    for key, label in (
        ("corner_rms_px", "corner RMS px"),
        ("corner_rms_px_ge40", "corner RMS px, >=40 px"),
        ("range_err_median_pct_ge40", "range err med %, >=40"),
        ("range_err_p90_pct_ge40", "range err p90 %, >=40"),
    ):
        lines.append(f"{label:24}" + "".join(f"{s[m][key]:15.3f}" for m in METHODS))
    lines.append("corner RMS px by width:")
    for w, row in out["by_width"].items():
        lines.append(f"  {w:22}" + "".join(f"{row[m]:15.3f}" for m in METHODS))
    lines.append("corner RMS px by angle:")
    for a, row in out["by_angle"].items():
        lines.append(f"  {a:22}" + "".join(f"{row[m]:15.3f}" for m in METHODS))
    goals = ", ".join(f"{k}={'yes' if v else 'NO'}" for k, v in out["goals"].items())
    lines.append(f"corner goals: {goals}")
    return "\n".join(lines)


if __name__ == "__main__":  # pragma: no cover - manual runs
    print(format_report(run()))
