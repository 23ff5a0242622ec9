"""Atomic output: the whole file or the old one, never a half file, never over a directory."""

from __future__ import annotations

import os
import stat

import pytest

from plumbing.atomic import atomic_write_text, write_atomic
from plumbing.errors import InputError


def test_a_failed_writer_leaves_the_old_file_and_no_temporary(tmp_path):
    out = tmp_path / "report.json"
    out.write_text("old")

    def half(tmp):
        tmp.write_text("half")
        raise OSError("disk full")

    with pytest.raises(OSError, match="disk full"):
        write_atomic(out, half)
    assert out.read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report.json"]


def test_a_directory_or_device_is_refused_before_anything_is_written(tmp_path):
    calls = []
    (tmp_path / "d").mkdir()
    for target in (tmp_path / "d", "/dev/null"):
        with pytest.raises(InputError, match="directory|not a regular file"):
            write_atomic(target, calls.append)
    assert calls == []


def test_the_file_gets_the_mode_of_a_plain_open(tmp_path):
    old = os.umask(0o027)
    try:
        out = atomic_write_text(tmp_path / "a.txt", "x")
        plain = tmp_path / "b.txt"
        plain.write_text("x")
    finally:
        os.umask(old)
    assert stat.S_IMODE(out.stat().st_mode) == stat.S_IMODE(plain.stat().st_mode) == 0o640


def test_the_temporary_file_keeps_the_suffix_a_writer_may_need(tmp_path):
    seen = []
    write_atomic(tmp_path / "table.npz", lambda tmp: (seen.append(tmp.suffix), tmp.touch()))
    write_atomic(tmp_path / "x", lambda tmp: (seen.append(tmp.suffix), tmp.touch()), ".npz")
    assert seen == [".npz", ".npz"]
