"""``robot-place site``: a site from a real map and a route CSV that the placement commands
accept, the auto route, and every kind of bad input as one line, exit 2, no site written."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from placement.bundled_maps import bundled_map, bundled_route
from placement.cli import main
from placement.occupancy import OccupancyMap
from placement.site import load_site
from placement.site_builder import (
    AUTO_MARGIN_M,
    ROBOT_RADIUS_M,
    Route,
    check_route,
    clearance_at,
    clearance_map,
    config_space,
    distance_to_walls,
    read_route_csv,
)
from plumbing.errors import InputError

ACES_ROUTE = bundled_route("aces-u").read_text()  # 17 route points, 54.9 m


def run_cli(argv, capsys) -> tuple[int, str, str]:
    rc = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return rc, out, err


def test_aces_site_is_accepted_by_the_placement_commands(tmp_path, capsys):
    csv = tmp_path / "route.csv"
    csv.write_text(ACES_ROUTE)
    site_yaml = tmp_path / "aces-u.yaml"
    rc, out, err = run_cli(["site", bundled_map("aces"), "--route", csv, "-o", site_yaml], capsys)
    assert rc == 0, err
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "aces-u.yaml",
        "aces-u_map.pgm",
        "aces-u_map.yaml",
        "route.csv",
    ]
    site = load_site(site_yaml)
    assert site.name == "aces-u"
    np.testing.assert_allclose(site.waypoints, read_route_csv(csv).xy)
    assert site.start[:2] == (11.0, 31.1) and site.start[2] == pytest.approx(0.0)
    # the map copy is the same grid
    np.testing.assert_array_equal(site.map.state, OccupancyMap.load(bundled_map("aces")).state)
    rc, out, err = run_cli(["candidates", site_yaml, "--sample", "0.05"], capsys)
    assert rc == 0, err
    placement = tmp_path / "gh.yaml"
    argv = ["optimize", site_yaml, "-a", "gh", "-k", "6", "--sample", "0.05", "--scorer", "ekf"]
    rc, out, err = run_cli([*argv, "-o", placement, "-q"], capsys)
    assert rc == 0, err
    rc, out, err = run_cli(["score", placement, "--scorer", "ekf", "--json"], capsys)
    assert rc == 0, err
    import json

    ekf = json.loads(out)["scores"]["ekf"]
    assert 0.0 < ekf < 1.0  # six markers along 55 m: well below dead reckoning's metres
    rc, out, err = run_cli(["render", placement, "-o", tmp_path / "gh.png", "--dpi", "30"], capsys)
    assert rc == 0, err


def test_auto_route_on_a_real_map_is_drivable(tmp_path, capsys):
    site_yaml = tmp_path / "intel.yaml"
    argv = ["site", bundled_map("intel"), "--route", "auto", "--waypoints", "6", "--json"]
    rc, out, err = run_cli([*argv, "-o", site_yaml], capsys)
    assert rc == 0, err
    site = load_site(site_yaml)
    legs = np.hypot(*np.diff(site.waypoints, axis=0).T)
    assert len(site.waypoints) >= 6 and legs.max() <= 4.0 + 1e-9 and legs.min() > 0
    rows = tuple(f"wp {i}" for i in range(len(site.waypoints)))
    check_route(site.map, Route(site.waypoints, rows), "again")  # raises if not drivable
    # and it keeps off the walls: every leg has the margin beyond the radius (intel's
    # corridors leave room for it; the first version's legs came within 0.145 m)
    legs_clear = []
    for a, b in zip(site.waypoints[:-1], site.waypoints[1:]):
        t = np.linspace(0.0, 1.0, 200)[:, None]
        p = a + (b - a) * t
        legs_clear.append(distance_to_walls(site.map, p[:, 0], p[:, 1], 1.0).min())
    assert min(legs_clear) >= ROBOT_RADIUS_M + AUTO_MARGIN_M


def test_clearance_is_to_the_walls_squares_not_their_centres():
    # a wall in column 0 of 0.05 m cells; column 4's centre is 0.20 m from the wall cell's
    # centre but 0.175 m from its square, which is what the robot's disk collides with
    free = np.ones((20, 20), bool)
    free[:, 0] = False
    occ = OccupancyMap.from_free_mask(free, 0.05)
    clear = clearance_map(occ)
    assert clear[10, 0] == 0.0
    assert 0.175 - 0.05 * 0.21 <= clear[10, 4] <= 0.175  # a lower bound, < 0.21 cell short
    assert not config_space(occ, 0.18)[10, 4]  # by the centres it would be in (0.20 m)
    assert config_space(occ, 0.18)[10, 5]


def test_a_point_is_checked_where_it_is_not_at_its_cells_centre():
    # one wall cell, its square x, y in 0.50..0.55; cell (13, 13)'s centre (0.675, 0.675) is
    # 0.177 m from the square's corner, but the cell's own corner toward it only 0.142 m
    free = np.ones((30, 30), bool)
    free[10, 10] = False
    occ = OccupancyMap.from_free_mask(free, 0.05)
    clear = clearance_map(occ)
    far = (1.2, 1.2)
    centre = Route(np.array([[0.675, 0.675], far]), ("row 1", "row 2"))
    check_route(occ, centre, "r.csv", radius_m=0.17)  # the centre keeps the radius
    corner = Route(np.array([[0.6501, 0.6501], far]), ("row 1", "row 2"))
    assert clearance_at(occ, clear, 0.6501, 0.6501)[0] < 0.17 < clear[13, 13]
    with pytest.raises(InputError, match="row 1: waypoint .* closer than the robot's radius"):
        check_route(occ, corner, "r.csv", radius_m=0.17)
    # the other way round: (0.40, 0.70) is 0.18 m from the square, though its cell's centre
    # (0.425, 0.675) is only 0.146 m: the point is checked, not its cell
    away = Route(np.array([[0.40, 0.70], [0.40, 1.20]]), ("row 1", "row 2"))
    check_route(occ, away, "r.csv", radius_m=0.17)
    # and a leg that grazes the wall square between two good waypoints is refused
    leg = Route(np.array([[0.40, 0.70], [0.80, 0.70]]), ("row 1", "row 2"))
    with pytest.raises(InputError, match="row 2: the straight leg"):
        check_route(occ, leg, "r.csv", radius_m=0.17)


# --- bad input ------------------------------------------------------------------------------
def corridor_map(tmp_path: Path) -> Path:
    """Two parallel corridors 1 m wide (y 1..2 and y 4..5, x 0.5..9.5) not connected, a pillar
    in the first at x 5; 0.05 m cells, 10 x 6 m."""
    free = np.zeros((120, 200), bool)
    free[20:40, 10:190] = True
    free[80:100, 10:190] = True
    free[20:40, 98:102] = False  # a pillar across the first corridor's middle... leaves no gap
    free[20:26, 98:102] = True  # ...except a gap at y 1.0..1.3: too narrow for the robot
    path = tmp_path / "map.yaml"
    OccupancyMap.from_free_mask(free, 0.05).save(path)
    return path


def site_error(tmp_path, capsys, route_text, map_path=None, extra=()):
    map_path = map_path or corridor_map(tmp_path)
    csv = tmp_path / "route.csv"
    if route_text is not None:
        csv.write_text(route_text) if isinstance(route_text, str) else csv.write_bytes(route_text)
    out_dir = tmp_path / "out"
    out_dir.mkdir(exist_ok=True)
    rc, out, err = run_cli(
        ["site", map_path, "--route", csv, "-o", out_dir / "s.yaml", *extra], capsys
    )
    assert rc == 2, (out, err)
    assert err.count("\n") == 1 and "Traceback" not in err, err
    assert list(out_dir.iterdir()) == [], "a failed command wrote a file"
    return err.strip()


@pytest.mark.parametrize(
    "row, problem",
    [
        ("abc,1.5", "x is not a number: 'abc'"),
        ("2.0,", "y is not a number: ''"),
        ("1_0,1.5", "x is not a number: '1_0'"),  # Python's float() would read 10
        ("nan,1.5", "x is not finite"),
        ("2.0,inf", "y is not finite"),
        ("1e999,1.5", "x is not finite"),
        ("2.0,1.5,7", "expected 2 columns"),
        ("-40,1.5", "is off the map"),
        ("2.0,600", "is off the map"),
        ("-1e308,1.5", "x = -1e+308 is beyond +-1e+06 m"),
    ],
)
def test_route_values(tmp_path, capsys, row, problem):
    err = site_error(tmp_path, capsys, f"x,y\n1.0,1.5\n{row}\n3.0,1.5\n")
    assert err.startswith(f"{tmp_path / 'route.csv'}: row 3: "), err
    assert problem in err


def test_waypoint_in_a_wall(tmp_path, capsys):
    err = site_error(tmp_path, capsys, "1.0,1.5\n3.0,3.0\n")  # between the corridors
    assert err == f"{tmp_path / 'route.csv'}: row 2: waypoint (3, 3) is not in free space"


def test_waypoint_against_a_wall(tmp_path, capsys):
    err = site_error(tmp_path, capsys, "1.0,1.5\n3.0,1.05\n")  # 5 cm from the wall
    assert "row 2: waypoint (3, 1.05) is closer than the robot's radius" in err


def test_unreachable_leg_to_the_other_corridor(tmp_path, capsys):
    err = site_error(tmp_path, capsys, "1.0,1.5\n1.0,4.5\n")
    assert err.startswith(f"{tmp_path / 'route.csv'}: row 2: waypoint (1, 4.5) is unreachable")


def test_unreachable_leg_through_a_gap_too_narrow(tmp_path, capsys):
    # the pillar leaves a 0.3 m gap: free, but the 0.34 m wide robot cannot pass
    err = site_error(tmp_path, capsys, "3.0,1.5\n6.0,1.5\n")
    assert "row 2: waypoint (6, 1.5) is unreachable from (3, 1.5)" in err


def test_straight_leg_through_a_wall_and_too_long(tmp_path, capsys):
    # an L: a corridor along x (y 0.5..1.5, x 0.5..8.5) and one up from its end (x 7.5..8.5)
    free = np.zeros((180, 180), bool)
    free[10:30, 10:170] = True
    free[10:170, 150:170] = True
    m = tmp_path / "l.yaml"
    OccupancyMap.from_free_mask(free, 0.05).save(m)
    err = site_error(tmp_path, capsys, "1.0,1.0\n4.5,1.0\n8.0,4.0\n", map_path=m)  # a shortcut
    assert "row 3: the straight leg row 2 -> row 3 passes within the robot's radius" in err
    err = site_error(tmp_path, capsys, "x,y\n0.8,1.0\n8.0,1.0\n", map_path=m)
    assert err.endswith("row 3: the leg row 2 -> row 3 is 7.20 m long; legs over 5 m fail "
                        "the procedure's 4 m rule: add waypoints or use --split-legs")  # fmt: skip
    site_yaml = tmp_path / "split.yaml"
    rc, out, err = run_cli(
        ["site", m, "--route", tmp_path / "route.csv", "--split-legs", "-o", site_yaml], capsys
    )
    assert rc == 0, err
    np.testing.assert_allclose(load_site(site_yaml).waypoints[:, 0], [0.8, 4.4, 8.0])  # 2 x 3.6 m


def test_route_file_problems(tmp_path, capsys):
    csv = tmp_path / "route.csv"
    assert "route CSV file not found" in site_error(tmp_path, capsys, None)
    assert "a route needs at least 2 waypoints, found 0" in site_error(tmp_path, capsys, "")
    assert "found 1" in site_error(tmp_path, capsys, "x,y\n1.0,1.5\n")
    assert f"{csv}: route CSV is not UTF-8 text" in site_error(tmp_path, capsys, b"\xff\xfe1,2\n")
    assert "NUL bytes" in site_error(tmp_path, capsys, b"1.0,1.5\x00\n2.0,1.5\n")
    big = "1.0,1.5\n" * 200_000
    assert "larger than" in site_error(tmp_path, capsys, big)


def test_unreadable_and_empty_maps(tmp_path, capsys):
    ok_route = "1.0,1.5\n2.0,1.5\n"
    missing = tmp_path / "nope.yaml"
    assert f"{missing}: map file not found" in site_error(tmp_path, capsys, ok_route, missing)
    bad_yaml = tmp_path / "bad.yaml"
    bad_yaml.write_text("image: [unclosed\n")
    assert f"{bad_yaml}: malformed YAML" in site_error(tmp_path, capsys, ok_route, bad_yaml)
    empty_yaml = tmp_path / "empty.yaml"
    empty_yaml.write_text("")
    assert f"{empty_yaml}: " in site_error(tmp_path, capsys, ok_route, empty_yaml)
    # an image that is not one
    m = corridor_map(tmp_path)
    (tmp_path / "map.pgm").write_bytes(b"P5 garbage")
    err = site_error(tmp_path, capsys, ok_route, m)
    assert "map image map.pgm: not a readable image" in err
    assert err.count("not a readable image") == 1  # said once, not twice
    # the image is missing
    (tmp_path / "map.pgm").unlink()
    assert "map image file not found" in site_error(tmp_path, capsys, ok_route, m)
    # a map with no free cell at all (all unknown)
    blank = tmp_path / "blank.yaml"
    OccupancyMap(np.full((40, 40), 2, np.uint8), 0.05, (0.0, 0.0)).save(blank)
    err = site_error(tmp_path, capsys, ok_route, blank)
    assert f"{blank}: the map has no free space" in err
    if os.geteuid() != 0:  # root reads anything
        locked = tmp_path / "locked.yaml"
        locked.write_text("image: map.pgm\n")
        locked.chmod(0)
        assert "cannot be read" in site_error(tmp_path, capsys, ok_route, locked)


def test_bad_arguments(tmp_path, capsys):
    route = "1.0,1.5\n2.0,1.5\n"
    err = site_error(tmp_path, capsys, route, extra=["--robot-radius", "nan"])
    assert err.startswith("<arg>: --robot-radius:")
    err = site_error(tmp_path, capsys, route, extra=["--waypoints", "0"])
    assert err.startswith("<arg>: --waypoints:")


def test_output_never_replaces_an_input(tmp_path, capsys):
    m = corridor_map(tmp_path)
    csv = tmp_path / "route.csv"
    csv.write_text("1.0,1.5\n2.0,1.5\n")
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    for out in (m, csv, tmp_path / "map.yaml"):
        rc, _, err = run_cli(["site", m, "--route", csv, "-o", out], capsys)
        assert rc == 2 and "-o: would overwrite the input file" in err, err
    # "map.yaml" as the site's stem "map" would write map_map.yaml: fine; but a map called
    # s_map.yaml is what -o s.yaml writes beside it
    s_map = tmp_path / "s_map.yaml"
    s_map.write_text(m.read_text())
    rc, _, err = run_cli(["site", s_map, "--route", csv, "-o", tmp_path / "s.yaml"], capsys)
    assert rc == 2 and f"would overwrite the input file {s_map}" in err, err
    for name, data in before.items():
        assert (tmp_path / name).read_bytes() == data
