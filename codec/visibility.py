"""``rctag visibility``: the visibility annulus sector (α, r, R) from labelled images (§3.3.4).

Detection rates are computed per distance for the face-on images (``|angle| <= face_tol``) and
per (distance, |angle|).  At the chosen rate ``p``:

* ``r`` and ``R`` bound the run of consecutive face-on distances, containing the best one,
  whose rate is >= p (the thesis: "significant drop-offs before 0.7 and after 4.5 meters");
* ``α`` is the largest |angle| such that every angle up to it, pooled over the distances in
  [r, R], has rate >= p (the thesis's "recognition begins to fail at around 30°").

Signed angles are pooled by magnitude: the sector is symmetric, as the thesis models it.
"""

from __future__ import annotations

import sys

import numpy as np

from codec.detection import Detector
from codec.labels import Label


def rates(
    labels: list[Label], images: list[np.ndarray], progress: bool = True, **params: object
) -> list[dict]:
    det = Detector("rctag", **params)
    rows = []
    n = len(labels)
    for i, (lb, img) in enumerate(zip(labels, images)):
        if lb.tag_id < 0 or not np.isfinite(lb.distance_m) or not np.isfinite(lb.angle_deg):
            continue
        ok = any(d.tag_id == lb.tag_id for d in det.detect(img))
        rows.append({"distance_m": lb.distance_m, "angle_deg": abs(lb.angle_deg), "ok": ok})
        if progress and (i + 1) % 50 == 0:
            print(f"visibility: {i + 1}/{n} images", file=sys.stderr)
    return rows


def estimate(rows: list[dict], rate: float = 0.9, face_tol: float = 5.0) -> dict:
    if not rows:
        return {"error": "no labelled tag images with distance and angle"}
    d = np.array([r["distance_m"] for r in rows])
    a = np.array([r["angle_deg"] for r in rows])
    ok = np.array([r["ok"] for r in rows], dtype=float)
    dists = np.unique(np.round(d, 3))
    face = a <= face_tol
    by_d = {
        float(x): float(ok[face & (np.round(d, 3) == x)].mean())
        for x in dists
        if (face & (np.round(d, 3) == x)).any()
    }
    out: dict = {"rate": rate, "by_distance": by_d, "alpha_deg": None, "r_m": None, "R_m": None}
    angles = np.unique(np.round(a, 1))
    grid = {}
    for x in dists:
        for g in angles:
            m = (np.round(d, 3) == x) & (np.round(a, 1) == g)
            if m.any():
                grid[f"{x:g}@{g:g}"] = float(ok[m].mean())
    out["by_distance_angle"] = grid
    if not by_d:
        return out
    ds = sorted(by_d)
    best = max(range(len(ds)), key=lambda i: by_d[ds[i]])
    if by_d[ds[best]] < rate:
        return out
    lo = hi = best
    while lo > 0 and by_d[ds[lo - 1]] >= rate:
        lo -= 1
    while hi < len(ds) - 1 and by_d[ds[hi + 1]] >= rate:
        hi += 1
    r_m, R_m = ds[lo], ds[hi]
    out["r_m"], out["R_m"] = r_m, R_m
    inside = (np.round(d, 3) >= r_m) & (np.round(d, 3) <= R_m)
    alpha = None
    by_a = {}
    for g in angles:
        m = inside & (np.round(a, 1) == g)
        if m.any():
            by_a[float(g)] = float(ok[m].mean())
    for g in sorted(by_a):
        if by_a[g] >= rate:
            alpha = g
        else:
            break
    out["by_angle_in_range"] = by_a
    out["alpha_deg"] = alpha
    return out


def plot(rows: list[dict], est: dict, path) -> None:
    """Like fig. 3.16: (a) rate vs distance face-on, (b) rate vs angle, one curve per distance."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from plumbing.atomic import write_atomic

    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4))
    bd = est.get("by_distance", {})
    ax1.plot(list(bd), list(bd.values()), "o-")
    for key in ("r_m", "R_m"):
        if est.get(key) is not None:
            ax1.axvline(est[key], color="r", ls="--", lw=1)
    ax1.axhline(est["rate"], color="gray", ls=":", lw=1)
    ax1.set_xlabel("distance (m), face-on")
    ax1.set_ylabel("detection rate")
    ax1.set_ylim(0, 1.02)
    d = np.array([r["distance_m"] for r in rows])
    a = np.array([r["angle_deg"] for r in rows])
    ok = np.array([r["ok"] for r in rows], dtype=float)
    for x in np.unique(np.round(d, 3)):
        m = np.round(d, 3) == x
        gs = np.unique(np.round(a[m], 1))
        ax2.plot(gs, [ok[m & (np.round(a, 1) == g)].mean() for g in gs], "o-", label=f"{x:g} m")
    if est.get("alpha_deg") is not None:
        ax2.axvline(est["alpha_deg"], color="r", ls="--", lw=1)
    ax2.axhline(est["rate"], color="gray", ls=":", lw=1)
    ax2.set_xlabel("|angle| (deg)")
    ax2.set_ylim(0, 1.02)
    ax2.legend(fontsize=7)
    fig.suptitle(
        f"visibility at rate {est['rate']:g}: alpha={est.get('alpha_deg')} "
        f"r={est.get('r_m')} R={est.get('R_m')}"
    )
    fig.tight_layout()
    write_atomic(path, lambda p: fig.savefig(p, dpi=100, format="png"))
    plt.close(fig)


def format_estimate(est: dict) -> str:
    lines = [f"rctag visibility at detection rate {est['rate']:g}:"]
    for x, v in est.get("by_distance", {}).items():
        lines.append(f"  {x:6.2f} m face-on: {v:.2f}")
    for g, v in est.get("by_angle_in_range", {}).items():
        lines.append(f"  {g:6.1f} deg within [r, R]: {v:.2f}")
    lines.append(
        f"alpha = {est.get('alpha_deg')} deg, r = {est.get('r_m')} m, R = {est.get('R_m')} m"
    )
    return "\n".join(lines)
