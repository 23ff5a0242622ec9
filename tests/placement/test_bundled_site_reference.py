"""A placement outside the package names a bundled site as ``bundled:NAME``, so the file keeps
working wherever the repository or the installed package lives."""

from pathlib import Path

import pytest
import yaml

from placement.placement_file import (
    BUNDLED_DIR,
    BUNDLED_SITES_DIR,
    bundled_site_name,
    load_placement,
    site_reference,
)
from plumbing.errors import InputError


def test_a_copy_of_a_bundled_placement_saved_elsewhere_names_its_site_by_name(tmp_path):
    p = load_placement("cd.yaml")
    (tmp_path / "deep").mkdir()
    out = p.save(tmp_path / "deep" / "cd.yaml")
    data = yaml.safe_load(out.read_text())
    assert data["site"] == "bundled:ecs"
    # it loads after the folder moves: nothing in it points at a path
    moved = tmp_path / "elsewhere" / "x.yaml"
    moved.parent.mkdir()
    out.rename(moved)
    q = load_placement(moved)
    assert q.site.path.resolve() == (BUNDLED_SITES_DIR / "ecs" / "site.yaml").resolve()
    assert [m.id for m in q.markers] == [m.id for m in p.markers]


def test_bundled_placements_keep_their_relative_path():
    site = BUNDLED_SITES_DIR / "ecs" / "site.yaml"
    assert site_reference(site, BUNDLED_DIR / "cd.yaml") == "../sites/ecs/site.yaml"
    for f in BUNDLED_DIR.glob("*.yaml"):
        assert yaml.safe_load(f.read_text())["site"] == "../sites/ecs/site.yaml"


def test_a_site_that_is_not_bundled_stays_a_relative_path(tmp_path):
    site = tmp_path / "sites" / "mine" / "site.yaml"
    assert bundled_site_name(site) is None
    assert site_reference(site, tmp_path / "p" / "a.yaml") == str(Path("../sites/mine/site.yaml"))


@pytest.mark.parametrize("name", ["nope", "../ecs", "", "ecs/../ecs", "ecs\nx"])
def test_an_unknown_bundled_site_is_one_line_naming_the_file_and_field(tmp_path, name):
    f = tmp_path / "p.yaml"
    f.write_text(yaml.safe_dump({"site": "bundled:" + name, "markers": []}))
    with pytest.raises(InputError) as e:
        load_placement(f)
    msg = str(e.value)
    assert "\n" not in msg and str(f) in msg and "site" in msg and "bundled: ecs" in msg


def test_every_committed_experiment_placement_loads():
    root = Path(__file__).resolve().parents[2] / "docs" / "experiment"
    files = sorted(root.rglob("placements/**/*.yaml"))
    assert len(files) >= 17  # 3 of the ECS study, 7 per site of the two-site experiment
    for f in files:
        p = load_placement(f)
        assert p.site.path.resolve().is_relative_to(Path(__file__).resolve().parents[2])
