"""Sub-pixel corners (codec.corner_refine) and the corner table of ``rctag bench``."""

import numpy as np

import codec
from codec import corner_bench
from codec.corner_refine import refine_corners
from codec.rctag_detector import RCTagDetector
from codec.synth import scene, width_to_distance


def _errors(det, widths, seeds=4):
    sq = []
    for width in widths:
        for seed in range(seeds):
            rng = np.random.default_rng([width, seed, 3])
            eff = corner_bench.corner_effects(rng)
            angle = float(rng.uniform(-50, 50))
            img, truth = scene(rng, "rctag", 1237, width_to_distance(width), angle, eff)
            (d,) = det.detect(img)
            sq.extend(((d.corners - truth) ** 2).sum(axis=1))
    return float(np.sqrt(np.mean(sq)))


def test_edge_refinement_beats_the_contour_corners_on_blurred_noisy_frames():
    widths = (32, 64, 128)
    refined = _errors(codec.Detector(), widths)
    contour = _errors(codec.Detector(edge_refine=False), widths)
    assert refined < 0.25
    assert refined < 0.7 * contour


def test_refinement_is_unbiased_on_an_ideal_blurred_square():
    import cv2

    img = np.full((200, 200), 220, np.float32)
    img[50:150, 60:160] = 30  # black square, corners at pixel-centre coords 49.5 / 149.5
    img = cv2.GaussianBlur(img, (0, 0), 1.2).astype(np.uint8)
    truth = np.array([[59.5, 49.5], [159.5, 49.5], [159.5, 149.5], [59.5, 149.5]])
    rough = truth + np.array([[0.6, -0.4], [-0.5, 0.5], [0.4, -0.6], [-0.3, 0.2]])
    (q,) = refine_corners(img, rough[None])
    assert np.abs(q - truth).max() < 0.05


def test_refinement_keeps_corners_it_cannot_trust():
    flat = np.full((100, 100), 128, np.uint8)  # no edge at all
    quad = np.array([[[20.0, 20.0], [80.0, 20.0], [80.0, 80.0], [20.0, 80.0]]])
    assert np.array_equal(refine_corners(flat, quad), quad)
    assert refine_corners(flat, np.empty((0, 4, 2))).shape == (0, 4, 2)


def test_sampling_many_quads_at_once():
    # cv2.remap refuses maps with a side >= 32767; 400 quads of 100 samples must still work
    img = np.arange(100 * 100, dtype=np.uint32).reshape(100, 100) % 251
    img = img.astype(np.uint8)
    pts = np.tile(np.array([[10.0, 20.0]]), (400, 100, 1))
    vals = RCTagDetector(codec.DEFAULTS)._sample(img, pts)
    assert vals.shape == (400, 100) and np.all(vals == img[20, 10])


def test_corner_table_compares_with_aruco():
    out = corner_bench.run(reps=2, widths=(48,), angles=(30,))
    cell = out["cells"]["48x30"]
    assert cell["common_frames"] == 2
    for m in corner_bench.METHODS:
        assert 0 < cell[m]["corner_rms_px"] < 1.5
    assert out["summary"]["rctag"]["range_err_median_pct_ge40"] < 5.0
    assert set(out["goals"]) == {"corner_rms_le_aruco", "range_err_le_5pct_ge40"}


def test_small_steep_tags_on_cluttered_sets():
    """24-32 px tags at 60 deg that only the outer-side fallback (an outline merged with data
    edges, or whose holes are all tiny), the edge refinement before reading or the sharpened
    re-read (cells ~1.2 px wide) recover."""
    from codec.bench import make_set_frames

    text = make_set_frames("rctag", "text", 2, 0)[14]
    office = make_set_frames("rctag", "office", 2, 0)
    rocket = make_set_frames("rctag", "rocket", 2, 0)[6]  # its outline's holes are all tiny
    cases = [
        (text, {"outer_fallback": False}),
        (rocket, {"outer_fallback": False}),
        # a 24 px tag at 60 deg whose lone black cells read white unless the grid is sharpened
        (office[7], {"sharpen_small_cells": False}),
        (office[6], {"edge_refine": False, "sharpen_small_cells": False}),
        (office[15], {"edge_refine": False}),
    ]
    for frame, without in cases:
        assert [d.tag_id for d in codec.Detector().detect(frame.image)] == [frame.tag_id]
        assert codec.Detector(**without).detect(frame.image) == []
