"""Hostile site/placement/map files: each is a one-line InputError, fast, in bounded memory.

Each case here crashed, hung or misread before the loaders were hardened (RecursionError on deep
nesting, 14 GB for a billion-laughs placement, cv2.error on a forged image header, a 400 MB
decode of a PNG bomb, ``id: true`` read as tag 1, NaN passing range checks).
"""

from __future__ import annotations

import os
import struct
import zlib
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import codec
from codec.image_input import ImageHeaderError, image_header
from placement.occupancy import OccupancyMap
from placement.placement_file import load_placement
from placement.site import load_site
from plumbing.errors import InputError
from plumbing.yaml_input import check_yaml_structure, read_yaml

# A nine-fold alias chain: 9**9 (387 million) strings once expanded, 600 bytes on disk.
BOMB = 'a0: &a0 ["x","x","x","x","x","x","x","x","x"]\n' + "".join(
    f"a{i}: &a{i} [" + ",".join([f"*a{i - 1}"] * 9) + "]\n" for i in range(1, 9)
)
SETTINGS = settings(
    max_examples=60,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
    derandomize=True,
    database=None,  # reproducible: the same examples every run, no saved failures replayed
)


@pytest.fixture()
def room(tmp_path: Path) -> Path:
    free = np.zeros((30, 60), dtype=bool)
    free[3:27, 3:57] = True
    OccupancyMap.from_free_mask(free, 0.1).save(tmp_path / "room_map.yaml")
    (tmp_path / "site.yaml").write_text("map: room_map.yaml\nroute: [[1.0, 1.5], [5.0, 1.5]]\n")
    return tmp_path


def _one_line_error(fn, path, *words: str) -> str:
    with pytest.raises(InputError) as info:
        fn(path)
    msg = str(info.value)
    assert "\n" not in msg and "Traceback" not in msg
    assert msg.startswith(str(info.value.source))
    for w in words:
        assert w in msg, msg
    return msg


# --- YAML structure ------------------------------------------------------------------------


@pytest.mark.parametrize(
    "text, words",
    [
        ("", ["expected a YAML mapping"]),
        ("- 1\n- 2\n", ["expected a YAML mapping"]),
        ("\x00", ["malformed YAML"]),
        ("a: " + "[" * 200 + "]" * 200 + "\n", ["nests deeper"]),
        ("a: " + "[" * 50_000 + "]" * 50_000 + "\n", ["site.yaml: "]),  # libyaml has a limit too
        (BOMB + "map: room_map.yaml\nroute: *a8\n", ["expand to more than"]),
        ("x: &r [1, *r]\n", ["refers to itself"]),
        ("route: [[" + "9" * 5000 + ", 1]]\n", ["malformed YAML"]),
        ("map: 2001-02-30\n", ["malformed YAML"]),  # datetime raises ValueError
        ("!!python/object/apply:os.system ['echo pwned']\n", ["malformed YAML"]),
        ("? [1, 2]\n: 3\n", ["malformed YAML"]),  # unhashable key
    ],
    ids=[
        "empty",
        "list",
        "nul",
        "deep",
        "deeper",
        "bomb",
        "cycle",
        "bigint",
        "baddate",
        "tag",
        "key",
    ],
)
def test_hostile_yaml_is_one_line(room, text, words):
    p = room / "site.yaml"
    p.write_text(text, encoding="utf-8")
    _one_line_error(load_site, p, *words)


def test_non_utf8_and_oversize_and_non_files(room):
    p = room / "s.yaml"
    p.write_bytes(b"name: \xff\xfe\n")
    _one_line_error(load_site, p, "not UTF-8")
    p.write_bytes(b"# " + b"x" * 1_100_000 + b"\n")
    _one_line_error(load_site, p, "larger than")
    _one_line_error(load_site, room, "is a directory")
    os.symlink("/dev/zero", room / "zero.yaml")
    _one_line_error(load_site, room / "zero.yaml", "not a regular file")
    os.symlink(room / "loop.yaml", room / "loop.yaml")
    _one_line_error(load_site, room / "loop.yaml", "cannot be opened")
    _one_line_error(load_site, room / "missing.yaml", "not found")


def test_bomb_in_free_form_provenance_is_refused(room):
    # ProvenanceSpec keeps unknown keys and a free ``params`` dict: before the node bound,
    # model_dump() copied the expanded graph (minutes, 14 GB).
    body = "".join("  " + line + "\n" for line in BOMB.splitlines())
    p = room / "p.yaml"
    p.write_text("site: site.yaml\nprovenance:\n" + body + "  params: {x: *a8}\n")
    _one_line_error(load_placement, p, "expand to more than")


def test_structure_check_counts_expanded_nodes_not_text():
    check_yaml_structure("a: &a [1, 2, 3]\nb: [*a, *a]\n", max_nodes=16)
    with pytest.raises(ValueError):
        check_yaml_structure("a: &a [1, 2, 3]\nb: [*a, *a]\n", max_nodes=15)
    check_yaml_structure("a: [[[1]]]\n", max_depth=4)
    with pytest.raises(ValueError):
        check_yaml_structure("a: [[[1]]]\n", max_depth=3)


@SETTINGS
@given(data=st.binary(max_size=400))
def test_random_bytes_never_crash(tmp_path, data):
    p = tmp_path / "fuzz.yaml"
    p.write_bytes(data)
    try:
        read_yaml(p, "site")
    except InputError as err:
        assert "\n" not in str(err)


_scalars = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(min_value=-(10**30), max_value=10**30),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=8),
)
_values = st.recursive(
    _scalars,
    lambda kids: (
        st.lists(kids, max_size=4) | st.dictionaries(st.text(max_size=6), kids, max_size=4)
    ),
    max_leaves=12,
)


@SETTINGS
@given(
    doc=st.fixed_dictionaries(
        {},
        optional={
            "name": _values,
            "map": st.one_of(st.just("room_map.yaml"), _values),
            "start": _values,
            "route": st.one_of(st.lists(st.lists(_scalars, max_size=3), max_size=3), _values),
            "marker_model": st.one_of(
                st.dictionaries(st.sampled_from(["alpha_deg", "r", "R", "tag_size"]), _scalars),
                _values,
            ),
        },
    )
)
def test_site_with_wrong_types_is_input_error_or_valid(room, doc):
    p = room / "fuzz_site.yaml"
    p.write_text(yaml.safe_dump(doc), encoding="utf-8")
    try:
        site = load_site(p)
    except InputError as err:
        assert "\n" not in str(err) and str(err).startswith(str(p))
        return
    assert np.isfinite(site.waypoints).all() and np.isfinite(site.start).all()


@SETTINGS
@given(
    marker=st.fixed_dictionaries(
        {"id": _scalars, "x": _scalars, "y": _scalars, "theta": _scalars},
    )
)
def test_placement_markers_with_wrong_types(room, marker):
    p = room / "fuzz_p.yaml"
    p.write_text(yaml.safe_dump({"site": "site.yaml", "markers": [marker]}), encoding="utf-8")
    try:
        pl = load_placement(p)
    except InputError as err:
        assert "\n" not in str(err)
        return
    m = pl.markers[0]
    assert type(m.id) is int and np.isfinite([m.x, m.y, m.theta]).all()


@pytest.mark.parametrize(
    "marker, words",
    [
        ({"id": True, "x": 2.05, "y": 0.35, "theta": 1.57}, ["markers.0.id", "integer"]),
        ({"id": 3.0, "x": 2.05, "y": 0.35, "theta": 1.57}, ["markers.0.id", "integer"]),
        ({"id": None, "x": float("nan"), "y": 0.35, "theta": 1.57}, ["markers.0.id"]),
        ({"id": 0, "x": float("nan"), "y": 0.35, "theta": 1.57}, ["markers.0.x", "finite"]),
        ({"id": 0, "x": 1e300, "y": 0.35, "theta": 1.57}, ["markers.0.x"]),
        ({"id": 0, "x": 2.05, "y": 0.35, "theta": 90.0}, ["markers.0.theta", "radians"]),
    ],
)
def test_bad_marker_fields_name_the_field(room, marker, words):
    p = room / "p.yaml"
    p.write_text(yaml.safe_dump({"site": "site.yaml", "markers": [marker]}))
    _one_line_error(load_placement, p, *words)


def test_valid_tag_id_still_loads(room):
    tag = int(codec.valid_ids()[0])
    p = room / "p.yaml"
    p.write_text(
        yaml.safe_dump(
            {"site": "site.yaml", "markers": [{"id": tag, "x": 2.05, "y": 0.35, "theta": 1.57}]}
        )
    )
    assert load_placement(p).markers[0].id == tag


@pytest.mark.parametrize(
    "text, words",
    [
        ("map: room_map.yaml\nroute: [[.nan, 1.5]]\n", ["route.0.0", "finite"]),
        ("map: room_map.yaml\nroute: [[1.0, 1.5]]\nstart: [1, 1.5, .inf]\n", ["start.2"]),
        ("map: room_map.yaml\nroute: [[1.0, 1.5]]\nmarker_model: {r: .nan}\n", ["r", "finite"]),
        ("map: room_map.yaml\nroute: [[1.0e+300, 1.5]]\n", ["route", "1e+06"]),
        ("map: ''\nroute: [[1.0, 1.5]]\n", ["map"]),
        ('map: room_map.yaml\nroute: [[1.0, 1.5]]\n"a\\nb": 1\n', ["a\\nb", "unknown field"]),
    ],
)
def test_site_fields(room, text, words):
    p = room / "site.yaml"
    p.write_text(text)
    _one_line_error(load_site, p, *words)


def test_placement_names_with_control_characters(room):
    _one_line_error(load_placement, "a\x00b", "not a placement file name")
    _one_line_error(load_placement, "", "not a placement file name")
    _one_line_error(load_placement, "no\nsuch", "placement not found")


# --- map images ----------------------------------------------------------------------------


def _png(w: int, h: int, idat: bytes) -> bytes:
    def chunk(kind: bytes, body: bytes) -> bytes:
        crc = zlib.crc32(kind + body) & 0xFFFFFFFF
        return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", crc)

    ihdr = struct.pack(">IIBBBBB", w, h, 8, 0, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", idat) + chunk(b"IEND", b"")


def _map_with(tmp: Path, image_name: str, data: bytes | None, extra: str = "") -> Path:
    if data is not None:
        (tmp / image_name).write_bytes(data)
    p = tmp / "m.yaml"
    p.write_text(f"image: {image_name}\nresolution: 0.1\norigin: [0, 0, 0]\n{extra}")
    return p


# "b.png" is a real bomb: 7000 x 7000 zeros, 49 MB decoded (over MAX_MAP_CELLS), 48 kB on disk.
@pytest.mark.parametrize(
    "name, data, words",
    [
        ("h.png", _png(100_000, 100_000, zlib.compress(b"\0" * 1000)), ["100000 x 100000"]),
        ("b.png", _png(7000, 7000, zlib.compress(b"\0" * 7001 * 7000, 1)), ["7000 x 7000"]),
        ("z.png", _png(0, 0, b""), ["not a readable image"]),  # Pillow refuses a 0 x 0 header
        ("t.png", _png(10, 10, b"")[:30], ["not a readable image"]),
        ("h.pgm", b"P5\n100000 100000\n255\n" + b"\0" * 64, ["100000 x 100000"]),
        ("a.pgm", b"P2\n# comment\n100000 100000\n255\n0 0\n", ["100000 x 100000"]),
        ("t.pgm", b"P5\n100 100\n255\n" + b"\0" * 50, ["truncated image"]),
        ("e.pgm", b"", ["not a readable image"]),
        ("g.pgm", b"GIF89a" + b"\0" * 30, ["not a readable image"]),
    ],
)
def test_forged_and_truncated_images(tmp_path, name, data, words):
    _one_line_error(OccupancyMap.load, _map_with(tmp_path, name, data), "image", *words)


def test_bomb_is_refused_before_decoding(tmp_path, monkeypatch):
    # The header check must come first: with cv2.imdecode poisoned, the bomb still fails cleanly.
    import placement.occupancy as occ

    def boom(*a, **k):
        raise AssertionError("decoded a bomb")

    monkeypatch.setattr(occ.cv2, "imdecode", boom)
    png = _png(20_000, 20_000, zlib.compress(b"\0" * 20_001 * 100, 1))
    _one_line_error(OccupancyMap.load, _map_with(tmp_path, "b.png", png), "20000 x 20000")


def test_image_header_sizes():
    import cv2

    img = np.zeros((7, 13), np.uint8)
    for ext in (".png", ".pgm", ".bmp", ".jpg"):
        ok, buf = cv2.imencode(ext, img)
        assert ok
        head = image_header(buf.tobytes())
        assert (head.width, head.height) == (13, 7), ext
    with pytest.raises(ImageHeaderError):
        image_header(b"P5\n")
    with pytest.raises(ImageHeaderError):
        image_header(b"\xff\xd8\xff\xe0\x00")


@pytest.mark.parametrize(
    "extra, field",
    [
        ("negate: 0.5\n", "negate"),
        ("free_thresh: true\n", "free_thresh"),
        ("occupied_thresh: .nan\n", "occupied_thresh"),
        ("mode: [1]\n", "mode"),
    ],
)
def test_map_yaml_fields(tmp_path, extra, field):
    p = _map_with(tmp_path, "ok.pgm", b"P5\n4 4\n255\n" + b"\xfe" * 16, extra)
    _one_line_error(OccupancyMap.load, p, f"{field}:")


@pytest.mark.parametrize(
    "head, field",
    [
        ("image: ok.pgm\nresolution: .nan\norigin: [0, 0, 0]\n", "resolution"),
        ("image: ok.pgm\nresolution: 1.0e-300\norigin: [0, 0, 0]\n", "resolution"),
        ("image: ok.pgm\nresolution: true\norigin: [0, 0, 0]\n", "resolution"),
        ("image: ok.pgm\nresolution: 0.1\norigin: [true, 0, 0]\n", "origin"),
        ("image: ok.pgm\nresolution: 0.1\norigin: [1.0e+300, 0, 0]\n", "origin"),
        ('image: "a\\0b"\nresolution: 0.1\norigin: [0, 0, 0]\n', "image"),
        ("image: .\nresolution: 0.1\norigin: [0, 0, 0]\n", "image"),
        ("image: /dev/zero\nresolution: 0.1\norigin: [0, 0, 0]\n", "image"),
    ],
)
def test_map_header_fields(tmp_path, head, field):
    (tmp_path / "ok.pgm").write_bytes(b"P5\n4 4\n255\n" + b"\xfe" * 16)
    p = tmp_path / "m.yaml"
    p.write_text(head)
    _one_line_error(OccupancyMap.load, p, f"{field}:")


def test_16_bit_and_colour_images_still_load(tmp_path):
    import cv2

    grey16 = np.full((5, 6), 65535, np.uint16)
    grey16[0, 0] = 0
    ok, buf = cv2.imencode(".png", grey16)
    m = OccupancyMap.load(_map_with(tmp_path, "w.png", buf.tobytes()))
    assert m.shape == (5, 6) and m.free.sum() == 29 and m.occupied[4, 0]  # row 0 = bottom
    colour = np.full((3, 4, 3), 254, np.uint8)
    ok, buf = cv2.imencode(".png", colour)
    assert OccupancyMap.load(_map_with(tmp_path, "c.png", buf.tobytes())).free.all()


def test_saves_are_atomic(tmp_path, monkeypatch):
    # A failure while writing leaves neither a half file nor a temp file behind.
    free = np.ones((4, 4), bool)
    occ = OccupancyMap.from_free_mask(free, 0.1)

    def fail(self, *a, **k):
        raise OSError("disk full")

    monkeypatch.setattr(Path, "write_bytes", fail)
    with pytest.raises(OSError):
        occ.save(tmp_path / "m.yaml")
    assert list(tmp_path.iterdir()) == []


def test_referenced_files_that_are_not_files(room):
    (room / "site.yaml").write_text("map: .\nroute: [[1.0, 1.5]]\n")
    _one_line_error(load_site, room / "site.yaml", "site.yaml: map: map file is a directory")
    os.symlink("/dev/null", room / "null.yaml")
    (room / "site.yaml").write_text("map: null.yaml\nroute: [[1.0, 1.5]]\n")
    _one_line_error(load_site, room / "site.yaml", "map: map file is not a regular file")
    (room / "p.yaml").write_text("site: nosuch.yaml\n")
    _one_line_error(load_placement, room / "p.yaml", "p.yaml: site: site file not found")


@SETTINGS
@given(
    doc=st.fixed_dictionaries(
        {
            "image": st.one_of(st.just("ok.pgm"), _values),
            "resolution": st.one_of(st.just(0.1), _scalars),
            "origin": st.one_of(st.just([0.0, 0.0, 0.0]), st.lists(_scalars, max_size=4), _values),
        },
        optional={
            "negate": _scalars,
            "occupied_thresh": _scalars,
            "free_thresh": _scalars,
            "mode": st.one_of(st.sampled_from(["trinary", "scale", "raw"]), _values),
        },
    )
)
def test_map_yaml_with_wrong_types_is_input_error_or_valid(tmp_path, doc):
    (tmp_path / "ok.pgm").write_bytes(b"P5\n4 3\n255\n" + bytes(range(0, 240, 20)))
    p = tmp_path / "fuzz_map.yaml"
    p.write_text(yaml.safe_dump(doc), encoding="utf-8")
    try:
        m = OccupancyMap.load(p)
    except InputError as err:
        assert "\n" not in str(err) and str(err).startswith(str(p))
        return
    assert m.shape == (3, 4) and 1e-4 <= m.resolution < 100 and np.isfinite(m.origin).all()
