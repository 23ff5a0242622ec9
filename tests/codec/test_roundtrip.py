"""Every valid ID round-trips render -> perspective warp -> detect, on real pixels."""

import cv2
import numpy as np

import codec
from codec.rctag_detector import RCTagDetector
from codec.synth import tiled_sheet, warp_sheet


def _homography(w: int, h: int, k: int, rng: np.random.Generator) -> tuple[np.ndarray, tuple]:
    """Keystone + a quarter-turn rotation k (so all 4 orientations are exercised)."""
    src = np.float32([[0, 0], [w, 0], [w, h], [0, h]])
    j = rng.uniform(0.0, 0.08, size=(4, 2)) * [w, h]
    dst = np.float32([[0, 0], [w, 0], [w, h], [0, h]]) + np.float32(
        j * [[1, 1], [-1, 1], [-1, -1], [1, -1]]
    )
    dst = np.roll(dst, k, axis=0) + 30
    return cv2.getPerspectiveTransform(src, dst), (w + 60, h + 60)


def test_every_valid_id_round_trips_through_pixels():
    ids = [int(i) for i in codec.valid_ids()]
    det = codec.Detector()
    rng = np.random.default_rng(3)
    per = 120
    missing, wrong, worst = [], [], 0.0
    for n, s in enumerate(range(0, len(ids), per)):
        chunk = ids[s : s + per]
        sheet, truth = tiled_sheet(chunk, tag_px=50, cols=12)
        k = n % 4
        h, w = sheet.shape
        H, size = _homography(w, h, k, rng)
        img, tr = warp_sheet(sheet, truth, H, size)
        found = {d.tag_id: d for d in det.detect(img)}
        wrong += sorted(set(found) - set(chunk))
        for i in chunk:
            if i not in found:
                missing.append(i)
                continue
            # corners come back in the tag's own order whatever the sheet's rotation
            worst = max(worst, float(np.abs(found[i].corners - tr[i]).max()))
            assert found[i].corrected_bytes == 0
    assert not missing, f"{len(missing)} IDs not detected, e.g. {missing[:10]}"
    assert not wrong, f"IDs detected that were not there: {wrong[:10]}"
    assert worst < 1.5


def test_every_valid_id_decodes_in_all_rotations_and_with_one_byte_error():
    dec = RCTagDetector(codec.DEFAULTS)
    rng = np.random.default_rng(0)
    for tag_id in codec.valid_ids():
        g = codec.encode(int(tag_id))
        k = int(tag_id) % 4
        assert dec._decode(np.rot90(g, -k)) == (int(tag_id), k, 0)
    # one corrupted byte (up to 8 bits inside one RS symbol) is corrected
    for tag_id in rng.choice(codec.valid_ids(), 300, replace=False):
        g = codec.encode(int(tag_id)).reshape(-1).copy()
        sym = int(rng.integers(0, 4))  # drawn symbols: bits 0-3 (byte 0), then 8-bit bytes
        lo, hi = (0, 4) if sym == 0 else (4 + 8 * (sym - 1), 4 + 8 * sym)
        flip = rng.choice(np.arange(lo, hi), size=int(rng.integers(1, hi - lo + 1)), replace=False)
        g[flip] ^= 1
        res = dec._decode(g.reshape(6, 6))
        assert res is not None and res[0] == int(tag_id) and res[2] == 1


def test_bad_codes_are_never_decoded():
    dec = RCTagDetector(codec.DEFAULTS)
    for tag_id in codec.bad_ids():
        g = codec.encode(int(tag_id))
        for k in range(4):
            res = dec._decode(np.rot90(g, k))
            assert res is None or res[0] != int(tag_id)
