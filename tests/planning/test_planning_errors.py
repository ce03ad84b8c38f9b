"""One input-error type (issue 11): MapError is an InputError, formatted and pickled
like every other; PlanningError stays separate (no path, not invalid input)."""

import pickle

import pytest

from sharewalk.errors import InputError, format_problems
from sharewalk.planning import MapError, PlanningError, parse_map


def test_message_has_one_line_per_problem():
    exc = InputError([("controller.kappa", "expected a value > 0, got -1"), ("", "the file as a whole")], "s.toml")
    assert str(exc) == "s.toml: controller.kappa: expected a value > 0, got -1\ns.toml: the file as a whole"
    assert str(InputError([("a", "b")])) == "a: b"
    assert format_problems([("k", "m")], "<dict>") == "<dict>: k: m"
    assert isinstance(exc, ValueError)


def test_map_error_is_an_input_error():
    with pytest.raises(InputError) as info:
        parse_map({"name": "m"}, source="m.toml")
    assert type(info.value) is MapError
    assert info.value.source == "m.toml"
    assert info.value.problems == [("places", "missing; expected a table of name = [x, y] [m]")]
    assert not issubclass(PlanningError, InputError)


def test_input_errors_survive_pickling():
    """As a batch's worker processes send them: problems and source kept."""
    exc = MapError([("places.a", "expected [x, y]"), ("name", "missing")], "m.toml")
    back = pickle.loads(pickle.dumps(exc))
    assert type(back) is MapError
    assert back.problems == exc.problems and back.source == "m.toml" and str(back) == str(exc)
