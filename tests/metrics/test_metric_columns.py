"""Metrics as columns (sharewalk.metrics.columns): the aggregation helpers reduce as the
builtins and numpy do over the per-walker values; WalkerMetrics is a sequence of dicts."""

import json
import math
import pickle

import numpy as np
import pytest

from sharewalk.metrics import Column, WalkerMetrics
from sharewalk.metrics.columns import columns_from_rows, largest, mean, optional, ratio, rows_from_columns, smallest, total


def test_rows_and_columns_round_trip_with_types_and_none():
    rows = [{"a": 1.5, "n": 2, "ok": True, "maybe": None, "s": "x"},
            {"a": 0.25, "n": 0, "ok": False, "maybe": 3.0, "s": "y"},
            {"a": math.inf, "n": 7, "ok": True, "s": "z"}]  # "maybe" missing: None
    cols = columns_from_rows(rows)
    assert cols["a"].values.dtype == np.float64 and cols["n"].values.dtype == np.int64
    assert cols["ok"].values.dtype == bool and cols["maybe"].valid.tolist() == [False, True, False]
    back = rows_from_columns(cols, 3)
    assert back == [{**r, "maybe": r.get("maybe")} for r in rows]
    assert [type(r["n"]) for r in back] == [int] * 3 and [type(r["ok"]) for r in back] == [bool] * 3
    assert cols["maybe"].item(0) is None and cols["maybe"].item(1) == 3.0 and type(cols["n"].item(2)) is int


def test_the_aggregation_helpers_are_the_builtins_over_the_values():
    rng = np.random.default_rng(0)
    values = rng.random(1000) * 10.0 ** rng.uniform(-5, 5, 1000)
    valid = rng.random(1000) < 0.7
    col = optional(values, valid)
    present = [float(v) for v, ok in zip(values, valid, strict=True) if ok]
    assert mean(col) == float(np.mean(present))
    assert largest(col) == max(present) and smallest(col) == min(present)
    assert total(col) == sum(present)  # added one after the other, as sum() does
    counts = Column(rng.integers(0, 5, 1000))
    assert total(counts) == sum(counts.values.tolist()) and type(total(counts)) is int
    assert total(Column(np.array([True, False, True]))) == 2 and total(None) == 0
    empty = optional(np.zeros(3), np.zeros(3, dtype=bool))
    assert mean(empty) is None and largest(empty) is None and smallest(empty) is None and total(empty) == 0
    assert optional(np.ones(2), np.ones(2, dtype=bool)).valid is None


def test_ratio_is_the_guarded_division_without_warnings():
    num, den = np.array([1.0, 2.0, 3.0]), np.array([2, 0, 4])
    with np.errstate(all="raise"):
        assert ratio(num, den).tolist() == [0.5, 0.0, 0.75]
        assert ratio(num, den, math.inf).tolist() == [0.5, math.inf, 0.75]


def test_walker_metrics_sequence():
    cols = {"x": Column(np.array([1.0, 2.0, 3.0])), "k": Column(np.array([1, 2, 3])),
            "m": optional(np.array([0.5, 0.0, 1.5]), np.array([True, False, True]))}
    per = WalkerMetrics(cols, 3)
    want = [{"x": 1.0, "k": 1, "m": 0.5}, {"x": 2.0, "k": 2, "m": None}, {"x": 3.0, "k": 3, "m": 1.5}]
    assert len(per) == 3 and per.row(1) == want[1] and per.row(-1) == want[2] and not per.built
    with pytest.raises(IndexError):
        per.row(3)
    assert per.column("m") == [0.5, None, 1.5] and not per.built
    assert per == want and want == per and per != want[:2] and per.built
    assert per[0] is per[0] and per[-1] == want[-1] and per[:2] == want[:2] and list(reversed(per)) == want[::-1]
    assert json.loads(json.dumps(list(per))) == want
    per[1]["k"] = 20  # the dicts are kept
    assert per.column("k") == [1, 20, 3] and per.columns["k"].values.tolist() == [1, 2, 3]
    per.add({"faults": np.array([0, 1, 0])})
    assert [r["faults"] for r in per] == [0, 1, 0]
    with pytest.raises(ValueError, match="2 values for 3 walkers"):
        per.add({"bad": np.zeros(2)})
    lazy = WalkerMetrics(cols, 3)
    lazy.add({"faults": np.array([0, 1, 0])})
    assert lazy[1] == {**want[1], "faults": 1}
    again = pickle.loads(pickle.dumps(per))
    assert again == per and "WalkerMetrics([" in repr(again)
    assert WalkerMetrics.from_rows(want) == want
    with pytest.raises(TypeError):
        hash(per)
