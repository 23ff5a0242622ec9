import cv2
import numpy as np
import pytest

import codec
from codec.synth import BACKGROUNDS, Effects, background_frame, scene, width_to_distance


def _corner_err(det, truth):
    return float(np.abs(det.corners - truth).max())


@pytest.mark.parametrize("roll", range(0, 360, 30))
def test_rotation_invariance_and_corner_order(roll):
    rng = np.random.default_rng(roll)
    img, truth = scene(
        rng, "rctag", 42, width_to_distance(90), 0.0, Effects(), roll_deg=float(roll)
    )
    dets = codec.Detector().detect(img)
    assert [d.tag_id for d in dets] == [42]
    # corners are TL, TR, BR, BL of the tag itself, whatever its roll in the image
    assert _corner_err(dets[0], truth) < 1.0


@pytest.mark.parametrize("angle", [-60, -45, -30, 0, 20, 40, 60])
def test_perspective_invariance(angle):
    rng = np.random.default_rng(100 + angle)
    eff = Effects(blur_sigma=0.5, noise_std=2.0, jpeg_quality=90)
    img, truth = scene(rng, "rctag", 1237, width_to_distance(100), float(angle), eff, roll_deg=10.0)
    dets = codec.Detector().detect(img)
    assert [d.tag_id for d in dets] == [1237]
    assert _corner_err(dets[0], truth) < 1.5


def test_flat_and_low_contrast_quads_are_never_tags():
    img = np.full((480, 640), 230, np.uint8)
    cv2.rectangle(img, (40, 40), (160, 160), 0, -1)  # solid black square: "ID 0"
    cv2.rectangle(img, (220, 40), (340, 160), 120, -1)  # flat gray square
    cv2.rectangle(img, (400, 40), (520, 160), 0, -1)  # black frame, white inside
    cv2.rectangle(img, (424, 64), (496, 136), 255, -1)
    tag = codec.render(42, 120, quiet_zone=0)
    low = (200 + tag.astype(np.float32) * (12 / 255)).astype(np.uint8)  # 12 gray levels contrast
    img[260:380, 60:180] = low
    cb = (np.indices((120, 120)).sum(axis=0) // 12 % 2 * 255).astype(np.uint8)  # checkerboard
    img[260:380, 300:420] = cb
    for det in (codec.Detector(), codec.Detector(strict=True), codec.Detector(profile="MLC3000")):
        assert det.detect(img) == []


def test_no_false_positives_on_background_photos():
    det = codec.Detector()
    strict = codec.Detector(strict=True)
    n = 0
    for name in BACKGROUNDS:
        for seed in range(3):
            rng = np.random.default_rng([seed, 5])
            bg = background_frame(rng, name=name)
            img, _ = scene(rng, None, 0, 1.0, 0.0, Effects.random(rng), background=bg)
            assert det.detect(img) == [], name
            assert strict.detect(img) == [], name
            n += 1
    assert n == 3 * len(BACKGROUNDS)


def test_strict_mode_accepts_no_corrected_bytes():
    tag = codec.render(42, 200, quiet_zone=2)
    # blacken one white data cell (20 px cells): one RS byte is wrong
    g = codec.encode(42)
    r, c = np.argwhere(g == 1)[0]
    y, x = 40 + 20 * (2 + r), 40 + 20 * (2 + c)
    tag[y : y + 20, x : x + 20] = 0
    img = np.full((480, 640), 128, np.uint8)
    img[100:380, 100:380] = tag
    dets = codec.Detector().detect(img)
    assert [(d.tag_id, d.corrected_bytes) for d in dets] == [(42, 1)]
    assert codec.Detector(strict=True).detect(img) == []


def test_profiles_and_overrides():
    rng = np.random.default_rng(1)
    img, _ = scene(rng, "rctag", 7, width_to_distance(80), 10.0, Effects(noise_std=2.0))
    for prof in ("MLC3000", "LC310"):
        det = codec.Detector(profile=prof)
        assert det.params.threshold == "image"
        assert [d.tag_id for d in det.detect(img)] == [7]
    assert codec.PROFILES["MLC3000"].sigma == 0.5 and codec.PROFILES["MLC3000"].t_c == 21
    assert codec.PROFILES["LC310"].t_w == 0.1 and codec.PROFILES["LC310"].t_c == 7
    assert codec.Detector(profile="LC310", t_c=3).params.t_c == 3
    with pytest.raises(codec.InputError, match="profile"):
        codec.Detector(profile="nope")
    with pytest.raises(codec.InputError, match="parameter"):
        codec.Detector(bogus=1)
    with pytest.raises(codec.InputError, match="family"):
        codec.Detector(family="qr")


def test_pose_from_ippe_square():
    rng = np.random.default_rng(2)
    d_true = 1.5
    img, _ = scene(rng, "rctag", 42, d_true, 25.0, Effects(), roll_deg=0.0)
    k = np.array([[470.0, 0, 320], [0, 470.0, 240], [0, 0, 1]])
    (det,) = codec.Detector().detect(img, camera_matrix=k, tag_size=0.155)
    assert det.tvec is not None
    assert abs(det.tvec[2] - d_true) / d_true < 0.05  # scene distance is the depth
    rot, _ = cv2.Rodrigues(det.rvec)
    # the tag's normal is turned ~25 degrees away from the line of sight (plus <= 10 deg pitch)
    normal = rot[:, 2]
    ray = det.tvec / np.linalg.norm(det.tvec)
    off_axis = np.degrees(np.arccos(abs(normal @ ray)))
    assert 20.0 < off_axis < 32.0


def test_apriltag_family_same_interface_and_corner_order():
    rng = np.random.default_rng(4)
    img, truth = scene(
        rng, "apriltag36h11", 17, width_to_distance(90), 20.0, Effects(), roll_deg=70.0
    )
    dets = codec.Detector("apriltag36h11").detect(img)
    assert [(d.tag_id, d.family) for d in dets] == [(17, "apriltag36h11")]
    assert _corner_err(dets[0], truth) < 1.5
    assert codec.Detector().detect(img) == []  # an AprilTag is not an RCTag


@pytest.mark.parametrize(
    "image, match",
    [
        (np.zeros((0, 10), np.uint8), "empty"),
        (np.zeros((100, 100), np.float32), "dtype"),
        (np.zeros((100,), np.uint8), "shape"),
        (np.zeros((100, 100, 2), np.uint8), "shape"),
        (np.zeros((7000, 7000), np.uint8), "too large"),
        ([[0, 1], [1, 0]], "numpy array"),
    ],
)
def test_bad_images_raise_input_error(image, match):
    with pytest.raises(codec.InputError, match=match):
        codec.Detector().detect(image)


def test_bgr_input_is_accepted():
    rng = np.random.default_rng(5)
    img, _ = scene(rng, "rctag", 42, width_to_distance(80), 0.0, Effects())
    bgr = cv2.cvtColor(img, cv2.COLOR_GRAY2BGR)
    assert [d.tag_id for d in codec.Detector().detect(bgr)] == [42]


def test_detector_pickles_for_process_pools():
    import pickle

    rng = np.random.default_rng(6)
    img, _ = scene(rng, "rctag", 42, width_to_distance(80), 0.0, Effects())
    for det in (codec.Detector(strict=True), codec.Detector("apriltag36h11")):
        clone = pickle.loads(pickle.dumps(det))
        assert clone.family == det.family
        assert [d.tag_id for d in clone.detect(img)] == [d.tag_id for d in det.detect(img)]


@pytest.mark.parametrize("width", [24, 48, 100, 200])
def test_corner_accuracy_on_clean_renders(width):
    """The fitted-side corners (and, at coarse scales, cornerSubPix) are sub-pixel accurate:
    this is what HOLE_OFFSET / HOLE_OFFSET_UNDILATED in rctag_detector were chosen on."""
    errs = []
    for seed in range(6):
        rng = np.random.default_rng([width, seed])
        img, truth = scene(
            rng,
            "rctag",
            42,
            width_to_distance(width),
            float(rng.uniform(-40, 40)),
            Effects(noise_std=1.0),
        )
        (det,) = codec.Detector().detect(img)
        errs.append(np.linalg.norm(det.corners - truth, axis=1).mean())
    assert np.median(errs) < 0.6


def test_border_darkness_gate_keeps_dark_outlines_and_drops_light_ones():
    """The contour gate before Douglas-Peucker: a tag's outline is dark just inside."""
    from codec.rctag_detector import _dark_inside

    img = np.full((200, 300), 230, np.uint8)
    cv2.rectangle(img, (20, 20), (120, 120), 25, -1)  # dark square on light paper
    img[150:200] = 40
    cv2.rectangle(img, (160, 20), (260, 120), 25, -1)  # light pane in a dark frame
    cv2.rectangle(img, (170, 30), (250, 110), 240, -1)
    edges = cv2.Canny(img, 60, 180, L2gradient=True)
    contours, hier = cv2.findContours(edges, cv2.RETR_CCOMP, cv2.CHAIN_APPROX_NONE)
    holes = [c for c, h in zip(contours, hier[0]) if h[3] >= 0 and len(c) > 100]
    dark = _dark_inside(img, holes, codec.DEFAULTS)
    left = [c[:, 0, 0].mean() < 140 for c in holes]
    assert len(holes) == 3 and sum(left) == 1  # the square, the frame's outer and inner edge
    for d, is_left, c in zip(dark, left, holes):
        if is_left:
            assert d  # the black square: dark inside its outline
        elif cv2.contourArea(c) < 80 * 80 + 200:
            assert not d  # the frame's inner edge: the light pane is inside
    # a detector without the gate finds the same tag
    rng = np.random.default_rng(3)
    frame, _ = scene(rng, "rctag", 42, width_to_distance(48), 30.0, Effects(noise_std=2.0))
    with_gate = [d.tag_id for d in codec.Detector().detect(frame)]
    assert with_gate == [42] == [d.tag_id for d in codec.Detector(dark_gate=False).detect(frame)]


def test_light_ring_finds_small_steep_tags_whose_border_edge_canny_lost():
    """The text set's two 24 px / 60 deg tags (``rctag bench --sets``): on dark text, Canny
    keeps only the quiet zone's outer edge, so the loop is light inside and has no compact
    hole.  ``light_ring`` finds the border as the dark blob inside it; without it neither
    tag is found."""
    from codec.bench import make_set_frames

    frames = make_set_frames("rctag", "text", 2, 0, 7, 0.7, (24,), (60,))
    assert len(frames) == 2
    on, off = codec.Detector(), codec.Detector(light_ring=False)
    for f in frames:
        found = on.detect(f.image)
        assert [d.tag_id for d in found] == [f.tag_id]
        err = np.linalg.norm(found[0].corners - f.corners, axis=1)
        assert err.max() < 1.5  # px: corners from the blob's hull, moved out half a pixel
        assert off.detect(f.image) == []


def test_light_ring_candidates_keep_the_scale_of_the_level_they_were_found_at():
    """A light-ring candidate found on a reduced level (a profile that searches it with the
    full-resolution rules) is in that level's pixels and must say so, as every other candidate
    does; labelled scale 1 it was mapped back to the wrong place."""
    from codec.rctag_detector import _BLOB

    # (small enough for the small-loop bound at both scales: 30 px at 1/2 is 60 px at full)
    img = np.full((120, 120), 60, np.uint8)
    cv2.rectangle(img, (30, 30), (59, 59), 230, -1)  # the quiet zone, light
    cv2.rectangle(img, (35, 35), (54, 54), 20, -1)  # the tag's dark inside
    mask = np.zeros_like(img)
    cv2.rectangle(mask, (30, 30), (59, 59), 255, -1)
    loops, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    det = codec.rctag_detector.RCTagDetector(codec.profiles.RCTagParams())
    for s in (1.0, 0.5):
        got = det._light_ring_quads(img, list(loops), [0], None, 50.0, s, det.p)
        assert len(got) == 1
        blob, quad, scale, kind = got[0]
        assert (scale, kind) == (s, _BLOB)
        assert np.allclose(np.sort(quad[:, 0]), [35, 35, 54, 54], atol=1)


def test_dark_blob_of_a_clean_two_level_ring_is_its_dark_square():
    """Otsu's threshold of two grey levels is the dark level itself: the blob is the pixels at
    or below it (strictly below found none)."""
    from codec.rctag_detector import _dark_blob

    img = np.full((120, 120), 230, np.uint8)
    cv2.rectangle(img, (40, 40), (79, 79), 20, -1)
    loop = np.array([[[30, 30]], [[89, 30]], [[89, 89]], [[30, 89]]], np.int32)
    blob = _dark_blob(img, loop)
    assert blob is not None
    assert cv2.boundingRect(blob) == (40, 40, 40, 40)


def _two_tags_frame():
    """A 96 px tag and a 20 px one, face-on, on one frame; the truth corners of the large."""
    eff = Effects(noise_std=1.0)
    big, big_c = scene(np.random.default_rng(5), "rctag", 1237, width_to_distance(96), 0.0, eff)
    small, _ = _small_tag()
    frame = big.copy()
    frame[:, 480:] = small[:, 480:]  # the small tag's side of its frame (x ~ 590 px)
    assert big_c[:, 0].max() < 470
    return frame, big_c


def test_coarse_first_searches_full_resolution_only_round_coarse_candidates():
    """``coarse_first``: the 1/2 scale first, then full resolution only in boxes round its
    candidates.  The large tag is found there with full-resolution corners; the 20 px tag,
    which the 1/2 scale does not see, is not (the default finds both)."""
    frame, big_c = _two_tags_frame()
    assert sorted(d.tag_id for d in codec.Detector().detect(frame)) == [42, 1237]
    cf = codec.Detector(coarse_first=True)
    dets = cf.detect(frame)
    assert [d.tag_id for d in dets] == [1237]
    assert dets[0].scale == 1.0  # re-found at full resolution inside its box
    assert _corner_err(dets[0], big_c) < 1.0
    # the full-resolution edges exist inside the boxes only
    impl = cf._impl
    seen = {}
    real = impl._roi_edges

    def spy(img, rois):
        seen["rois"], seen["edges"] = list(rois), real(img, rois)
        return seen["edges"]

    impl._roi_edges = spy
    impl.detect(cv2.cvtColor(frame, cv2.COLOR_BGR2GRAY) if frame.ndim == 3 else frame)
    inside = np.zeros(frame.shape[:2], bool)
    for x0, y0, x1, y1 in seen["rois"]:
        inside[y0:y1, x0:x1] = True
    assert seen["rois"] and inside.mean() < 0.2
    assert not seen["edges"][~inside].any()


def _small_tag():
    """A 20 px tag (seed 1) that the 1/2 scale finds no candidate for."""
    rng = np.random.default_rng(1)
    return scene(rng, "rctag", 42, width_to_distance(20), 0.0, Effects(noise_std=1.0))


def test_coarse_first_without_coarse_candidates_runs_no_full_resolution_search():
    img, _ = _small_tag()
    assert [d.tag_id for d in codec.Detector().detect(img)] == [42]
    cf = codec.Detector(coarse_first=True)
    boxes = []
    real = cf._impl._roi_edges
    cf._impl._roi_edges = lambda im, rois: boxes.append(list(rois)) or real(im, rois)
    assert cf.detect(img) == []
    assert boxes == [[]]  # the full-resolution level was searched in no box at all


def test_coarse_first_needs_a_coarse_scale_and_full_resolution():
    with pytest.raises(codec.InputError, match="coarse_first"):
        codec.Detector(coarse_first=True, scales=(1.0,))
    with pytest.raises(codec.InputError, match="coarse_first"):
        codec.Detector(coarse_first=True, scales=(0.5,))
    with pytest.raises(codec.InputError):
        codec.Detector(roi_margin=-1.0)


def test_coarse_first_boxes_are_merged_and_their_crops_padded():
    from codec.profiles import RCTagParams
    from codec.rctag_detector import RCTagDetector, _blur, _close_gaps, _merged_boxes

    boxes = [(10, 10, 50, 50), (40, 40, 90, 80), (200, 200, 220, 230)]
    assert sorted(_merged_boxes(boxes, 320, 240)) == [(10, 10, 90, 80), (200, 200, 220, 230)]
    det = RCTagDetector(RCTagParams(coarse_first=True))
    crop_px = extra_px = 0
    for seed in range(4):
        img = _blur(background_frame(np.random.default_rng(seed)), 0.5)  # gray photo crops
        full = _close_gaps(det._canny(img, dense_retry=False))
        inside = np.zeros(img.shape, bool)
        rois = [(100, 80, 180, 170), (300, 200, 420, 300), (0, 0, 60, 50)]
        for x0, y0, x1, y1 in rois:
            inside[y0:y1, x0:x1] = True
        roi = det._roi_edges(img, rois)
        assert not roi[~inside].any()
        crop_px += int((roi > 0).sum())
        extra_px += int(((roi > 0) & (full == 0)).sum())
    # unpadded, a crop's rim gave ~3 % edge pixels the whole frame does not have
    assert crop_px > 1000 and extra_px < 0.01 * crop_px
    # boxes covering most of the frame: the whole frame is searched instead, as by default
    whole = det._roi_edges(img, [(0, 0, 400, 480), (300, 0, 640, 480)])
    assert np.array_equal(whole, _close_gaps(det._canny(img)))
