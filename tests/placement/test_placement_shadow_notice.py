"""A local file that shadows a bundled placement of the same name gets a one-line notice."""

from __future__ import annotations

import shutil

from placement import placement_file
from placement.placement_file import BUNDLED_DIR, resolve_placement_path


def test_a_local_file_named_like_a_bundled_placement_is_noticed_once(tmp_path, monkeypatch, capsys):
    shutil.copy(BUNDLED_DIR / "cd.yaml", tmp_path / "cd.yaml")
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(placement_file, "_SHADOW_NOTICES", set())
    assert resolve_placement_path("cd.yaml").resolve() == (tmp_path / "cd.yaml").resolve()
    resolve_placement_path("cd.yaml")
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert err.startswith("cd.yaml: using this local file, not the bundled placement")
    assert str(BUNDLED_DIR / "cd.yaml") in err


def test_no_notice_without_a_clash(tmp_path, monkeypatch, capsys):
    shutil.copy(BUNDLED_DIR / "cd.yaml", tmp_path / "mine.yaml")
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(placement_file, "_SHADOW_NOTICES", set())
    resolve_placement_path("mine.yaml")
    resolve_placement_path("cd.yaml")  # no local cd.yaml here: the bundled one
    resolve_placement_path(str(tmp_path / "mine.yaml"))
    assert capsys.readouterr().err == ""
