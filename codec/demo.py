"""``rctag demo``: render a tag, warp it in perspective into a real photo, detect it."""

from __future__ import annotations

import numpy as np

from codec.detection import Detector
from codec.synth import Effects, background_frame, scene


def run_demo(
    tag_id: int = 42,
    distance_m: float = 1.2,
    angle_deg: float = 30.0,
    background: str = "astronaut",
    seed: int = 1,
) -> dict:
    rng = np.random.default_rng(seed)
    bg = background_frame(rng, name=background)
    eff = Effects(blur_sigma=0.6, noise_std=3.0, gradient=0.3, glare=30.0, jpeg_quality=80)
    img, truth = scene(
        rng, "rctag", tag_id, distance_m, angle_deg, eff, background=bg, roll_deg=15.0
    )
    dets = Detector("rctag").detect(img)
    hit = next((d for d in dets if d.tag_id == tag_id), None)
    err = float(np.linalg.norm(hit.corners - truth, axis=1).max()) if hit else None
    return {
        "tag_id": tag_id,
        "background": f"skimage.data.{background}",
        "distance_m": distance_m,
        "angle_deg": angle_deg,
        "truth_corners": truth.round(2).tolist(),
        "detections": [d.to_json() for d in dets],
        "detected": hit is not None,
        "max_corner_error_px": None if err is None else round(err, 3),
        "image": img,
    }


def annotate(img: np.ndarray, detections: list[dict]) -> np.ndarray:
    import cv2

    out = cv2.cvtColor(img, cv2.COLOR_GRAY2BGR)
    for d in detections:
        c = np.array(d["corners"], dtype=np.float32)
        cv2.polylines(out, [np.round(c).astype(np.int32)], True, (0, 0, 255), 2)
        cv2.circle(out, tuple(int(v) for v in np.round(c[0])), 5, (0, 255, 0), -1)  # top-left
        cv2.putText(
            out,
            str(d["tag_id"]),
            tuple(int(v) for v in c.mean(0)),
            cv2.FONT_HERSHEY_SIMPLEX,
            0.8,
            (0, 0, 255),
            2,
        )
    return out
