"""``rctag tune``: sequential parameter estimation over a labelled folder (thesis §3.3.3).

As in the thesis (fig. 3.13), the three parameters are maximised one after the other:
σ with ``t_w = 0.3, t_c = 0``; then ``t_w`` with the best σ and ``t_c = 0``; then ``t_c`` with
the best σ and ``t_w``.  The score is the *detection rate*: the fraction of images with a tag
(``tag_id >= 0``) where the labelled ID is found.  Images without a tag count false positives.
The sweep uses the thesis's ``threshold="image"`` (window ``t_w`` of the image) unless told
otherwise.  Ties go to the first (smallest) value.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass

import numpy as np

from codec.detection import Detector
from codec.labels import Label

SIGMAS = (0.0, 0.3, 0.5, 0.8, 1.0, 1.5, 2.0)
T_WS = (0.05, 0.1, 0.2, 0.3, 0.5, 0.7, 0.9)
T_CS = (-5.0, 0.0, 3.0, 7.0, 11.0, 15.0, 21.0, 30.0)


@dataclass
class Score:
    rate: float
    false_positives: int


def score(labels: list[Label], images: list[np.ndarray], **params: object) -> Score:
    det = Detector("rctag", **params)
    hits, n, fps = 0, 0, 0
    for lb, img in zip(labels, images):
        found = {d.tag_id for d in det.detect(img)}
        if lb.tag_id >= 0:
            n += 1
            hits += lb.tag_id in found
            fps += len(found - {lb.tag_id})
        else:
            fps += len(found)
    return Score(hits / n if n else float("nan"), fps)


def tune(
    labels: list[Label],
    images: list[np.ndarray],
    threshold: str = "image",
    sigmas: tuple[float, ...] = SIGMAS,
    t_ws: tuple[float, ...] = T_WS,
    t_cs: tuple[float, ...] = T_CS,
    progress: bool = True,
    **fixed: object,
) -> dict:
    def sweep(name: str, values: tuple[float, ...], **base: object) -> tuple[float, list[dict]]:
        curve = []
        for i, v in enumerate(values):
            s = score(labels, images, threshold=threshold, **fixed, **base, **{name: v})
            curve.append({"value": float(v), "rate": s.rate, "false_positives": s.false_positives})
            if progress:
                print(
                    f"tune: {name}={v:g} rate={s.rate:.3f} ({i + 1}/{len(values)})", file=sys.stderr
                )
        best = max(curve, key=lambda c: c["rate"])["value"]  # first max wins ties
        return best, curve

    sigma, c_sigma = sweep("sigma", sigmas, t_w=0.3, t_c=0.0)
    t_w, c_tw = sweep("t_w", t_ws, sigma=sigma, t_c=0.0)
    t_c, c_tc = sweep("t_c", t_cs, sigma=sigma, t_w=t_w)
    return {
        "images": len(labels),
        "with_tag": sum(lb.tag_id >= 0 for lb in labels),
        "threshold": threshold,
        "best": {"sigma": sigma, "t_w": t_w, "t_c": t_c},
        "curves": {"sigma": c_sigma, "t_w": c_tw, "t_c": c_tc},
    }


def plot(result: dict, path) -> None:
    """Three panels like fig. 3.13 (detection rate against σ, t_w, t_c), saved as PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from plumbing.atomic import write_atomic

    fig, axes = plt.subplots(1, 3, figsize=(12, 3.6))
    names = [
        ("sigma", "Gaussian blur σ"),
        ("t_w", "threshold window t_w"),
        ("t_c", "threshold constant t_c"),
    ]
    for ax, (key, label) in zip(axes, names):
        c = result["curves"][key]
        ax.plot([p["value"] for p in c], [p["rate"] for p in c], "o-")
        ax.axvline(result["best"][key], color="r", ls="--", lw=1)
        ax.set_xlabel(label)
        ax.set_ylabel("detection rate")
        ax.set_ylim(0, 1.02)
        ax.grid(alpha=0.3)
    fig.suptitle(f"rctag tune ({result['images']} images, threshold={result['threshold']})")
    fig.tight_layout()
    write_atomic(path, lambda p: fig.savefig(p, dpi=100, format="png"))
    plt.close(fig)


def format_result(result: dict) -> str:
    lines = [f"rctag tune: {result['images']} images ({result['with_tag']} with a tag)"]
    for key in ("sigma", "t_w", "t_c"):
        pts = "  ".join(f"{p['value']:g}:{p['rate']:.2f}" for p in result["curves"][key])
        lines.append(f"{key:>5}  {pts}")
    b = result["best"]
    lines.append(f"best: sigma={b['sigma']:g} t_w={b['t_w']:g} t_c={b['t_c']:g}")
    return "\n".join(lines)
