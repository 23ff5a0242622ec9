"""``rctag bench``: rctag vs cv2.aruco AprilTag 36h11 on the same synthetic 640x480 frames.

Timing is the thread's CPU time (best of 3 runs per frame), with the two detectors interleaved
frame by frame: on a shared machine that keeps the comparison fair when the load changes.

Each frame of the fixed set (seeded) is made twice from the same background, pose and
degradations: once with an RCTag, once with an AprilTag 36h11 of the same black-square size.
Tag *width* is the side of the black square in pixels seen face-on at that distance (yaw does
not shorten the vertical sides, so it is also the tag's apparent height).  Both detectors run on
one core (``cv2.setNumThreads(1)``), on the same frames, in the same run.

A detection counts for recall when its ID is right and its centre is within half a tag width of
the truth; anything else (wrong ID, or any detection on a tag-free frame) is a false positive.
"""

from __future__ import annotations

import sys
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field

import cv2
import numpy as np

from codec import corner_bench
from codec.clutter import SETS, clutter_frame
from codec.code_table import valid_ids
from codec.detection import Detector
from codec.rctag_detector import StageClock
from codec.synth import Effects, background_frame, scene, width_to_distance
from plumbing.errors import InputError

WIDTHS = (16, 20, 24, 32, 48, 64, 96, 128, 200)
ANGLES = (0, 15, 30, 45, 60, 75)


@dataclass
class Frame:
    image: np.ndarray
    tag_id: int | None
    corners: np.ndarray | None
    width: int | None
    angle: int | None


@dataclass
class FamilyResult:
    times_ms: list[float] = field(default_factory=list)
    wall_ms: list[float] = field(default_factory=list)
    hits: dict[tuple[int, int], list[bool]] = field(default_factory=dict)
    false_positives: int = 0
    fp_frames: int = 0


def make_frames(
    family: str,
    reps: int = 2,
    n_empty: int = 40,
    seed: int = 7,
    harsh: float = 0.7,
    widths: tuple[int, ...] = WIDTHS,
    angles: tuple[int, ...] = ANGLES,
) -> list[Frame]:
    """The fixed frame set for one family (same seeds give the same scenes for both)."""
    ids = valid_ids()
    frames = []
    for width in widths:
        for angle in angles:
            wi, ai = width, angle  # seeds from the values: a subset reproduces the full set
            for r in range(reps):
                rng = np.random.default_rng([seed, wi, ai, r])
                tag_id = (
                    int(ids[rng.integers(len(ids))])
                    if family == "rctag"
                    else int(rng.integers(587))
                )
                eff = Effects.random(rng, harsh=harsh)
                sign = 1 if r % 2 == 0 else -1
                img, corners = scene(
                    rng, family, tag_id, width_to_distance(width), sign * angle, eff
                )
                frames.append(Frame(img, tag_id, corners, width, angle))
    for e in range(n_empty):
        rng = np.random.default_rng([seed, 999, e])
        eff = Effects.random(rng, harsh=harsh)
        img, _ = scene(rng, None, 0, 1.0, 0.0, eff, background=background_frame(rng))
        frames.append(Frame(img, None, None, None, None))
    return frames


SET_WIDTHS = (24, 32, 48, 64, 96)
SET_ANGLES = (0, 30, 45, 60)


def make_set_frames(
    family: str,
    name: str,
    reps: int = 1,
    n_empty: int = 8,
    seed: int = 7,
    harsh: float = 0.7,
    widths: tuple[int, ...] = SET_WIDTHS,
    angles: tuple[int, ...] = SET_ANGLES,
) -> list[Frame]:
    """Frames of one cluttered set (:mod:`codec.clutter`): tags on that set's backgrounds."""
    ids = valid_ids()
    salt = sum(map(ord, name))
    frames = []
    for width in widths:
        for angle in angles:
            for r in range(reps):
                pick = np.random.default_rng([seed, salt, width, angle, r, 1])
                tag_id = (
                    int(ids[pick.integers(len(ids))])
                    if family == "rctag"
                    else int(pick.integers(587))
                )
                rng = np.random.default_rng([seed, salt, width, angle, r])
                bg = clutter_frame(rng, name)
                eff = Effects.random(rng, harsh=harsh)
                sign = 1 if r % 2 == 0 else -1
                img, corners = scene(
                    rng, family, tag_id, width_to_distance(width), sign * angle, eff, background=bg
                )
                frames.append(Frame(img, tag_id, corners, width, angle))
    for e in range(n_empty):
        rng = np.random.default_rng([seed, salt, 999, e])
        bg = clutter_frame(rng, name)
        img, _ = scene(rng, None, 0, 1.0, 0.0, Effects.random(rng, harsh=harsh), background=bg)
        frames.append(Frame(img, None, None, None, None))
    return frames


def evaluate(detector: Detector, frames: list[Frame], repeat: int = 1) -> FamilyResult:
    return evaluate_interleaved({"x": (detector, frames)}, repeat)["x"]


def evaluate_interleaved(
    jobs: dict[str, tuple[Detector, list[Frame]]], repeat: int = 3, progress: bool = False
) -> dict[str, FamilyResult]:
    """Run every detector on frame i before any moves to frame i+1, so a shared machine's
    changing load hits all detectors alike; each time is the best of ``repeat`` runs."""
    results = {name: FamilyResult() for name in jobs}
    n = min(len(frames) for _, frames in jobs.values())
    for i in range(n):
        if progress and i % 50 == 0:
            print(f"bench: frame {i}/{n}", file=sys.stderr)
        for name, (detector, frames) in jobs.items():
            _score_frame(detector, frames[i], results[name], repeat)
    return results


def _score_frame(detector: Detector, fr: Frame, res: FamilyResult, repeat: int) -> None:
    best, best_wall = np.inf, np.inf
    for _ in range(repeat):
        # CPU time of this thread: on a shared machine wall time mostly measures the load.
        t0, w0 = time.thread_time(), time.perf_counter()
        dets = detector.detect(fr.image)
        best = min(best, time.thread_time() - t0)
        best_wall = min(best_wall, time.perf_counter() - w0)
    res.times_ms.append(best * 1e3)
    res.wall_ms.append(best_wall * 1e3)
    if fr.tag_id is None:
        res.false_positives += len(dets)
        res.fp_frames += bool(dets)
        return
    center = fr.corners.mean(axis=0)
    ok = False
    for d in dets:
        close = np.linalg.norm(d.center - center) < 0.5 * fr.width
        if d.tag_id == fr.tag_id and close:
            ok = True
        else:
            res.false_positives += 1
    res.hits.setdefault((fr.width, fr.angle), []).append(ok)


def _rate(hits: dict, pred) -> float:
    vals = [v for k, lst in hits.items() if pred(*k) for v in lst]
    return float(np.mean(vals)) if vals else float("nan")


def run(
    reps: int = 2,
    n_empty: int = 40,
    seed: int = 7,
    progress: bool = True,
    params: dict | None = None,
    harsh: float = 0.7,
    widths: tuple[int, ...] = WIDTHS,
    angles: tuple[int, ...] = ANGLES,
    repeat: int = 3,
    corners: bool = True,
    sets: bool = True,
) -> dict:
    cv2.setNumThreads(1)
    out: dict = {
        "frame_size": [640, 480],
        "widths_px": list(widths),
        "angles_deg": list(angles),
        "reps": reps,
        "harsh": harsh,
        "timing": f"thread CPU time per frame, best of {repeat}, detectors interleaved per frame",
    }
    jobs = {}
    for family in ("rctag", "apriltag36h11"):
        if progress:
            print(f"bench: making frames for {family} ...", file=sys.stderr)
        frames = make_frames(family, reps, n_empty, seed, harsh, widths, angles)
        det = Detector(family, **(params or {})) if family == "rctag" else Detector(family)
        det.detect(frames[0].image)  # warm-up (lazy tables, OpenCV init)
        jobs[family] = (det, frames)
    results = evaluate_interleaved(jobs, repeat=repeat, progress=progress)
    for family, r in results.items():
        frames = jobs[family][1]
        out[family] = {
            "median_ms": float(np.median(r.times_ms)),
            "median_wall_ms": float(np.median(r.wall_ms)),
            "p90_ms": float(np.percentile(r.times_ms, 90)),
            "recall_by_width": {str(w): _rate(r.hits, lambda ww, aa, w=w: ww == w) for w in widths},
            "recall_by_angle": {str(a): _rate(r.hits, lambda ww, aa, a=a: aa == a) for a in angles},
            "recall_goal_region": _rate(r.hits, lambda ww, aa: ww >= 24 and aa <= 60),
            "recall_grid": {
                f"{w}x{a}": _rate(r.hits, lambda ww, aa, w=w, a=a: ww == w and aa == a)
                for w in widths
                for a in angles
            },
            "false_positives": r.false_positives,
            "false_positive_frames": r.fp_frames,
            "empty_frames": n_empty,
            "frames": len(frames),
        }
    # False positives of each rctag mode (thesis §3.3.5): same frames, no timing.
    out["modes"] = {}
    rc_frames = jobs["rctag"][1]
    for mode, det in (
        ("default", jobs["rctag"][0]),
        ("strict", Detector("rctag", strict=True, **(params or {}))),
        ("MLC3000", Detector("rctag", profile="MLC3000")),
        ("LC310", Detector("rctag", profile="LC310")),
    ):
        r = results["rctag"] if mode == "default" else evaluate(det, rc_frames)
        out["modes"][mode] = {
            "false_positives": r.false_positives,
            "recall_goal_region": _rate(r.hits, lambda ww, aa: ww >= 24 and aa <= 60),
            "recall_all": _rate(r.hits, lambda ww, aa: True),
        }
    # Coarse scales first, full resolution only round their candidates (the method;
    # RCTagParams.coarse_first): its recall by width beside its time, timed against the
    # default on the same frames, interleaved.
    try:
        cf_det = Detector("rctag", **{**(params or {}), "coarse_first": True})
    except InputError as err:  # the given params have no scale pyramid to search coarse-first
        out["modes"]["coarse-first"] = {"skipped": str(err)}
        cf_det = None
    if cf_det is not None:
        if progress:
            print("bench: coarse-first mode ...", file=sys.stderr)
        cf_det.detect(rc_frames[0].image)
        out["modes"]["coarse-first"] = _coarse_first_row(
            cf_det, jobs["rctag"][0], rc_frames, widths, repeat
        )
    if sets:
        out["sets"] = run_sets(
            jobs, reps, max(1, n_empty // 5), seed, harsh, widths, angles, repeat, progress
        )
        set_frames = out["sets"].pop("_frames")
        if progress:
            print("bench: stages, 1 vs 2 threads (cluttered sets) ...", file=sys.stderr)
        out["sets"]["stages"] = stage_profile(
            Detector("rctag", **(params or {})), set_frames["rctag"], repeat
        )
        out["threads"] = {
            fam: thread_throughput(fam, set_frames[fam], params if fam == "rctag" else None)
            for fam in set_frames
        }
    # Corner accuracy and IPPE range error (codec.corner_bench), on the widths and angles of
    # this run that the corner table covers.
    if corners:
        cw = tuple(w for w in widths if w in corner_bench.WIDTHS) or corner_bench.WIDTHS
        ca = tuple(g for g in angles if g in corner_bench.ANGLES) or corner_bench.ANGLES
        if progress:
            print("bench: corner accuracy ...", file=sys.stderr)
        out["corners"] = corner_bench.run(reps=3 * reps, seed=seed, widths=cw, angles=ca)
    a, b = out["rctag"], out["apriltag36h11"]
    out["speed_ratio_rctag_over_aruco"] = a["median_ms"] / b["median_ms"]
    cells = [(w, g) for w in widths for g in angles if w >= 24 and g <= 60]
    out["goal_cells_rctag_below_aruco"] = [
        f"{w}x{g}" for w, g in cells if a["recall_grid"][f"{w}x{g}"] < b["recall_grid"][f"{w}x{g}"]
    ]
    out["goals"] = {
        "median_ms_le_6": a["median_ms"] <= 6.0,
        "not_slower_than_aruco": a["median_ms"] <= b["median_ms"],
        "recall_ge_aruco_in_goal_cells": not out["goal_cells_rctag_below_aruco"],
        "zero_false_positives": a["false_positives"] == 0,
    }
    if sets:
        per = out["sets"]["per_set"].values()
        out["goals"]["not_slower_than_aruco_every_set"] = all(v["speed_ratio"] <= 1 for v in per)
        out["goals"]["cluttered_median_ms_le_4"] = out["sets"]["cluttered"]["rctag_median_ms"] <= 4
        out["goals"]["recall_ge_aruco_every_set"] = all(
            v["rctag"]["recall_goal_region"] >= v["apriltag36h11"]["recall_goal_region"]
            for v in per
        )
        out["goals"]["zero_false_positives_every_set"] = all(
            v["rctag"]["false_positives"] == 0 for v in per
        )
    if corners:
        out["goals"].update(out["corners"]["goals"])
    return out


def _coarse_first_row(cf_det, default_det, frames: list, widths: tuple, repeat: int) -> dict:
    """Coarse-first's recall by width and time, timed against the default detector on the
    same frames, interleaved."""
    pair = evaluate_interleaved(
        {"default": (default_det, frames), "coarse-first": (cf_det, frames)}, repeat
    )
    r, base = pair["coarse-first"], pair["default"]
    return {
        "false_positives": r.false_positives,
        "recall_goal_region": _rate(r.hits, lambda ww, aa: ww >= 24 and aa <= 60),
        "recall_all": _rate(r.hits, lambda ww, aa: True),
        "recall_by_width": {str(w): _rate(r.hits, lambda ww, aa, w=w: ww == w) for w in widths},
        "default_recall_by_width": {
            str(w): _rate(base.hits, lambda ww, aa, w=w: ww == w) for w in widths
        },
        "median_ms": float(np.median(r.times_ms)),
        "default_median_ms": float(np.median(base.times_ms)),
        "speed_ratio_over_default": float(np.median(r.times_ms) / np.median(base.times_ms)),
    }


def run_sets(
    jobs: dict,
    reps: int,
    n_empty: int,
    seed: int,
    harsh: float,
    widths: tuple[int, ...],
    angles: tuple[int, ...],
    repeat: int,
    progress: bool,
) -> dict:
    """Both detectors on each cluttered set (:data:`codec.clutter.SETS`), interleaved per frame."""
    sw = tuple(w for w in widths if 24 <= w <= 96) or widths
    sa = tuple(g for g in angles if g <= 60) or angles
    per_set: dict = {}
    pooled: dict[str, list[float]] = {"rctag": [], "apriltag36h11": []}
    all_frames: dict[str, list[Frame]] = {"rctag": [], "apriltag36h11": []}
    for name in SETS:
        if progress:
            print(f"bench: cluttered set {name} ...", file=sys.stderr)
        set_jobs = {
            fam: (det, make_set_frames(fam, name, reps, n_empty, seed, harsh, sw, sa))
            for fam, (det, _frames) in jobs.items()
        }
        res = evaluate_interleaved(set_jobs, repeat=repeat)
        for fam, (_det, frames) in set_jobs.items():
            all_frames[fam] += frames
        row: dict = {"frames": len(set_jobs["rctag"][1]), "empty_frames": n_empty}
        for fam, r in res.items():
            pooled[fam] += r.times_ms
            row[fam] = {
                "median_ms": float(np.median(r.times_ms)),
                "p90_ms": float(np.percentile(r.times_ms, 90)),
                "recall_goal_region": _rate(r.hits, lambda ww, aa: ww >= 24 and aa <= 60),
                "false_positives": r.false_positives,
            }
        row["speed_ratio"] = row["rctag"]["median_ms"] / row["apriltag36h11"]["median_ms"]
        per_set[name] = row
    a, b = float(np.median(pooled["rctag"])), float(np.median(pooled["apriltag36h11"]))
    return {
        "widths_px": list(sw),
        "angles_deg": list(sa),
        "per_set": per_set,
        "cluttered": {"rctag_median_ms": a, "aruco_median_ms": b, "speed_ratio": a / b},
        "_frames": all_frames,  # taken out by run(): the stage profile and threads use them
    }


def stage_profile(detector: Detector, frames: list[Frame], repeat: int = 3) -> dict:
    """Mean thread CPU ms per frame of each pipeline stage (:class:`StageClock`), over
    ``frames``; each stage's figure is the smallest of ``repeat`` passes over all frames."""
    impl = detector._impl
    best: dict[str, float] = {}
    try:
        for _ in range(max(1, repeat)):
            impl.clock = clock = StageClock()
            for fr in frames:
                impl.detect(fr.image)
            for k, v in clock.ms.items():
                best[k] = min(best.get(k, np.inf), v / len(frames))
    finally:
        impl.clock = None
    return {
        "frames": len(frames),
        "timing": f"mean thread CPU ms per frame, smallest of {repeat} passes per stage",
        "ms_per_frame": {k: round(v, 4) for k, v in best.items()},
        "total_ms": round(sum(best.values()), 4),
    }


def thread_throughput(
    family: str, frames: list[Frame], params: dict | None = None, threads: tuple = (1, 2)
) -> dict:
    """Frames per second of wall time when ``n`` threads (one detector each, as one per
    camera) share ``frames``, for each ``n`` in ``threads``.  OpenCV's own threads stay at 1,
    so any overlap comes from the calls that release the GIL (OpenCV, the compiled kernels);
    the Python glue between them holds it.  On a shared machine this is load-sensitive: the
    figures of one run are comparable with each other, not across runs."""
    images = [fr.image for fr in frames]
    out: dict = {"frames": len(images)}
    for n in threads:
        dets = [Detector(family, **(params or {})) for _ in range(n)]
        for d in dets:
            d.detect(images[0])  # warm-up (lazy tables, compiled kernels)
        chunks = [images[i::n] for i in range(n)]
        with ThreadPoolExecutor(max_workers=n) as ex:
            w0 = time.perf_counter()
            list(ex.map(lambda job: [job[0].detect(im) for im in job[1]], zip(dets, chunks)))
            wall = time.perf_counter() - w0
        out[f"{n}_threads_fps"] = len(images) / wall
    if 1 in threads and 2 in threads:
        out["speedup_2_over_1"] = out["2_threads_fps"] / out["1_threads_fps"]
    return out


def format_report(out: dict) -> str:
    a, b = out["rctag"], out["apriltag36h11"]

    def row(name: str, x: str, y: str, note: str = "") -> str:
        return f"{name:26}{x:>10}{y:>12}  {note}".rstrip()

    ratio = out["speed_ratio_rctag_over_aruco"]
    lines = [
        "rctag bench: 640x480 synthetic frames, one core (cv2.setNumThreads(1))",
        row("", "rctag", "aruco36h11"),
        row(
            "median CPU ms/frame",
            f"{a['median_ms']:.2f}",
            f"{b['median_ms']:.2f}",
            f"ratio {ratio:.2f}",
        ),
        row("median wall ms/frame", f"{a['median_wall_ms']:.2f}", f"{b['median_wall_ms']:.2f}"),
        row("p90 CPU ms/frame", f"{a['p90_ms']:.2f}", f"{b['p90_ms']:.2f}"),
        row(
            "false positives",
            str(a["false_positives"]),
            str(b["false_positives"]),
            f"({a['empty_frames']} tag-free frames + wrong IDs)",
        ),
        row(
            "recall >=24px, <=60deg",
            f"{a['recall_goal_region']:.3f}",
            f"{b['recall_goal_region']:.3f}",
        ),
        "recall by width (px):",
    ]
    for w in out["widths_px"]:
        lines.append(
            row(
                f"  {w}",
                f"{a['recall_by_width'][str(w)]:.3f}",
                f"{b['recall_by_width'][str(w)]:.3f}",
            )
        )
    lines.append("recall by angle (deg):")
    for g in out["angles_deg"]:
        lines.append(
            row(
                f"  {g}",
                f"{a['recall_by_angle'][str(g)]:.3f}",
                f"{b['recall_by_angle'][str(g)]:.3f}",
            )
        )
    below = out["goal_cells_rctag_below_aruco"]
    lines.append(
        "goal cells (width x angle) where rctag recall < aruco: " + (", ".join(below) or "none")
    )
    lines.append("rctag modes (false positives / recall in goal region / recall overall):")
    for mode, m in out.get("modes", {}).items():
        if "skipped" in m:
            lines.append(f"  {mode:10} skipped: {m['skipped']}")
            continue
        fp, rg, ra = m["false_positives"], m["recall_goal_region"], m["recall_all"]
        lines.append(f"  {mode:10}{fp:6d}{rg:10.3f}{ra:10.3f}")
    cf = out.get("modes", {}).get("coarse-first")
    if cf and "skipped" not in cf:
        lines.append(
            f"coarse-first: {cf['median_ms']:.2f} ms against the default's "
            f"{cf['default_median_ms']:.2f} (ratio {cf['speed_ratio_over_default']:.2f}); "
            "recall by width (coarse-first / default): "
            + ", ".join(
                f"{w} px {v:.2f}/{cf['default_recall_by_width'][w]:.2f}"
                for w, v in cf["recall_by_width"].items()
            )
        )
    if "sets" in out:
        lines.append("cluttered sets (median CPU ms rctag / aruco, ratio, recall >=24px <=60deg):")
        for name, v in out["sets"]["per_set"].items():
            x, y = v["rctag"], v["apriltag36h11"]
            lines.append(
                f"  {name:8}{x['median_ms']:8.2f}{y['median_ms']:8.2f}{v['speed_ratio']:7.2f}"
                f"{x['recall_goal_region']:8.3f}{y['recall_goal_region']:7.3f}"
                f"  fp {x['false_positives']}/{y['false_positives']}"
            )
        c = out["sets"]["cluttered"]
        lines.append(
            f"  {'all':8}{c['rctag_median_ms']:8.2f}{c['aruco_median_ms']:8.2f}"
            f"{c['speed_ratio']:7.2f}"
        )
        if "stages" in out["sets"]:
            st = out["sets"]["stages"]
            lines.append(f"rctag stages on the cluttered sets ({st['timing']}):")
            for k, v in st["ms_per_frame"].items():
                lines.append(f"  {k:28}{v:7.3f}")
            lines.append(f"  {'total':28}{st['total_ms']:7.3f}")
    if "threads" in out:
        lines.append("throughput on the cluttered frames, frames/s of wall time (1 / 2 threads):")
        for fam, t in out["threads"].items():
            lines.append(
                f"  {fam:14}{t['1_threads_fps']:7.1f}{t['2_threads_fps']:7.1f}"
                f"  x{t['speedup_2_over_1']:.2f}"
            )
    goals = ", ".join(f"{k}={'yes' if v else 'NO'}" for k, v in out["goals"].items())
    lines.append(f"goals: {goals}")
    if "corners" in out:
        lines.append(corner_bench.format_report(out["corners"]))
    return "\n".join(lines)
