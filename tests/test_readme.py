from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _quickstart_commands() -> list[str]:
    text = (ROOT / "README.md").read_text()
    section = text.split("## Quickstart", 1)[1].split("\n## ", 1)[0]
    return [line.strip() for line in section.splitlines() if line.startswith("    ")]


def test_quickstart_has_exactly_two_commands():
    cmds = _quickstart_commands()
    assert len(cmds) == 2, cmds


def test_ci_runs_the_readme_test_command():
    ci_lines = [ln.strip() for ln in (ROOT / ".ci/run").read_text().splitlines()]
    assert _quickstart_commands()[1] in ci_lines


def test_codec_and_placement_never_import_runtime():
    offenders = []
    for pkg in ("codec", "placement"):
        for f in (ROOT / pkg).rglob("*.py"):
            for line in f.read_text().splitlines():
                s = line.strip()
                if s.startswith(("import runtime", "from runtime")):
                    offenders.append(f"{f}: {s}")
    assert not offenders, offenders


def test_no_tracked_file_names_a_path_outside_the_repository():
    """A fresh clone has no shared folder beside it and lives at no fixed path: nothing may read,
    or tell a user to read, a file outside the checkout."""
    import re
    import subprocess

    files = subprocess.run(
        ["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, check=True
    ).stdout.split()
    outside = re.compile("(" + "|".join([r"\.\./shared", "/wo" + "rk/", r"/home/\w+/"]) + ")")
    offenders = []
    for name in files:
        f = ROOT / name
        if f.suffix not in {".py", ".md", ".yaml", ".yml", ".json", ".toml", ".txt", ".csv", ""}:
            continue
        try:
            text = f.read_text()
        except (UnicodeDecodeError, OSError):
            continue
        for n, line in enumerate(text.splitlines(), 1):
            if outside.search(line):
                offenders.append(f"{name}:{n}: {line.strip()[:120]}")
    assert not offenders, offenders
