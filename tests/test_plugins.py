"""Every extension point through the real mechanism (plumbing.registry): a throw-away
distribution on ``sys.path`` declares plug-ins in its ``entry_points.txt``, as ``pip install``
would write it, and each kind is found and used; a broken one is named in exactly one warning
line while the rest go on working.
"""

from __future__ import annotations

import asyncio
import json
import logging
import os
import subprocess
import sys
import time
from pathlib import Path

import cv2
import numpy as np
import pytest

import codec
from placement.algorithms import OPTIMIZERS
from placement.cli import PLACE_COMMANDS
from placement.scoring import SCORERS, available_scorers, get_scorer
from plumbing.errors import InputError
from runtime.drivers.camera import CAMERA_DRIVERS, ThreadedCamera
from runtime.localization.models import registry as models

ROOT = Path(__file__).resolve().parents[1]
REGISTRIES = [SCORERS, OPTIMIZERS, codec.detection.DETECTOR_FAMILIES, CAMERA_DRIVERS,
              PLACE_COMMANDS, *models.REGISTRIES.values()]  # fmt: skip

# One module holding a throw-away plug-in of each kind (each would be one file of its own).
PLUGIN_SOURCE = '''
import numpy as np

from codec.detection import Detection
from runtime.localization.models.base import ModelConfig, ObservationModel


class MarkerCount:
    """Scorer: the number of markers, times a weight."""

    name = "marker-count"

    def __init__(self, weight=1.0):
        self.weight = weight

    def score(self, problem, indices):
        return self.weight * len(indices)


def every_other(job, stride=2):
    """Optimizer: candidates 0, stride, 2*stride, ..."""
    run = job.counter(1)
    sel = list(range(0, job.k * stride, stride))
    run.full(sel)
    run.done()
    return sel, {"stride": stride}, run


class CornerTag:
    """Detector family: one tag, always, in the image's top-left corner."""

    def __init__(self, profile=None, strict=False, tag_id=7):
        self.params = {"tag_id": tag_id}

    def detect(self, gray):
        corners = np.array([[0, 0], [4, 0], [4, 4], [0, 4]], np.float32)
        return [Detection(self.params["tag_id"], "corner", corners, 0, float(gray.mean()))]


class Frames:
    """Camera capture: frames filled with 42."""

    def __init__(self, width, height):
        self.shape = (height, width, 3)

    def read(self):
        return True, np.full(self.shape, 42, np.uint8)

    def release(self):
        pass


def open_frames(device, width, height, fps):
    """Camera driver."""
    return Frames(width, height)


class ConstConfig(ModelConfig):
    gain: float = 2.0


class Const(ObservationModel):
    """Observation model: every particle equally likely."""

    name = "const"
    Config = ConstConfig

    def likelihood(self, particles, observation, cs=None):
        return np.full(len(particles), self.config.gain)
'''

GOOD = {
    "rctag_robot.scorers": "marker-count = throwaway_plugins:MarkerCount",
    "rctag_robot.optimizers": "every-other = throwaway_plugins:every_other",
    "rctag_robot.detector_families": "corner = throwaway_plugins:CornerTag",
    "rctag_robot.camera_drivers": "frames = throwaway_plugins:open_frames",
    "rctag_robot.observation_models": "const = throwaway_plugins:Const",
}
# A missing module and a missing attribute: the two ways an entry point fails to load.
BROKEN = {
    "rctag_robot.scorers": "bad-scorer = throwaway_missing_module:Scorer",
    "rctag_robot.optimizers": "bad-optimizer = throwaway_plugins:no_such_function",
    "rctag_robot.detector_families": "bad-family = throwaway_missing_module:Family",
    "rctag_robot.camera_drivers": "bad-driver = throwaway_missing_module:open",
    "rctag_robot.observation_models": "bad-model = throwaway_missing_module:Model",
    "rctag_robot.place_commands": "bad-command = throwaway_missing_module:register",
}


def _clear() -> None:
    for r in REGISTRIES:
        r.clear()


@pytest.fixture
def throwaway(tmp_path, monkeypatch):
    """Install the throw-away distribution (its module and ``entry_points.txt``) on sys.path."""
    (tmp_path / "throwaway_plugins.py").write_text(PLUGIN_SOURCE)
    dist = tmp_path / "throwaway_plugins-0.1.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: throwaway-plugins\nVersion: 0.1\n")
    groups = sorted(set(GOOD) | set(BROKEN))
    text = "".join(
        f"[{g}]\n" + "".join(f"{line}\n" for line in (GOOD.get(g), BROKEN.get(g)) if line)
        for g in groups
    )
    (dist / "entry_points.txt").write_text(text)
    monkeypatch.syspath_prepend(str(tmp_path))
    _clear()
    yield tmp_path
    sys.modules.pop("throwaway_plugins", None)
    _clear()


@pytest.fixture(scope="module")
def ecs_problem():
    from placement.placement_file import load_placement
    from placement.problem import make_problem

    pl = load_placement("cd.yaml")
    return pl, make_problem(pl.site, pl.poses())


def test_a_throwaway_scorer_is_found_and_used(throwaway, ecs_problem, capsys):
    from placement.cli import main

    _, problem = ecs_problem
    assert "marker-count" in available_scorers()
    assert get_scorer("marker-count", weight=2.0).score(problem, [1, 2, 3]) == 6.0
    assert main(["score", "cd.yaml", "--scorer", "marker-count", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["scores"] == {"marker-count": 20.0}


def test_a_throwaway_optimizer_is_found_and_used(throwaway, ecs_problem):
    from placement.commands._common import check_algorithm
    from placement.optimizers import ALGORITHMS, algorithms, optimize

    _, problem = ecs_problem
    assert algorithms() == [*ALGORITHMS, "every-other"]  # the thesis's five first
    assert check_algorithm("every-other") == "every-other"
    res = optimize(problem, "every-other", 3, scorer="marker-count", stride=5)
    assert (res.indices, res.score, res.params) == ([0, 5, 10], 3.0, {"stride": 5})
    with pytest.raises(InputError, match="every-other has no parameter 'step'"):
        optimize(problem, "every-other", 3, step=1)


def test_a_throwaway_detector_family_is_found_and_used(throwaway, tmp_path, capsys):
    from codec.cli import main

    dets = codec.Detector("corner", tag_id=9).detect(np.full((8, 8), 50, np.uint8))
    assert [(d.tag_id, d.family, d.quality) for d in dets] == [(9, "corner", 50.0)]
    image = tmp_path / "frame.png"
    cv2.imwrite(str(image), np.zeros((16, 16), np.uint8))
    assert main(["detect", str(image), "--family", "corner", "--json"]) == 0
    found = json.loads(capsys.readouterr().out)["detections"]
    assert [(d["tag_id"], d["family"]) for d in found] == [(7, "corner")]


def test_a_throwaway_camera_driver_is_found_and_used(throwaway, tmp_path):
    from runtime.clock import WallClock
    from runtime.robot_config import load_robot_config

    robot = tmp_path / "robot.yaml"
    camera = "{device: 0, driver: %s, model: MLC3000, mount_yaw_deg: 0, width: 8, height: 6}"
    robot.write_text(f"create: {{port: /dev/null}}\ncameras:\n  - {camera % 'frames'}\n")
    spec = load_robot_config(robot).cameras[0]
    cam = ThreadedCamera(0, spec.device, WallClock(), spec.width, spec.height, opener=spec.driver)
    cam.start()
    try:
        deadline = time.monotonic() + 10
        while cam.frames == 0 and time.monotonic() < deadline:
            time.sleep(0.01)
        grab = asyncio.run(cam.grab(timeout=5.0))
    finally:
        cam.close()
    assert grab.ok and grab.frame.shape == (6, 8, 3) and int(grab.frame.max()) == 42
    robot.write_text(f"create: {{port: /dev/null}}\ncameras:\n  - {camera % 'nope'}\n")
    with pytest.raises(InputError, match=r"cameras\.0\.driver: .*unknown camera driver 'nope'"):
        load_robot_config(robot)


def test_a_throwaway_observation_model_is_found_and_used(throwaway, ecs_problem):
    from runtime.camera_models import thesis_rig
    from runtime.localization import make_filter
    from runtime.localization.sighting import Observation, camera_views

    pl, _ = ecs_problem
    assert "const" in models.available()
    flt = make_filter(
        {"base": "thesis", "observation_model": "const", "observation_params": {"gain": 3}},
        pl.site, pl.markers, seed=0,
    )  # fmt: skip
    info = flt.update(Observation((), (0,), camera_views(thesis_rig())))
    assert info.ess == pytest.approx(flt.n)  # a constant likelihood leaves the weights even


def test_a_broken_plug_in_is_one_warning_line_and_the_rest_still_works(throwaway, caplog):
    caplog.set_level(logging.WARNING, logger="rctag_robot.plugins")
    for _ in range(2):  # asked twice: still one line each
        assert {"set", "marker-count"} <= set(available_scorers())
        assert OPTIMIZERS.names()[:5] == ["up", "hc", "sa", "cd", "gh"]
        assert "corner" in codec.detection.DETECTOR_FAMILIES.names()
        assert CAMERA_DRIVERS.names() == ["v4l2", "frames"]
        assert {"sector", "const"} <= set(models.available())
        assert "bad-command" in PLACE_COMMANDS.broken()
    assert codec.Detector("rctag").family == "rctag"
    lines = [r.getMessage() for r in caplog.records if r.name == "rctag_robot.plugins"]
    assert len(lines) == len(BROKEN), lines
    for group, line in BROKEN.items():
        name, value = (s.strip() for s in line.split("="))
        (msg,) = [m for m in lines if f"'{name}'" in m]
        assert msg.startswith(f"{group}: ") and value in msg and "\n" not in msg
        assert ("ModuleNotFoundError: No module named 'throwaway_missing_module'" in msg) or (
            "AttributeError: " in msg and "no_such_function" in msg
        )
    with pytest.raises(InputError, match="scorer 'bad-scorer' failed to load: ModuleNotFound"):
        get_scorer("bad-scorer")
    with pytest.raises(InputError, match="algorithm 'bad-optimizer' failed to load: Attribute"):
        OPTIMIZERS.get("bad-optimizer")
    with pytest.raises(InputError, match="family 'bad-family' failed to load"):
        codec.Detector("bad-family")
    with pytest.raises(InputError, match="model 'bad-model' failed to load"):
        models.model_class("bad-model")
    with pytest.raises(InputError, match="camera driver 'bad-driver' failed to load"):
        ThreadedCamera(0, 0, None, opener="bad-driver")


def _robot_place(*args: str, pythonpath: Path) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(pythonpath)}
    exe = Path(sys.executable).with_name("robot-place")
    return subprocess.run(
        [str(exe), *args], capture_output=True, text=True, env=env, cwd=pythonpath, timeout=240
    )


def test_a_broken_runtime_names_its_plug_ins_and_robot_place_still_works(tmp_path):
    """The failure that used to make ``--scorer sim`` and ``robot-place compare`` vanish: a
    ``runtime`` that does not import.  ``--help`` works, each plug-in is one warning line, and
    asking for one says why in one error line (exit 2)."""
    (tmp_path / "runtime").mkdir()
    (tmp_path / "runtime" / "__init__.py").write_text("raise ImportError('runtime is broken')\n")
    why = "ImportError: runtime is broken"

    helped = _robot_place("--help", pythonpath=tmp_path)
    assert helped.returncode == 0, helped.stderr
    assert "optimize" in helped.stdout and f"(unavailable: {why})" in helped.stdout
    warned = helped.stderr.splitlines()
    assert len(warned) == 2, warned  # compare, experiment: one line each
    for name in ("compare", "experiment"):
        (line,) = [w for w in warned if f"'{name}'" in w]
        assert line.startswith("rctag_robot.place_commands: ")
        assert "(runtime.compare.commands:" in line and line.endswith(f"failed to load: {why}")

    scored = _robot_place("score", "cd.yaml", "--scorer", "sim", pythonpath=tmp_path)
    assert scored.returncode == 2 and not scored.stdout
    *warned, error = scored.stderr.splitlines()
    assert len(warned) == 3 and sum("'sim' (runtime.simscore:factory)" in w for w in warned) == 1
    assert error == f"<arg>: --scorer: scorer 'sim' failed to load: {why}"

    compared = _robot_place("compare", "cd.yaml", pythonpath=tmp_path)
    assert compared.returncode == 2
    assert compared.stderr.splitlines()[-1].endswith(f"'compare' is unavailable: {why}")
