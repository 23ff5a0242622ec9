"""``python -m runtime.simscore.bench``: a bad file or argument is one line and exit 2, found
before the first run."""

from __future__ import annotations

import pytest

from runtime.simscore import agreement
from runtime.simscore.bench import main


@pytest.fixture
def no_runs(monkeypatch):
    def refuse(*a, **k):
        raise AssertionError("a run was started before every input was read")

    monkeypatch.setattr(agreement, "run_engine", refuse)


def _one_line_2(capsys, argv: list[str], needle: str) -> None:
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and needle in err, err
    assert "Traceback" not in err


def test_bad_filter_files_and_names(tmp_path, capsys, no_runs):
    unknown = tmp_path / "unknown.yaml"
    unknown.write_text("model: nonsense\n")
    broken = tmp_path / "broken.yaml"
    broken.write_text("a: [\n")
    base = ["--engines", "--seeds", "100"]
    _one_line_2(capsys, [*base, "--filter", str(unknown)], "model: unknown field")
    _one_line_2(capsys, [*base, "--filter", str(broken)], "malformed YAML")
    _one_line_2(capsys, [*base, "--filter", "no-such-filter"], "not a named filter config")


def test_bad_seeds_and_placements(capsys, no_runs):
    _one_line_2(capsys, ["--engines", "--seeds", "1,x"], "--seeds wants")
    # the second placement is bad: found before the first one's runs
    _one_line_2(
        capsys, ["--engines", "--seeds", "1", "--placements", "cd.yaml", "nope.yaml"], "nope.yaml"
    )
    _one_line_2(capsys, ["--placement", "nope.yaml"], "placement not found")


def test_bad_scorer_bench_numbers(capsys):
    _one_line_2(capsys, ["--noise", "x"], "--noise: wants M values")
    _one_line_2(capsys, ["--noise", "0,5"], "--noise: wants M values")
    _one_line_2(capsys, ["--runs", "0"], "--runs: must be in 1..1000")
    _one_line_2(capsys, ["--repeat", "-1"], "--repeat: must be in 1..100")
