"""Rendered camera frames, decoded with the real RCTag detector; SimCamera; robot-sim render."""

from __future__ import annotations

import json
import math

import cv2
import numpy as np
import pytest

import codec
from placement.occupancy import OccupancyMap
from placement.placement_file import Marker, Placement, load_placement
from placement.site import MarkerModel, Site
from runtime.camera_models import LC310, MLC3000, MODELS, thesis_rig
from runtime.localization.marker_geometry import tag_centres
from runtime.sim.camera_render import CameraRenderer, SceneConfig, build_scene, scene_from_placement

RES = 0.05
WALL = 0.5  # m of wall around the free corridor
LENGTH, WIDTH = 12.0, 3.0
IDS = [int(i) for i in codec.valid_ids()[10:40:3]]  # ten valid codes


def _corridor_free(pillar: bool = False) -> np.ndarray:
    rows = int(round((WIDTH + 2 * WALL) / RES))
    cols = int(round((LENGTH + 2 * WALL) / RES))
    free = np.zeros((rows, cols), bool)
    w = int(round(WALL / RES))
    free[w : rows - w, w : cols - w] = True
    if pillar:  # a 0.3 m square pillar centred at (5.75, 1.4)
        r0 = int(round((1.4 - 0.15) / RES))
        c0 = int(round((5.75 - 0.15) / RES))
        free[r0 : r0 + 6, c0 : c0 + 6] = False
    return free


def _markers() -> list[Marker]:
    """Markers on both walls, on the free cell next to the wall, facing the corridor."""
    y_lo = WALL + RES / 2  # first free row centre above the lower wall
    y_hi = WALL + WIDTH - RES / 2
    ms = []
    for k, tid in enumerate(IDS):
        x = WALL + 1.5 + 1.1 * k
        if k % 2 == 0:
            ms.append(Marker(tid, x, y_lo, math.pi / 2))
        else:
            ms.append(Marker(tid, x, y_hi, -math.pi / 2))
    return ms


@pytest.fixture(scope="module")
def corridor():
    occ = OccupancyMap.from_free_mask(_corridor_free(), RES)
    return occ, _markers()


@pytest.fixture(scope="module")
def clean_scene(corridor):
    occ, ms = corridor
    return build_scene(occ, ms, cfg=SceneConfig(clutter=False))


@pytest.fixture(scope="module")
def detectors():
    return {n: codec.Detector("rctag", profile=n) for n in MODELS}


def _poses():
    y = WALL + WIDTH / 2
    return [
        (WALL + 0.8 + 1.6 * k, y + dy, th) for k in range(6) for dy, th in ((-0.5, 0.0), (0.5, 0.6))
    ]


def test_rig_is_the_thesis_rig():
    rig = thesis_rig()
    assert [round(math.degrees(m.yaw)) for m in rig] == [0, 72, 144, 216, 288]
    assert [m.model.name for m in rig] == ["MLC3000", "LC310", "MLC3000", "LC310", "MLC3000"]
    for m in (MLC3000, LC310):
        assert m.hfov_deg <= 60.0  # §5.2: "limited to 60° or less"
        assert (m.width, m.height) == (640, 480)
        assert m.K[0, 0] == pytest.approx((m.width / 2) / math.tan(m.hfov / 2))
        assert m.vfov < m.hfov
    # A camera's pose: robot pose + mount yaw, lens out from the centre, at the model height.
    x, y, z, yaw = rig.camera_pose((1.0, 2.0, 0.5), 1)
    assert yaw == pytest.approx(0.5 + math.radians(72))
    assert math.hypot(x - 1.0, y - 2.0) == pytest.approx(rig[1].offset)
    assert z == LC310.mount_height


def test_frames_decode_to_exactly_the_tags_in_view(clean_scene, detectors):
    """Every tag in view at a detectable size is found; nothing else is (clutter off)."""
    rig = thesis_rig()
    rens = [CameraRenderer(clean_scene, m.model, seed=m.index) for m in rig]
    expected = found = 0
    false_ids = []
    for pose in _poses():
        for m in rig:
            x, y, z, yaw = rig.camera_pose(pose, m.index)
            frame, info = rens[m.index].render(x, y, yaw, mount_yaw=m.yaw, with_info=True)
            assert frame.shape == (480, 640, 3) and frame.dtype == np.uint8
            got = {d.tag_id for d in detectors[m.model.name].detect(frame)}
            seen = {t.tag_id for t in info.tags if t.visible_fraction > 0}
            false_ids += sorted(got - seen)
            for t in info.tags:
                easy = (
                    t.in_frame
                    and t.visible_fraction == 1.0
                    and 1.0 <= t.distance <= 3.0
                    and math.degrees(t.view_angle) <= 45.0
                    and t.width_px >= 25.0
                )
                if easy:
                    expected += 1
                    found += t.tag_id in got
    print(f"in view at a detectable size: {expected}, detected: {found}")
    assert expected >= 8  # the poses really do show tags
    assert found / expected >= 0.9, (found, expected)
    assert false_ids == []


def test_wall_hides_a_tag_behind_it(corridor, detectors):
    occ, ms = corridor
    pillar = OccupancyMap.from_free_mask(_corridor_free(pillar=True), RES)
    tag = Marker(IDS[0], 6.5, WALL + RES / 2, math.pi / 2)  # lower wall, beyond the pillar
    # camera in the corridor looking at the tag past the pillar's position
    cam = (5.0, 2.3)
    yaw = math.atan2(tag.y - cam[1], tag.x - cam[0])
    open_scene = build_scene(occ, [tag], cfg=SceneConfig(clutter=False))
    blocked_scene = build_scene(pillar, [tag], cfg=SceneConfig(clutter=False))
    det = detectors["MLC3000"]
    f_open, i_open = CameraRenderer(open_scene, MLC3000, seed=1).render(*cam, yaw, with_info=True)
    f_blk, i_blk = CameraRenderer(blocked_scene, MLC3000, seed=1).render(*cam, yaw, with_info=True)
    assert i_open.tags[0].visible_fraction == 1.0
    assert IDS[0] in {d.tag_id for d in det.detect(f_open)}
    assert i_blk.tags[0].visible_fraction < 1.0
    assert IDS[0] not in {d.tag_id for d in det.detect(f_blk)}


def test_clutter_false_positive_rate_is_measured_and_low(corridor, detectors, record_property):
    """Posters, notice boards and boxes (fig. 3.17's trap), no markers: count false reads."""
    occ, _ = corridor
    cfg = SceneConfig(clutter=True, p_poster=0.35, p_board=0.25, p_boxes=0.25, p_door=0.05)
    scene = build_scene(occ, [], cfg=cfg)
    rig = thesis_rig()
    rens = [CameraRenderer(scene, m.model, seed=10 + m.index) for m in rig]
    frames = fps = 0
    clutter_px = 0.0
    y = WALL + WIDTH / 2
    for k in range(8):
        pose = (WALL + 0.6 + 1.4 * k, y, 0.3 * (k % 3 - 1))
        for m in rig:
            x, yy, _, yaw = rig.camera_pose(pose, m.index)
            frame = rens[m.index].render(x, yy, yaw, mount_yaw=m.yaw)
            fps += len(detectors[m.model.name].detect(frame))
            frames += 1
            tint = rens[m.index]._tint  # 0 posters, 4 boxes, 7 notice boards
            clutter_px += float(np.isin(tint, (0, 4, 7)).mean())
    rate = fps / frames
    record_property("clutter_false_positives_per_frame", rate)
    print(f"clutter: {fps} false positives in {frames} frames ({rate:.3f}/frame)")
    assert clutter_px / frames > 0.05  # the clutter really is in view
    assert rate <= 0.05


def test_same_seed_same_frame_and_noise_differs_by_seed(clean_scene):
    pose = (3.0, WALL + WIDTH / 2, 0.2)
    a = CameraRenderer(clean_scene, MLC3000, seed=5).render(*pose)
    b = CameraRenderer(clean_scene, MLC3000, seed=5).render(*pose)
    c = CameraRenderer(clean_scene, MLC3000, seed=6).render(*pose)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)
    # the noise is noise: frames of two seeds differ by a few grey levels, not by content
    diff = np.abs(a.astype(int) - c.astype(int)).mean()
    assert 0.5 < diff < 10.0


def test_motion_blur_and_lighting_change_the_frame(corridor):
    occ, ms = corridor
    scene = build_scene(occ, ms, cfg=SceneConfig(clutter=False))
    ren = CameraRenderer(scene, MLC3000, seed=2, jpeg=False)
    pose = (3.0, WALL + WIDTH / 2, 0.0)
    still, i0 = ren.render(*pose, with_info=True)
    moving, i1 = ren.render(*pose, velocity=(0.0, 1.0), with_info=True)
    assert i0.blur_px == 0.0 and i1.blur_px > 5.0
    # blur removes horizontal detail: smaller horizontal gradients
    g0 = np.abs(np.diff(still[..., 1].astype(float), axis=1)).mean()
    g1 = np.abs(np.diff(moving[..., 1].astype(float), axis=1)).mean()
    assert g1 < 0.8 * g0
    # lighting differs along the corridor but is a property of the place (same site -> same)
    s2 = build_scene(occ, ms, cfg=SceneConfig(clutter=False))
    assert np.array_equal(scene.light, s2.light)
    assert scene.light.std() > 0.05


def _save_site(tmp_path, markers):
    occ = OccupancyMap.from_free_mask(_corridor_free(), RES)
    site = Site(
        "corridor",
        occ,
        np.array([[1.0, WALL + WIDTH / 2], [LENGTH, WALL + WIDTH / 2]]),
        (1.0, WALL + WIDTH / 2, 0.0),
        MarkerModel(),
    )
    site_path = site.save(tmp_path / "site.yaml")
    from placement.site import load_site

    site = load_site(site_path)
    pl = Placement(site, markers, {"algorithm": "manual"})
    return pl.save(tmp_path / "placement.yaml")


def test_sim_camera_reads_like_a_webcam_and_unplugs(tmp_path):
    from runtime.sim.camera_device import SimCamera
    from runtime.sim.robot import SimRobot

    pl = load_placement(_save_site(tmp_path, _markers()))
    with SimRobot(pl.site, pl, seed=3) as robot:
        rig = thesis_rig()
        cam = SimCamera(robot, rig, 0, seed=3, unplug_at=0.2, replug_at=0.5)
        cam2 = SimCamera(robot, rig, 0, seed=3)
        assert cam.scene is cam2.scene  # one scene per robot, shared by its cameras
        assert cam.isOpened()
        ok, frame = cam.read()
        assert ok and frame.shape == (480, 640, 3) and frame.dtype == np.uint8
        ok2, frame2 = cam2.read()
        assert np.array_equal(frame, frame2)  # same seed, same pose, same time
        robot.step(0.3)
        assert not cam.isOpened()
        assert cam.read() == (False, None)
        raising = SimCamera(robot, rig, 1, unplug_at=0.0, raise_on_unplug=True)
        with pytest.raises(OSError):
            raising.read()
        robot.step(0.3)
        assert cam.isOpened()
        ok, _ = cam.read()
        assert ok
        cam.release()
        assert cam.read() == (False, None)
        # the (sim, index, rig) argument order works too, and so does a bare World
        swapped = SimCamera(robot, 3, rig)
        assert swapped.index == 3 and swapped.mount.model.name == "LC310"
        ok, _ = SimCamera(robot.world, rig, 0, seed=3).read()
        assert ok
        # port-style fault settings and a flaky link
        c3 = SimCamera(robot, rig, 2, faults={"disconnect_at_s": 0.0, "reconnect_after_s": 10.0})
        assert (c3.unplug_at, c3.replug_at) == (0.0, 10.0) and not c3.isOpened()
        flaky = SimCamera(robot, rig, 4, seed=1, drop_prob=0.5, jpeg=False)
        oks = [flaky.read()[0] for _ in range(16)]
        assert 2 <= sum(oks) <= 14 and flaky.dropped == 16 - sum(oks)


def test_render_cli_writes_a_frame_and_rejects_bad_input(tmp_path, capsys):
    from runtime.cli.sim import main

    pl = _save_site(tmp_path, _markers())
    out = tmp_path / "frame.png"
    y = WALL + WIDTH / 2
    rc = main(["render", "--placement", str(pl), "--pose", "2.0", str(y), "0", "-o", str(out)])
    assert rc == 0
    img = cv2.imread(str(out))
    assert img.shape == (480, 640, 3)
    capsys.readouterr()
    bad = [
        ["--pose", "2.0", str(y), "x"],  # not a number
        ["--pose", "0.1", "0.1", "0"],  # inside the wall
        ["--pose", "2.0", str(y), "0", "--camera", "5"],
    ]
    for extra in bad:
        out2 = tmp_path / "bad.png"
        rc = main(["render", "--placement", str(pl), *extra, "-o", str(out2)])
        assert rc == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and err
        assert not out2.exists()
    with pytest.raises(SystemExit) as e:
        main(["render", "--placement", str(pl), "--pose", "1", "2", "-o", str(tmp_path / "b.png")])
    assert e.value.code == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1


def test_scene_from_placement_uses_the_site_marker_model(tmp_path):
    pl = load_placement(_save_site(tmp_path, _markers()[:2]))
    scene = scene_from_placement(pl, SceneConfig(clutter=False))
    assert scene.tag_size == pytest.approx(0.155)
    assert scene.tag_height == pytest.approx(0.30)
    # the sheet is stuck on the wall face behind the marker pose
    for tg, m in zip(scene.tags, pl.markers):
        assert tg.tag_id == m.id
        assert abs(tg.center[1] - m.y) <= RES
        wall_y = WALL if m.theta > 0 else WALL + WIDTH
        assert abs(tg.center[1] - wall_y) < 0.01


def test_bench_command_reports_render_figures(capsys):
    from runtime.cli.sim import main

    assert main(["bench", "--frames", "5", "--no-physics", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    r = out["render"]
    for key in (
        "render_ms_median",
        "render_cpu_ms_median",
        "jpeg_roundtrip_ms_median",
        "detector_ms_median",
        "render_over_jpeg_ratio",
        "goal_ms",
    ):
        assert r[key] > 0
    assert out["physics"] is None


def test_window_glare_darkens_the_rest_of_the_frame(corridor):
    """Fig. 5.1c: a window in view saturates, and auto-exposure darkens everything else."""
    from runtime.sim.lighting import LightingConfig

    occ, _ = corridor
    sunny = LightingConfig(dark_fraction=0.0, window_fraction=1.0, window_range=(1.4, 1.5))
    with_win = SceneConfig(clutter=False, doors=False, p_window=1.0, lighting=sunny)
    no_win = SceneConfig(clutter=False, doors=False, windows=False, lighting=sunny)
    pose = (6.0, WALL + 0.6, math.pi / 2)  # facing the upper wall across the corridor
    f_win, i_win = CameraRenderer(build_scene(occ, [], cfg=with_win), MLC3000, seed=1).render(
        *pose, with_info=True
    )
    f_no, i_no = CameraRenderer(build_scene(occ, [], cfg=no_win), MLC3000, seed=1).render(
        *pose, with_info=True
    )
    assert (f_win[..., 1] >= 250).mean() > 0.05  # the window is blown out
    assert i_win.exposure < 0.8 * i_no.exposure
    floor_rows = slice(400, 480)  # the floor, far from the window, is darker with it in view
    assert f_win[floor_rows].mean() < 0.85 * f_no[floor_rows].mean()


def test_a_sheet_on_a_ragged_wall_lies_on_its_front_most_face_and_is_read(detectors):
    """A SLAM wall steps by a cell under the sheet: the sheet goes onto the face that stands
    out, so the wall it is taped to hides none of it (``snap_rays``); searched from its centre
    alone, it sank into the recess and the step hid part of it (what robot-run saw on ACES)."""
    free = _corridor_free()
    w = int(round(WALL / RES))
    x_tag = 6.0
    # the lower wall stands one cell further out right of the sheet's centre
    c_step = int(round(x_tag / RES)) + 1
    free[w, c_step : c_step + 10] = False
    occ = OccupancyMap.from_free_mask(free, RES)
    # the candidate's pose: on the recessed wall's first free cell, 2 cells off the step
    tag = Marker(IDS[1], x_tag, WALL + 1.5 * RES, math.pi / 2)
    cam = (x_tag, WALL + 1.6)  # straight in front of it
    yaw = -math.pi / 2
    seen = {}
    for rays in (1, 5):
        scene = build_scene(occ, [tag], cfg=SceneConfig(clutter=False, snap_rays=rays))
        frame, info = CameraRenderer(scene, MLC3000, seed=2).render(*cam, yaw, with_info=True)
        (vt,) = info.tags
        read = IDS[1] in {d.tag_id for d in detectors["MLC3000"].detect(frame)}
        seen[rays] = (vt.visible_fraction, read)
        sheet_y = scene.tags[0].center[1]
        # the filter's geometric models put the sheet where the renderer draws it
        ((fx, fy),) = tag_centres(occ, [tag], tag_size=scene.tag_size, rays=rays)
        assert (fx, fy) == pytest.approx(tuple(scene.tags[0].center[:2]))
        if rays == 5:  # on the step's face, the front-most one
            assert sheet_y == pytest.approx(WALL + RES, abs=0.006)
        else:  # on the recessed face behind the centre
            assert sheet_y == pytest.approx(WALL, abs=0.006)
    assert seen[5] == (1.0, True)
    assert seen[1][0] < 0.9


def test_a_sheet_turned_into_a_corner_comes_out_of_the_walls_and_is_read(detectors):
    """A sheet turned 45° in a concave corner spans it like a chord, its edges on the two
    walls and its centre in front of the corner cell (``snap_clear``).  Searched backwards
    only, its edges sank into the walls beside it, which hid most of the tag from a camera
    straight in front (what robot-run saw on ECS's corner markers)."""
    occ = OccupancyMap.from_free_mask(_corridor_free(), RES)
    corner = WALL + RES / 2  # the corridor's lower-left free cell
    tag = Marker(IDS[2], corner, corner, math.pi / 4)
    d = 1.3 / math.sqrt(2.0)
    cam, yaw = (corner + d, corner + d), -3 * math.pi / 4  # on the diagonal, facing the corner
    seen = {}
    for clear in (False, True):
        scene = build_scene(occ, [tag], cfg=SceneConfig(clutter=False, snap_clear=clear))
        frame, info = CameraRenderer(scene, MLC3000, seed=2).render(*cam, yaw, with_info=True)
        (vt,) = info.tags
        read = IDS[2] in {d.tag_id for d in detectors["MLC3000"].detect(frame)}
        seen[clear] = (vt.visible_fraction, read)
        ((fx, fy),) = tag_centres(occ, [tag], tag_size=scene.tag_size, clear=clear)
        assert (fx, fy) == pytest.approx(tuple(scene.tags[0].center[:2]))
        ahead = (fx - corner + fy - corner) / math.sqrt(2.0)  # along the normal
        if clear:  # the chord: edges on the walls at x = WALL and y = WALL
            half = scene.tag_size / 2.0
            # the chord's centre is half a tag from the corner along the diagonal, the
            # cell's pose RES / sqrt(2): about 4 cm ahead (+2 mm in front of the faces)
            assert ahead == pytest.approx(half - RES / math.sqrt(2.0) + 0.002, abs=0.004)
            for s in (-1.0, 1.0):  # both edges in free space, within a cm of their wall
                ex, ey = fx - s * half / math.sqrt(2.0), fy + s * half / math.sqrt(2.0)
                assert occ.is_free_xy(ex, ey) and min(ex, ey) - WALL < 0.01
        else:
            assert ahead < 0.0
    assert seen[True] == (1.0, True)
    assert seen[False][0] < 0.9, seen
