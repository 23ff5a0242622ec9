"""InputError crosses process boundaries as itself, so a worker's bad-input error reaches the
user as its one line (the sim scorer and the sweep run their work in process pools)."""

import pickle
from concurrent.futures import ProcessPoolExecutor

import pytest

from plumbing.errors import InputError


def _raise_bad_input(path: str) -> None:
    raise InputError(path, "not a number\nreally", "markers[3].x")


def test_pickle_round_trip_keeps_source_field_and_problem():
    e = InputError("f.yaml", "bad value", "k")
    back = pickle.loads(pickle.dumps(e))
    assert type(back) is InputError
    assert (back.source, back.field, back.problem) == ("f.yaml", "k", "bad value")
    assert str(back) == str(e) == "f.yaml: k: bad value"


def test_a_worker_process_error_comes_back_as_the_same_one_line_error():
    with ProcessPoolExecutor(max_workers=1) as ex:
        fut = ex.submit(_raise_bad_input, "site.yaml")
        with pytest.raises(InputError) as err:
            fut.result(timeout=60)
    msg = str(err.value)
    assert msg == "site.yaml: markers[3].x: not a number\\nreally"
    assert "\n" not in msg
