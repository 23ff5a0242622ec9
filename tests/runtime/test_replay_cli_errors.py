from pathlib import Path

import pytest

from runtime.cli.replay import main

SAMPLE = Path(__file__).resolve().parents[2] / "recordings" / "sample" / "ecs-cd-s0.mcap"


@pytest.mark.parametrize(
    "extra, needle",
    [
        (["--export-tum", "{file}"], "--export-tum: exists and is not a directory"),
        (["--rerun", "{dir}/x.mcap"], "expected a .rrd"),
        (["--out", "{dir}/sub.mcap/"], None),
        (["--bogus"], "unrecognized arguments"),
        (["--reach-m", "-1"], "--reach-m"),
    ],
)
def test_bad_arguments_are_one_line_exit_2_and_write_nothing(tmp_path, capsys, extra, needle):
    f = tmp_path / "afile"
    f.write_text("keep me")
    (tmp_path / "sub.mcap").mkdir()
    args = [a.format(file=f, dir=tmp_path) for a in extra]
    before = sorted(p.name for p in tmp_path.iterdir())
    assert main([str(SAMPLE), *args]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    if needle:
        assert needle in err
    assert sorted(p.name for p in tmp_path.iterdir()) == before
    assert f.read_text() == "keep me"
