"""Hostile filter configs: NaN/inf, wrong types, bombs -> one-line InputError naming the field."""

from __future__ import annotations

from pathlib import Path

import pytest

from plumbing.errors import InputError
from runtime.localization.config import load_filter_config


@pytest.mark.parametrize(
    "data, field",
    [
        ({"lin_var_per_m": float("nan")}, "lin_var_per_m"),
        ({"drift_var_per_m": float("inf")}, "drift_var_per_m"),
        ({"start_sigma": [float("inf"), 0.1, 0.1]}, "start_sigma.0"),
        ({"n_particles": True}, "n_particles"),
        ({"n_particles": 10**12}, "n_particles"),
        ({"base": ["thesis"]}, "base"),
        ({"resampler": {"x": 1}}, "resampler"),
    ],
)
def test_bad_filter_config_fields(data, field):
    with pytest.raises(InputError) as info:
        load_filter_config(data)
    msg = str(info.value)
    assert f": {field}: " in msg and "\n" not in msg


@pytest.mark.parametrize(
    "text, words",
    [
        ("lin_var_per_m: .nan\n", ["lin_var_per_m", "finite"]),
        ("a: " + "[" * 200 + "]" * 200 + "\n", ["nests deeper"]),
        ("base: thesis\nbase: kld\nkind: [1]\n", ["kind"]),
        ("- 1\n", ["mapping"]),
    ],
)
def test_bad_filter_config_files(tmp_path: Path, text, words):
    p = tmp_path / "f.yaml"
    p.write_text(text)
    with pytest.raises(InputError) as info:
        load_filter_config(p)
    msg = str(info.value)
    assert msg.startswith(str(p)) and "\n" not in msg
    for w in words:
        assert w in msg, msg


def test_directory_is_not_a_config(tmp_path: Path):
    with pytest.raises(InputError, match="nor a YAML file"):
        load_filter_config(tmp_path)
