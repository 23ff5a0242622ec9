
import numpy as np
import pytest

from placement.bundled_maps import bundled_map
from placement.occupancy import FREE, OCCUPIED, UNKNOWN, OccupancyMap
from plumbing.errors import InputError


@pytest.mark.parametrize("name", ["intel", "aces", "csail", "depot", "warehouse"])
def test_bundled_maps_load_with_three_states(name):
    occ = OccupancyMap.load(bundled_map(name))
    counts = {s: int((occ.state == s).sum()) for s in (FREE, OCCUPIED, UNKNOWN)}
    assert counts[FREE] > 1000 and counts[OCCUPIED] > 100
    assert sum(counts.values()) == occ.state.size


def test_row_zero_is_the_bottom_of_the_image(tmp_path):
    img = np.full((4, 3), 254, np.uint8)
    img[0, 0] = 0  # top-left pixel of the image is occupied
    import cv2

    cv2.imwrite(str(tmp_path / "m.pgm"), img)
    (tmp_path / "m.yaml").write_text(
        "image: m.pgm\nresolution: 0.5\norigin: [1.0, 2.0, 0.0]\nnegate: 0\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.196\n"
    )
    occ = OccupancyMap.load(tmp_path / "m.yaml")
    assert occ.state[3, 0] == OCCUPIED and occ.state[0, 0] == FREE
    # The top-left cell's centre in world coordinates: x = 1 + 0.25, y = 2 + 3.5 * 0.5
    assert occ.world_to_cell(1.25, 3.75) == (3, 0)
    assert occ.cell_to_world(3, 0) == pytest.approx((1.25, 3.75))
    assert not occ.is_free_xy(1.25, 3.75) and occ.is_free_xy(1.75, 3.75)


def test_save_load_round_trip(tmp_path):
    rng = np.random.default_rng(0)
    free = rng.random((20, 30)) > 0.3
    occ = OccupancyMap.from_free_mask(free, 0.1, (-1.0, 0.5))
    occ.save(tmp_path / "r.yaml")
    back = OccupancyMap.load(tmp_path / "r.yaml")
    np.testing.assert_array_equal(back.state, occ.state)
    assert back.origin == occ.origin and back.resolution == occ.resolution


@pytest.mark.parametrize(
    "body, field",
    [
        ("image: m.pgm\nresolution: -1\norigin: [0, 0, 0]\n", "resolution"),
        ("image: m.pgm\nresolution: 0.1\norigin: [0, 0]\n", "origin"),
        ("image: nope.pgm\nresolution: 0.1\norigin: [0, 0, 0]\n", "image"),
        ("resolution: 0.1\norigin: [0, 0, 0]\n", "image"),
        ("image: m.pgm\nresolution: 0.1\norigin: [0, 0, 0]\nmode: weird\n", "mode"),
    ],
)
def test_bad_map_yaml_names_file_and_field(tmp_path, body, field):
    import cv2

    cv2.imwrite(str(tmp_path / "m.pgm"), np.full((4, 4), 254, np.uint8))
    (tmp_path / "bad.yaml").write_text(body)
    with pytest.raises(InputError) as err:
        OccupancyMap.load(tmp_path / "bad.yaml")
    assert "bad.yaml" in str(err.value) and field in str(err.value)


def test_garbage_image_and_malformed_yaml_are_input_errors(tmp_path):
    (tmp_path / "m.pgm").write_bytes(b"not an image at all")
    (tmp_path / "g.yaml").write_text("image: m.pgm\nresolution: 0.1\norigin: [0, 0, 0]\n")
    with pytest.raises(InputError, match="not a readable image"):
        OccupancyMap.load(tmp_path / "g.yaml")
    (tmp_path / "x.yaml").write_text("image: [unclosed\n")
    with pytest.raises(InputError, match="malformed YAML"):
        OccupancyMap.load(tmp_path / "x.yaml")


# the licence each bundled map is redistributed under (placement/data/maps/README.md)
MAP_LICENCES = {
    "intel": "CC-BY 1.0",
    "aces": "CC-BY 1.0",
    "csail": "CC-BY 1.0",
    "depot": "Apache-2.0",
    "warehouse": "Apache-2.0",
}


def test_every_bundled_map_has_its_source_and_licence_beside_it():
    from placement.bundled_maps import MAPS_DIR, NAMES

    assert set(NAMES) == set(MAP_LICENCES)
    readme = (MAPS_DIR / "README.md").read_text()
    rows = {line.split("|")[1].strip(): line for line in readme.splitlines() if ".pgm |" in line}
    for name, licence in MAP_LICENCES.items():
        row = rows[f"{name}.pgm"]
        # the CC-BY rows after the first say "same as above": the first names the licence
        assert licence in row or ("same as above" in row and licence in readme), name
    # Apache-2.0 (section 4a) asks for the licence's text to go with the files
    apache = (MAPS_DIR / "LICENSE-Apache-2.0.txt").read_text()
    assert "Apache License" in apache and "END OF TERMS AND CONDITIONS" in apache
    assert "LICENSE-Apache-2.0.txt" in readme
