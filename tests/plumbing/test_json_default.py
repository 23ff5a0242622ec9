from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from plumbing.json_default import json_default


def test_numpy_values_and_paths_become_json():
    obj = {"s": np.float64(0.25), "i": np.int64(3), "b": np.bool_(True),
           "a": np.arange(3), "p": Path("runs/a.mcap"), "o": object}  # fmt: skip
    back = json.loads(json.dumps(obj, default=json_default))
    assert back["s"] == 0.25 and back["i"] == 3 and back["b"] is True
    assert back["a"] == [0, 1, 2] and back["p"] == "runs/a.mcap"
    assert back["o"] == str(object)
