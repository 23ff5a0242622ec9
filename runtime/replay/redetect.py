"""``--redetect``: detect the tags again from the recorded images with other detector settings.

Each recorded frame (JPEG) is decoded and run through :class:`codec.Detector` with the given
family / profile / parameters; the frames are assigned to the observation they were taken for
(the first ``observe`` event at or after the frame's time — the executor grabs, detects, then
publishes the event), and that observation's IDs and delivering cameras are replaced.  A frame
that fails to decode counts as a camera that did not deliver.  Needs a recording made with
frames (``robot-run`` without ``--no-frames``).
"""

from __future__ import annotations

import bisect
import time

import cv2
import numpy as np

from plumbing.errors import InputError
from runtime.localization.sighting import Sighting
from runtime.messages import CameraFrame
from runtime.replay.inputs import Observe, ReplayInputs

MAX_PIXELS = 4096 * 4096  # a recorded frame claiming more is not decoded (untrusted input)


def jpeg_size(data: bytes) -> tuple[int, int] | None:
    """(width, height) from a JPEG's SOF header without decoding it; None if not found."""
    i, n = 2, len(data)
    if data[:2] != b"\xff\xd8":
        return None
    while i + 9 < n:
        if data[i] != 0xFF:
            i += 1
            continue
        marker = data[i + 1]
        if marker in (0xD8, 0x01) or 0xD0 <= marker <= 0xD7 or marker == 0xFF:
            i += 1 if marker == 0xFF else 2
            continue
        seg = int.from_bytes(data[i + 2 : i + 4], "big")
        if 0xC0 <= marker <= 0xCF and marker not in (0xC4, 0xC8, 0xCC):
            h = int.from_bytes(data[i + 5 : i + 7], "big")
            w = int.from_bytes(data[i + 7 : i + 9], "big")
            return w, h
        i += 2 + seg
    return None


def redetect(
    inputs: ReplayInputs, family: str | None, profile: str | None, params: dict
) -> tuple[dict, dict]:
    from codec import Detector

    src = str(inputs.path)
    frames = [m for m in inputs.recording.messages if isinstance(m, CameraFrame)]
    if not frames:
        raise InputError(src, "the recording has no camera images to detect from", "--redetect")
    robot = inputs.robot
    fam = family or robot.detector.family
    try:
        dets = [
            Detector(
                fam,
                profile if profile is not None else robot.detector_profile(i),
                robot.detector.strict,
                **{**robot.detector.params, **params},
            )
            for i in range(len(robot.cameras))
        ]
    except InputError:
        raise
    except (TypeError, ValueError, KeyError) as err:
        raise InputError("<arg>", f"bad detector settings: {err}", "--redetect") from None
    obs = [s for s in inputs.steps if isinstance(s, Observe)]
    times = [o.t for o in obs]
    found: dict[int, dict[int, set]] = {}
    t0 = time.perf_counter()
    n_tags = 0
    for f in frames:
        k = bisect.bisect_left(times, f.t - 1e-9)
        if k >= len(obs) or not 0 <= f.camera < len(dets):
            continue
        size = jpeg_size(f.jpeg)
        if size is None or size[0] * size[1] > MAX_PIXELS:
            continue  # not a JPEG we can bound: the camera did not deliver
        img = cv2.imdecode(np.frombuffer(f.jpeg, np.uint8), cv2.IMREAD_GRAYSCALE)
        if img is None:
            continue
        reads = [
            Sighting(int(d.tag_id), int(f.camera), tuple(float(v) for v in np.ravel(d.corners)))
            for d in dets[f.camera].detect(img)
        ]
        n_tags += len(reads)
        found.setdefault(k, {})[f.camera] = reads
    out = {}
    for k in range(len(obs)):
        cams = found.get(k, {})
        sightings = tuple(s for c in sorted(cams) for s in cams[c])
        ids = tuple(sorted({s.tag_id for s in sightings}))
        out[k] = (ids, tuple(sorted(cams)), sightings)
    note = (
        f"family {fam}, profile {profile or 'per camera'}, params {params or {}}; "
        f"{len(frames)} frames, {n_tags} tag reads in {time.perf_counter() - t0:.2f} s"
    )
    return out, {"family": fam, "profile": profile, "params": params, "note": note}
