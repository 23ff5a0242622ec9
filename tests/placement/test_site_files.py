"""Site and placement files: every bad input is one InputError naming file, field and problem."""

from pathlib import Path

import numpy as np
import pytest
import yaml

import codec
from placement.occupancy import OccupancyMap
from placement.placement_file import load_placement
from placement.site import load_site
from plumbing.errors import InputError

RES = 0.1


@pytest.fixture()
def site_dir(tmp_path: Path) -> Path:
    """A 6 m x 3 m room with 0.3 m walls; route along its middle."""
    free = np.zeros((30, 60), dtype=bool)
    free[3:27, 3:57] = True
    OccupancyMap.from_free_mask(free, RES).save(tmp_path / "room_map.yaml")
    _write(
        tmp_path / "site.yaml",
        {"name": "room", "map": "room_map.yaml", "route": [[1.0, 1.5], [5.0, 1.5]]},
    )
    return tmp_path


def _write(path: Path, data) -> Path:
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return path


def _ids(n):
    return [int(i) for i in codec.valid_ids()[:n]]


def _placement(site_dir: Path, markers) -> Path:
    return _write(site_dir / "p.yaml", {"site": "site.yaml", "markers": markers})


def _err(fn, *args) -> str:
    with pytest.raises(InputError) as info:
        fn(*args)
    msg = str(info.value)
    assert "\n" not in msg
    return msg


def test_good_files_load(site_dir):
    a, b = _ids(2)
    # On the south wall's inner edge (cell row 3 -> y 0.35), facing north into the room.
    p = _placement(
        site_dir,
        [
            {"id": a, "x": 2.05, "y": 0.35, "theta": 1.5708},
            {"id": b, "x": 0.35, "y": 1.55, "theta": 0.0},
        ],
    )
    pl = load_placement(p)
    assert [m.id for m in pl.markers] == [a, b]
    assert pl.site.name == "room" and len(pl.site.waypoints) == 2


def test_marker_off_the_map(site_dir):
    p = _placement(site_dir, [{"id": _ids(1)[0], "x": 9.0, "y": 1.0, "theta": 0.0}])
    msg = _err(load_placement, p)
    assert msg.startswith(f"{p}: markers.0: ") and "off the map" in msg


def test_marker_not_on_a_wall(site_dir):
    p = _placement(site_dir, [{"id": _ids(1)[0], "x": 3.0, "y": 1.5, "theta": 0.0}])
    msg = _err(load_placement, p)
    assert msg.startswith(f"{p}: markers.0: ") and "not on a wall" in msg


def test_marker_inside_the_wall_is_not_on_a_wall(site_dir):
    p = _placement(site_dir, [{"id": _ids(1)[0], "x": 0.15, "y": 1.5, "theta": 0.0}])
    assert "not on a wall" in _err(load_placement, p)


def test_marker_facing_the_wall(site_dir):
    p = _placement(site_dir, [{"id": _ids(1)[0], "x": 2.05, "y": 0.35, "theta": -1.5708}])
    msg = _err(load_placement, p)
    assert msg.startswith(f"{p}: markers.0.theta: ") and "faces into the wall" in msg


def test_duplicate_tag_id(site_dir):
    a = _ids(1)[0]
    p = _placement(
        site_dir,
        [
            {"id": a, "x": 2.05, "y": 0.35, "theta": 1.5708},
            {"id": a, "x": 0.35, "y": 1.55, "theta": 0.0},
        ],
    )
    msg = _err(load_placement, p)
    assert msg.startswith(f"{p}: markers.1.id: ") and f"duplicate tag ID {a}" in msg


def test_bad_rctag_code(site_dir):
    bad = int(codec.bad_ids()[0])
    p = _placement(site_dir, [{"id": bad, "x": 2.05, "y": 0.35, "theta": 1.5708}])
    assert _err(load_placement, p).startswith(f"{p}: markers.0.id: ")


def test_marker_field_type(site_dir):
    p = _placement(site_dir, [{"id": _ids(1)[0], "x": "left", "y": 0.35, "theta": 1.5}])
    assert _err(load_placement, p).startswith(f"{p}: markers.0.x: ")


def test_waypoint_inside_an_obstacle(site_dir):
    s = _write(
        site_dir / "site.yaml",
        {"map": "room_map.yaml", "route": [[1.0, 1.5], [0.1, 1.5], [5.0, 1.5]]},
    )
    msg = _err(load_site, s)
    assert msg.startswith(f"{s}: route.1: ") and "not in free space" in msg


@pytest.mark.parametrize("alpha", [0, -10, 180.5, 400])
def test_alpha_outside_0_pi(site_dir, alpha):
    s = _write(
        site_dir / "site.yaml",
        {"map": "room_map.yaml", "route": [[1.0, 1.5]], "marker_model": {"alpha_deg": alpha}},
    )
    assert _err(load_site, s).startswith(f"{s}: marker_model.alpha_deg: ")


def test_alpha_pi_is_allowed(site_dir):
    s = _write(
        site_dir / "site.yaml",
        {"map": "room_map.yaml", "route": [[1.0, 1.5]], "marker_model": {"alpha_deg": 180}},
    )
    assert load_site(s).marker_model.alpha == pytest.approx(np.pi)


def test_missing_map_image(site_dir):
    (site_dir / "room_map.pgm").unlink()
    msg = _err(load_site, site_dir / "site.yaml")
    assert msg.startswith(f"{site_dir / 'room_map.yaml'}: image: ") and "not found" in msg


def test_missing_map_file(site_dir):
    s = _write(site_dir / "site.yaml", {"map": "nowhere.yaml", "route": [[1.0, 1.5]]})
    assert _err(load_site, s).startswith(f"{s}: map: ")


def test_missing_site_of_a_placement(site_dir):
    p = _write(site_dir / "p.yaml", {"site": "gone.yaml", "markers": []})
    assert _err(load_placement, p).startswith(f"{p}: site: ")


@pytest.mark.parametrize("text", ["site: [unclosed\n", "a: b: c\n", "\t- x\n"])
def test_malformed_yaml(site_dir, text):
    p = site_dir / "p.yaml"
    p.write_text(text)
    msg = _err(load_placement, p)
    assert msg.startswith(f"{p}: ") and "malformed YAML" in msg


def test_not_a_mapping_and_unknown_field(site_dir):
    p = site_dir / "p.yaml"
    p.write_text("- 1\n- 2\n")
    assert "mapping" in _err(load_placement, p)
    p = _write(p, {"site": "site.yaml", "markers": [], "colour": "red"})
    msg = _err(load_placement, p)
    assert msg == f"{p}: colour: unknown field"


def test_bundled_name_not_found_lists_the_bundled_ones(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    msg = _err(load_placement, "nosuch.yaml")
    assert msg.startswith("nosuch.yaml: placement not found")
