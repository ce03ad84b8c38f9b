"""The one error type for invalid input files: scenarios, maps.

:class:`InputError` lists every problem found in one input at once, each as a key
path into the input (``controller.kappa``, ``obstacles[0].polygon``; empty for the
input as a whole) and what was expected, and names where the input came from. Its
message has one line per problem, ``"{source}: {key}: {message}"`` (without the
parts that are empty).

Every layer raises it (:class:`sharewalk.sim.scenario.ScenarioError` and
:class:`sharewalk.planning.MapError` are subclasses), so this module imports nothing
but the standard library.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any


class InputError(ValueError):
    """Invalid input: ``problems`` lists ``(key path, what was expected)``; ``source``
    names the input (a file path, ``"<dict>"``) or is ``None``."""

    def __init__(self, problems: Iterable[tuple[str, str]], source: str | None = None) -> None:
        self.problems = list(problems)
        self.source = source
        super().__init__(format_problems(self.problems, source))

    def __reduce__(self) -> tuple[Any, ...]:
        # rebuilt from problems and source (ValueError would pass the message as problems)
        return type(self), (self.problems, self.source)


def format_problems(problems: Iterable[tuple[str, str]], source: str | None = None) -> str:
    """One line per problem: ``"{source}: {key}: {message}"``, leaving out an empty
    source or key."""
    where = f"{source}: " if source else ""
    return "\n".join(f"{where}{key}: {msg}" if key else f"{where}{msg}" for key, msg in problems)
