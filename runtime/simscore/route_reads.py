"""Does the fast sensor predict what robot-run's cameras read?  Along a placement's route.

    python -m runtime.simscore.route_reads PLACEMENT [--step 0.4] [--waypoints N]
                                           [--sheet-rule new|old] [--json]

Every ``--step`` metres of the route (heading along the leg), each camera of the robot's rig
renders its frame (:class:`runtime.sim.camera_render.CameraRenderer`, robot-run's renderer) and
the real detector reads it.  Beside it the fast sensor gives each marker's read probability p
for that camera (:class:`runtime.simscore.sensor.FastSensor`; zero where the tag's projected
corners leave the image, which the fast sensor never reports).  It reports:

* ``predicted``: the (camera, marker) sightings with p > 0.5, how many the detector read, and
  their expected count Σ p;
* the same for the sheets that the ``clear`` rule of
  :func:`runtime.localization.marker_geometry.tag_centres` moves (corner sheets and ragged walls);
* ``unexpected``: reads where p < 0.1;
* the rendered visible fraction of each predicted sighting the detector missed.

``--sheet-rule old`` renders the sheets as before the rule (``clear=False``), to measure what it
changed.  The cameras render at the pose, without motion (a snapshot is taken at rest).
"""

from __future__ import annotations

import math
import sys

import numpy as np

from plumbing.cli_parser import OneLineParser
from plumbing.errors import InputError

MOVED_M = 0.01  # a sheet the clear rule moves farther than this counts as moved
PREDICTED_P = 0.5
UNEXPECTED_P = 0.1
MAX_POSES = 5000  # bounds the work a small --step on a long route asks for


def route_poses(waypoints, step: float) -> list[tuple[float, float, float]]:
    """Poses every ``step`` m along the route's legs, heading along each leg."""
    out = []
    wps = np.asarray(waypoints, dtype=float).reshape(-1, 2)
    for a, b in zip(wps[:-1], wps[1:], strict=True):
        length = float(np.hypot(*(b - a)))
        if length == 0.0:
            continue
        th = math.atan2(b[1] - a[1], b[0] - a[0])
        for s in np.arange(0.0, length, step):
            p = a + (b - a) * (s / length)
            out.append((float(p[0]), float(p[1]), th))
    return out


class _EveryDrawReads:
    """A generator for :meth:`FastSensor.read_sightings` under which every draw reads and
    corners get no noise: it then returns every sighting the fast sensor *can* report (p > 0,
    the tag inside the image), by the sensor's own rules rather than a copy of them."""

    @staticmethod
    def random(shape) -> np.ndarray:
        return np.zeros(shape)

    @staticmethod
    def normal(loc, scale, shape) -> np.ndarray:
        return np.zeros(shape)


def route_reads(placement, step: float = 0.4, waypoints: int | None = None, clear: bool = True,
                say=None) -> dict:  # fmt: skip
    """The figures of the module doc, as a dict."""
    import codec
    from runtime.compare.json_command import shown_path
    from runtime.localization.marker_geometry import tag_centres
    from runtime.robot_config import default_robot_config
    from runtime.sim.camera_render import CameraRenderer, SceneConfig, scene_from_placement
    from runtime.simscore.sensor import FastSensor

    site, markers = placement.site, list(placement.markers)
    wps = site.waypoints if waypoints is None else site.waypoints[: max(2, int(waypoints))]
    poses = route_poses(wps, step)
    if len(poses) > MAX_POSES:
        raise InputError("<arg>", f"{len(poses)} poses (more than {MAX_POSES})", "step")
    rig = default_robot_config().rig()
    sensor = FastSensor(site, markers, rig)
    size = site.marker_model.tag_size
    old = tag_centres(site.map, markers, tag_size=size, clear=False)
    new = tag_centres(site.map, markers, tag_size=size, clear=True)
    moved = {
        m.id for m, a, b in zip(markers, old, new, strict=True) if np.hypot(*(a - b)) > MOVED_M
    }
    scene = scene_from_placement(placement, SceneConfig(snap_clear=clear))
    cams = list(range(len(rig.mounts)))
    renderers = [CameraRenderer(scene, m.model, seed=7 + i) for i, m in enumerate(rig.mounts)]
    detectors = [codec.Detector("rctag", profile=m.model.profile) for m in rig.mounts]
    groups = {"all": [0, 0, 0.0], "moved": [0, 0, 0.0]}  # sightings, read, Σ p
    unexpected, missed_visible = 0, []
    for n, pose in enumerate(poses):
        if say is not None and n % 20 == 0:
            say(f"pose {n + 1}/{len(poses)}")
        cam_poses = [rig.camera_pose(pose, c) for c in cams]
        p = sensor._per_camera(np.array(cam_poses, dtype=np.float64), cams)
        _, can_report = sensor.read_sightings(_EveryDrawReads(), pose, cams)
        reportable = {(s.tag_id, s.camera) for s in can_report}
        for k, c in zip(*np.nonzero(p > 0.0), strict=True):
            if (markers[k].id, c) not in reportable:  # cut by the image border
                p[k, c] = 0.0
        for c, cp in enumerate(cam_poses):
            frame, info = renderers[c].render(cp[0], cp[1], cp[3], with_info=True)
            read = {d.tag_id for d in detectors[c].detect(frame)}
            visible = {t.tag_id: t.visible_fraction for t in info.tags}
            for k, m in enumerate(markers):
                if p[k, c] > PREDICTED_P:
                    for g in ("all", "moved") if m.id in moved else ("all",):
                        groups[g][0] += 1
                        groups[g][1] += m.id in read
                        groups[g][2] += float(p[k, c])
                    if m.id not in read:
                        missed_visible.append(round(float(visible.get(m.id, 0.0)), 2))
                elif p[k, c] < UNEXPECTED_P and m.id in read:
                    unexpected += 1

    def group(g):
        n, r, e = groups[g]
        return {"sightings": n, "read": r, "expected": round(e, 1)}

    return {
        "placement": shown_path(placement.path) if getattr(placement, "path", None) else None,
        "sheet_rule": "new" if clear else "old",
        "step_m": step,
        "poses": len(poses),
        "cameras": len(cams),
        "sheets_moved_by_rule": sorted(moved),
        "predicted": group("all"),
        "predicted_moved": group("moved"),
        "unexpected_reads": unexpected,
        "missed_visible_fraction": sorted(missed_visible),
        "missed_fully_visible": sum(v >= 0.999 for v in missed_visible),
    }


def format_report(out: dict) -> str:
    a, m = out["predicted"], out["predicted_moved"]
    return "\n".join(
        [
            f"{out['placement']}: {out['poses']} poses x {out['cameras']} cameras, "
            f"sheet rule {out['sheet_rule']}",
            f"  p > {PREDICTED_P}: read {a['read']} of {a['sightings']} (expected {a['expected']})",
            f"  sheets the clear rule moves ({len(out['sheets_moved_by_rule'])}): read "
            f"{m['read']} of {m['sightings']} (expected {m['expected']})",
            f"  read with p < {UNEXPECTED_P}: {out['unexpected_reads']}",
            f"  missed with the tag fully in view: {out['missed_fully_visible']} of "
            f"{len(out['missed_visible_fraction'])}",
        ]
    )


def main(argv: list[str] | None = None) -> int:
    import json

    from placement.placement_file import load_placement

    ap = OneLineParser(
        prog="python -m runtime.simscore.route_reads",
        description="Render robot-run's frames along a placement's route and compare the "
        "detector's reads with the fast sensor's read probabilities.",
        epilog="example: python -m runtime.simscore.route_reads "
        "docs/experiment/two-sites/placements/ecs/cd-ekf.yaml --step 0.4 --json",
    )
    ap.add_argument("placement", help="a placement YAML (or a bundled name, e.g. cd.yaml)")
    ap.add_argument("--step", type=float, default=0.4, help="m between poses (default 0.4)")
    ap.add_argument("--waypoints", type=int, default=None, help="the first N route points only")
    ap.add_argument("--sheet-rule", choices=("new", "old"), default="new")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    try:
        if not (math.isfinite(args.step) and 0.05 <= args.step <= 10.0):
            raise InputError("<arg>", f"--step must be 0.05..10 m, got {args.step}", "step")
        pl = load_placement(args.placement)
        out = route_reads(
            pl, args.step, args.waypoints, clear=args.sheet_rule == "new",
            say=lambda s: print(s, file=sys.stderr),
        )  # fmt: skip
    except InputError as err:
        print(str(err), file=sys.stderr)
        return 2
    print(json.dumps(out, indent=1) if args.json else format_report(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
