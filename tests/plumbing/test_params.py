"""``--param NAME=VALUE``: JSON literals, else text; bad pairs are one InputError line."""

from __future__ import annotations

import pytest

from plumbing.errors import InputError
from plumbing.params import MAX_PARAMS, parse_params


def test_values_are_json_literals_or_text():
    got = parse_params(["t_c=7", "sigma=0.5", "strict=true", "scales=[1, 0.5]", "mode=tag",
                        " k = 3", "eq=a=b", "small=1e-3"])  # fmt: skip
    assert got == {"t_c": 7, "sigma": 0.5, "strict": True, "scales": [1, 0.5], "mode": "tag",
                   "k": 3, "eq": "a=b", "small": 0.001}  # fmt: skip
    assert parse_params(None) == {} and parse_params([]) == {}


@pytest.mark.parametrize(
    "item, words",
    [("zz", "NAME=VALUE"), ("=3", "NAME=VALUE"), ("t0=NaN", "t0 must be finite"),
     ("s=[1, Infinity]", "s must be finite"), ("x=-Infinity", "x must be finite")],
)  # fmt: skip
def test_bad_pairs_are_one_line_naming_the_flag(item, words):
    with pytest.raises(InputError, match=words) as err:
        parse_params([item], flag="--param")
    assert err.value.field == "--param" and "\n" not in str(err.value)


def test_the_number_of_pairs_is_bounded():
    parse_params([f"p{i}=1" for i in range(MAX_PARAMS)])
    with pytest.raises(InputError, match="NAME=VALUE"):
        parse_params([f"p{i}=1" for i in range(MAX_PARAMS + 1)])


def test_a_deeply_nested_value_is_text_or_checked_without_recursion():
    deep = "[" * 100_000 + "]" * 100_000
    assert parse_params([f"d={deep}"])["d"] == deep  # too deep for json: kept as text
    nested = "[" * 500 + "1.5" + "]" * 500
    assert parse_params([f"n={nested}"])["n"]  # parsed, and walked without recursion
