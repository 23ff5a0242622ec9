"""SimConfig from YAML: the example loads; bad fields give one line naming file and field."""

from pathlib import Path

import pytest

import runtime.sim as sim_pkg
from plumbing.errors import InputError
from runtime.cli import sim as sim_cli
from runtime.sim.config import SimConfig, load_sim_config

EXAMPLE = Path(sim_pkg.__file__).parent / "sim.example.yaml"


def test_example_config_loads():
    cfg = load_sim_config(EXAMPLE)
    assert cfg.faults.create.disconnect_at_s == 30.0 and cfg.events[0].wheel_drop == ["left"]
    assert cfg.wheels.radius_scale_sigma == SimConfig().wheels.radius_scale_sigma
    assert load_sim_config(None) == SimConfig()


def test_nested_under_sim_key(tmp_path):
    p = tmp_path / "run.yaml"
    p.write_text("sim:\n  gyro: {rate_hz: 50}\n")
    assert load_sim_config(p).gyro.rate_hz == 50


@pytest.mark.parametrize(
    "text, field",
    [
        ("gyro: {rate_hz: 0}\n", "gyro.rate_hz"),
        ("wheels: {bogus: 1}\n", "wheels.bogus"),
        ("faults: {create: {drop_prob: 2}}\n", "faults.create.drop_prob"),
    ],
)
def test_bad_config_names_the_field(tmp_path, text, field):
    p = tmp_path / "bad.yaml"
    p.write_text(text)
    with pytest.raises(InputError) as e:
        load_sim_config(p)
    assert field in str(e.value) and "bad.yaml" in str(e.value)


def test_cli_bad_config_exit_2(tmp_path, capsys):
    p = tmp_path / "bad.yaml"
    p.write_text("gyro: [1, 2\n")
    assert sim_cli.main(["create", "--config", str(p)]) == 2
    err = capsys.readouterr()
    assert err.out == "" and len(err.err.strip().splitlines()) == 1 and "bad.yaml" in err.err
