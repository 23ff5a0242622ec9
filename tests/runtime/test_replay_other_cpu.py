"""The reproduction contract holds on a second instruction set, not only on this CPU.

numba compiles its kernels for the host CPU (AVX-512 here, AVX2 or NEON on a user's machine), so
the replay tests alone would only ever exercise one instruction set.  This test replays the
sample recording in a fresh process with ``NUMBA_CPU_NAME=generic`` (baseline x86-64 or arm64
code, and a private numba cache so no host-compiled kernel is reused) and checks that the
replay still reproduces the live run within ``REPRODUCE_TOL``.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from runtime.replay.report import REPRODUCE_TOL

SAMPLE = Path(__file__).resolve().parents[2] / "recordings" / "sample" / "ecs-cd-s0.mcap"


@pytest.mark.slow
def test_replay_reproduces_with_generic_cpu_kernels(tmp_path):
    env = dict(os.environ, NUMBA_CPU_NAME="generic", NUMBA_CACHE_DIR=str(tmp_path / "numba"))
    env.pop("NUMBA_CPU_FEATURES", None)
    cmd = [sys.executable, "-m", "runtime.cli.replay", str(SAMPLE), "--json", "-q"]
    out = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=280)
    assert out.returncode == 0, out.stderr[-2000:]
    rep = json.loads(out.stdout)
    row = next(r for r in rep["filters"] if r["filter"] == rep["live_filter"])  # its replay
    assert row["max_abs_diff_vs_live"] <= REPRODUCE_TOL
    assert row["reproduces_live"] is True
    # the kernels really were compiled for the generic CPU, into the private cache
    assert any((tmp_path / "numba").rglob("*.nbi"))
