"""Sweep files: their format, their validation and their expansion into runs.

A sweep file is TOML::

    description = "braking thresholds"       # optional, free text
    scenario = "../braking_section_5_3_2.toml" # required: relative to the sweep file;
                                               # a single-walker or a group scenario
    seeds = [0, 1, 2]                          # or seeds = { start = 0, count = 10 } (default [0])
    batch = 10                                 # optional: walkers per run (sets sim.batch)
    metrics = ["mean_abs_lateral_error_m"]     # optional: the plotted metrics (every metric
                                               # goes to the table)
    [grid]                                     # cartesian product over dotted scenario keys
    "controller.strategy" = ["braking", "braking_haptic"]
    "controller.theta_q2_deg" = [20.0, 30.0, 40.0]
    [[cells]]                                  # and/or explicit cells, each a table of dotted keys
    "controller.strategy" = "none"
    [populations.drifting]                     # optional named user populations: scenario
    user = { model = "drift", sigma_radps = 0.2 }  # tables merged into each cell
    [populations.straight]
    user = { model = "straight" }

Keys
----
``[grid]``
    Each key is a dotted scenario key (quote it: ``"controller.kappa"``; an unquoted
    ``controller.kappa`` makes a nested table, which is read the same way) and its value a
    non-empty list of values. The cells are the cartesian product, the last key varying
    fastest. A list of lists sweeps a key whose value is a list (``"vehicle.pose" =
    [[0, 0, 0], [0, 0.5, 0]]``); a list of tables replaces the table at that key, whole
    (``"user.speed" = [{ profile = "constant", mean_mps = 0.8 }, ...]``). Such values are
    stored in the table as their JSON text.
``[[cells]]``
    Explicit cells, each a table of dotted keys and single values, after the grid's cells
    (a nested table is read as dotted keys, so it is merged into the scenario's). An
    empty ``[[cells]]`` is the scenario as it is. Without ``[grid]`` and ``[[cells]]`` the
    sweep has one cell: the scenario itself (seeds x populations).
``[populations.NAME]``
    Scenario tables merged into every cell (``NAME``: letters, digits, ``_``). Without
    them there is one population, named ``base``: the scenario's own user.
``seeds``
    Non-negative integers, distinct: each run's ``seed`` (it overrides ``sim.seed``, which
    cannot be swept). A group run is deterministic: its seed is only recorded.
``batch``
    Walkers per run (``sim.batch``; a ``sim.batch`` of the grid or of a cell wins).

The scenario of a run is the scenario file, then ``batch``, then its population, then its
cell's keys (the cell wins: the table's columns are what was simulated). A run is one
(cell, population, seed); its ``run_id`` is ``c<cell>-<population>-s<seed>``
(``c003-drifting-s0002``: zero-padded, so that sorting run_ids sorts cells, populations
and seeds).

Validation
----------
:func:`load_sweep` reports every problem at once, as an :class:`~sharewalk.errors.InputError`
naming the sweep file and the key (``grid."controller.theta_q2_deg"``): unknown keys, wrong
types, empty tables and lists, a missing scenario file; and it parses every distinct
(cell, population) scenario, so that an unknown scenario key or a bad value is reported
before any run starts. Problems in the scenario file itself are reported under ``scenario``.
"""

from __future__ import annotations

import copy
import dataclasses
import hashlib
import itertools
import json
import math
import re
import tomllib
from dataclasses import dataclass
from pathlib import Path as FsPath
from typing import Any

from ..errors import InputError

#: The top-level keys of a sweep file.
TOP_KEYS = ("description", "scenario", "seeds", "batch", "metrics", "grid", "cells", "populations")
#: The population of a sweep without ``[populations]``.
BASE_POPULATION = "base"
#: The plotted metrics of a sweep without ``metrics``.
DEFAULT_METRICS = ("mean_abs_lateral_error_m", "robot_authority_fraction")
#: The largest seed (that of ``sim.seed``).
MAX_SEED = 2**53
_NAME = re.compile(r"^[A-Za-z0-9_]+$")
#: Column types of the table, by the values of a column (see :func:`value_type`).
TYPES = ("null", "bool", "int64", "float64", "string", "json")


@dataclass(frozen=True)
class Cell:
    """One point of the sweep: ``values`` maps dotted scenario keys to their value;
    ``origin`` says where it came from (``grid`` or ``cells[2]``)."""

    index: int
    values: dict[str, Any]
    origin: str


@dataclass(frozen=True)
class Run:
    """One run: a cell, a population, a seed."""

    run_id: str
    cell: int
    population: str
    seed: int


@dataclass(frozen=True)
class SweepSpec:
    """A validated sweep (:func:`load_sweep`).

    Attributes
    ----------
    source : str
        The sweep file, as given.
    scenario_path : pathlib.Path
        The scenario file (resolved against the sweep file's folder).
    base : dict
        The scenario file's tables, with ``batch`` applied.
    seeds : tuple of int
    batch : int or None
    metrics : tuple of str
        The plotted metrics.
    keys : tuple of str
        The swept dotted keys (the grid's, then those only the explicit cells set).
    key_types : dict
        The column type of each swept key (one of :data:`TYPES`).
    cells : tuple of Cell
    populations : dict
        Population name -> scenario tables merged into each cell.
    strategies : dict
        ``(cell, population)`` -> the strategy of that scenario (``controller.strategy``,
        ``social_force`` for a group).
    group : dict
        ``(cell, population)`` -> whether that scenario is a group scenario.
    description : str
    """

    source: str
    scenario_path: FsPath
    base: dict[str, Any]
    seeds: tuple[int, ...]
    batch: int | None
    metrics: tuple[str, ...]
    keys: tuple[str, ...]
    key_types: dict[str, str]
    cells: tuple[Cell, ...]
    populations: dict[str, dict[str, Any]]
    strategies: dict[tuple[int, str], str]
    group: dict[tuple[int, str], bool]
    description: str = ""

    @property
    def stem(self) -> str:
        """The sweep file's name without its suffix (the default output folder's name)."""
        return FsPath(self.source).stem

    def runs(self) -> list[Run]:
        """Every run, cell by cell, population by population, seed by seed."""
        wc = max(3, len(str(len(self.cells) - 1)))
        ws = max(4, len(str(max(self.seeds))))
        return [Run(f"c{c.index:0{wc}d}-{p}-s{s:0{ws}d}", c.index, p, s)
                for c in self.cells for p in self.populations for s in self.seeds]

    def scenario(self, cell: int, population: str) -> dict[str, Any]:
        """The scenario tables of a cell and population (a new dict)."""
        data = merged_tables(self.base, self.populations[population])
        for key, value in self.cells[cell].values.items():
            set_dotted(data, key, copy.deepcopy(value))
        return data

    def tasks(self, runs: list[Run] | None = None) -> list[dict[str, Any]]:
        """The plain-data tasks of ``runs`` (default: every run) for
        :func:`sharewalk.sweep.worker.run_one`."""
        scenarios: dict[tuple[int, str], dict[str, Any]] = {}
        out = []
        for r in self.runs() if runs is None else runs:
            key = (r.cell, r.population)
            if key not in scenarios:
                scenarios[key] = self.scenario(*key)
            out.append({"run_id": r.run_id, "scenario": scenarios[key], "source": str(self.scenario_path),
                        "seed": r.seed, "group": self.group[key]})
        return out

    def fingerprint(self) -> str:
        """A digest of every run's definition (run_id, scenario, seed): a resumed sweep
        must have the same."""
        h = hashlib.sha256()
        for task in self.tasks():
            h.update(json.dumps(task, sort_keys=True, default=str).encode())
        return h.hexdigest()

    def row_params(self, run: Run) -> dict[str, Any]:
        """The table columns of a run that do not come from the simulation."""
        values = self.cells[run.cell].values
        out: dict[str, Any] = {"run_id": run.run_id, "cell": run.cell, "population": run.population,
                               "seed": run.seed, "strategy": self.strategies[(run.cell, run.population)]}
        for key in self.keys:
            v = values.get(key)
            out[key] = json.dumps(v, default=str) if self.key_types[key] == "json" and v is not None else v
        return out


# ---------------------------------------------------------------- helpers on tables
def merged_tables(base: dict[str, Any], changes: dict[str, Any]) -> dict[str, Any]:
    """``base`` with ``changes`` merged table by table (a deep copy)."""
    out = copy.deepcopy(base)
    for key, val in changes.items():
        if isinstance(val, dict) and isinstance(out.get(key), dict):
            out[key] = merged_tables(out[key], val)
        else:
            out[key] = copy.deepcopy(val)
    return out


def set_dotted(data: dict[str, Any], key: str, value: Any) -> None:
    """Set ``a.b.c`` in nested tables, making the tables on the way
    (:class:`ValueError` if a value is on the way)."""
    parts = key.split(".")
    table = data
    for i, part in enumerate(parts[:-1]):
        sub = table.setdefault(part, {})
        if not isinstance(sub, dict):
            raise ValueError(f"{'.'.join(parts[:i + 1])} is a value, not a table")
        table = sub
    table[parts[-1]] = value


def flatten(table: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """Nested tables as dotted keys (``{"a": {"b": 1}}`` -> ``{"a.b": 1}``)."""
    out: dict[str, Any] = {}
    for key, val in table.items():
        if isinstance(val, dict) and val:
            out.update(flatten(val, f"{prefix}{key}."))
        else:
            out[prefix + key] = val
    return out


def value_type(values: list[Any]) -> str:
    """The column type of some values: ``null`` (all None), ``bool``, ``int64``,
    ``float64`` (floats, or ints and floats), ``string``, else ``json`` (lists and
    tables, stored as their JSON text)."""
    kinds = set()
    for v in values:
        if v is None:
            continue
        if isinstance(v, bool):
            kinds.add("bool")
        elif isinstance(v, int):
            kinds.add("int64")
        elif isinstance(v, float):
            kinds.add("float64")
        elif isinstance(v, str):
            kinds.add("string")
        else:
            kinds.add("json")
    if not kinds:
        return "null"
    if kinds <= {"int64", "float64"}:
        return "float64" if "float64" in kinds else "int64"
    return kinds.pop() if len(kinds) == 1 else "json"


# ---------------------------------------------------------------- validation
def _is_int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _parse_seeds(raw: Any, problems: list[tuple[str, str]]) -> tuple[int, ...]:
    if raw is None:
        return (0,)
    if isinstance(raw, dict):
        for k in raw:
            if k not in ("start", "count"):
                problems.append((f"seeds.{k}", "unknown key; expected start and count"))
        start, count = raw.get("start", 0), raw.get("count")
        ok = True
        if not _is_int(start) or not 0 <= start <= MAX_SEED:
            problems.append(("seeds.start", f"expected an integer >= 0, got {start!r}"))
            ok = False
        if not _is_int(count) or count < 1:
            problems.append(("seeds.count", f"expected an integer >= 1, got {count!r}"))
            ok = False
        if ok and start + count - 1 > MAX_SEED:
            problems.append(("seeds", f"the seeds must be at most {MAX_SEED}"))
            ok = False
        return tuple(range(start, start + count)) if ok else (0,)
    if not isinstance(raw, list):
        problems.append(("seeds", f"expected a list of integers >= 0 or {{ start, count }}, got {raw!r}"))
        return (0,)
    if not raw:
        problems.append(("seeds", "empty list; expected at least one seed"))
        return (0,)
    bad = [v for v in raw if not _is_int(v) or not 0 <= v <= MAX_SEED]
    if bad:
        problems.append(("seeds", f"expected integers between 0 and {MAX_SEED}, got {bad[0]!r}"))
        return (0,)
    dupes = sorted({v for v in raw if raw.count(v) > 1})
    if dupes:
        problems.append(("seeds", f"duplicate seeds {dupes}"))
    return tuple(dict.fromkeys(raw))


def _check_key(key: str, where: str, problems: list[tuple[str, str]]) -> bool:
    parts = key.split(".")
    if len(parts) < 2 or not all(parts):
        problems.append((where, "expected a dotted scenario key such as \"controller.kappa\" (section.key)"))
        return False
    if key == "sim.seed":
        problems.append((where, "the seed is not swept here: give the seeds with seeds = [...]"))
        return False
    return True


def _parse_grid(raw: Any, problems: list[tuple[str, str]]) -> dict[str, list[Any]]:
    if raw is None:
        return {}
    if not isinstance(raw, dict):
        problems.append(("grid", f"expected a table of dotted keys and lists of values, got {raw!r}"))
        return {}
    if not raw:
        problems.append(("grid", "empty table; expected at least one key with a list of values"))
        return {}
    grid: dict[str, list[Any]] = {}
    for key, values in flatten(raw).items():
        where = f'grid."{key}"'
        if not _check_key(key, where, problems):
            continue
        if not isinstance(values, list):
            problems.append((where, f"expected a list of values, got {values!r}"))
        elif not values:
            problems.append((where, "empty list; expected at least one value"))
        else:
            grid[key] = values
    return grid


def _parse_cells(raw: Any, problems: list[tuple[str, str]]) -> list[dict[str, Any]]:
    if raw is None:
        return []
    if not isinstance(raw, list) or not all(isinstance(c, dict) for c in raw):
        problems.append(("cells", "expected an array of tables ([[cells]]), each of dotted keys and values"))
        return []
    if not raw:
        problems.append(("cells", "empty list; expected at least one cell"))
    cells = []
    for i, cell in enumerate(raw):
        values = {}
        for key, value in flatten(cell).items():
            if _check_key(key, f'cells[{i}]."{key}"', problems):
                values[key] = value
        cells.append(values)
    return cells


def _parse_populations(raw: Any, problems: list[tuple[str, str]]) -> dict[str, dict[str, Any]]:
    if raw is None:
        return {BASE_POPULATION: {}}
    if not isinstance(raw, dict):
        problems.append(("populations", "expected tables [populations.NAME] of scenario tables"))
        return {BASE_POPULATION: {}}
    if not raw:
        problems.append(("populations", "empty table; expected at least one [populations.NAME]"))
        return {BASE_POPULATION: {}}
    out = {}
    for name, tables in raw.items():
        if not _NAME.match(name):
            problems.append((f"populations.{name}", "a population name has only letters, digits and _"))
        elif not isinstance(tables, dict):
            problems.append((f"populations.{name}", f"expected a table of scenario tables, got {tables!r}"))
        else:
            out[name] = tables
    return out or {BASE_POPULATION: {}}


def _parse_metrics(raw: Any, problems: list[tuple[str, str]]) -> tuple[str, ...]:
    if raw is None:
        return DEFAULT_METRICS
    if not isinstance(raw, list) or not all(isinstance(m, str) and m for m in raw):
        problems.append(("metrics", f"expected a list of metric names (strings), got {raw!r}"))
        return DEFAULT_METRICS
    if not raw:
        problems.append(("metrics", "empty list; expected at least one metric name (or leave metrics out)"))
        return DEFAULT_METRICS
    return tuple(dict.fromkeys(raw))


def _expand(grid: dict[str, list[Any]], cells: list[dict[str, Any]]) -> list[Cell]:
    out = [Cell(i, dict(zip(grid, combo, strict=True)), "grid")
           for i, combo in enumerate(itertools.product(*grid.values()))] if grid else []
    out += [Cell(len(out), values, f"cells[{i}]") for i, values in enumerate(cells)]
    return out or [Cell(0, {}, "scenario")]


def _under(problem_key: str, key: str) -> bool:
    return problem_key == key or problem_key.startswith((key + ".", key + "["))


def _where(problem_key: str, cell: Cell, population: str, populations: dict[str, dict[str, Any]]
           ) -> tuple[str, bool]:
    """The sweep-file key a scenario problem comes from (the cell's key, the
    population's, or the scenario's), and whether it is the problem's key itself."""
    for key in cell.values:
        if _under(problem_key, key):
            return (f'grid."{key}"' if cell.origin == "grid" else f'{cell.origin}."{key}"'), key == problem_key
    for key in flatten(populations.get(population, {})):
        if _under(problem_key, key):
            return f"populations.{population}.{key}", key == problem_key
    return (f"scenario.{problem_key}" if problem_key else "scenario"), True


def _context(cell: Cell, population: str) -> str:
    shown = ", ".join(f"{k} = {json.dumps(v, default=str)}" for k, v in cell.values.items())
    text = f"cell {cell.index}" + (f" ({shown})" if shown else "")
    return text + ("" if population == BASE_POPULATION else f", population {population}")


def _check_scenarios(spec: SweepSpec, problems: list[tuple[str, str]]) -> tuple[dict, dict]:
    """Parse every (cell, population) scenario; record their problems under the sweep keys."""
    from ..group.scenario import is_group_scenario, parse_group_scenario
    from ..sim.scenario import parse_scenario

    strategies: dict[tuple[int, str], str] = {}
    group: dict[tuple[int, str], bool] = {}
    seen: dict[tuple[str, str], None] = {}
    for cell in spec.cells:
        for pop in spec.populations:
            try:
                data = spec.scenario(cell.index, pop)
            except ValueError as exc:
                problems.append((f'{cell.origin}', f"{exc} ({_context(cell, pop)})"))
                continue
            is_group = is_group_scenario(data)
            try:
                parsed = (parse_group_scenario if is_group else parse_scenario)(data, source=str(spec.scenario_path))
            except InputError as exc:
                for key, msg in exc.problems:
                    where, exact = _where(key, cell, pop, spec.populations)
                    text = msg if exact else f"{key}: {msg}"
                    if (where, text) not in seen:  # the same problem of many cells: once, with the first cell
                        seen[(where, text)] = None
                        problems.append((where, f"{text} ({_context(cell, pop)})"))
                continue
            strategies[(cell.index, pop)] = parsed.strategy
            group[(cell.index, pop)] = is_group
    return strategies, group


def _read_toml(path: FsPath, problems: list[tuple[str, str]]) -> dict[str, Any] | None:
    """The tables of the scenario file (the simulator is imported only once the sweep
    file itself is valid)."""
    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        problems.append(("scenario", f"cannot read {path}: {exc.strerror or exc}"))
    except UnicodeDecodeError:
        problems.append(("scenario", f"{path}: expected UTF-8 text (TOML)"))
    except tomllib.TOMLDecodeError as exc:
        problems.append(("scenario", f"{path}: invalid TOML: {exc}"))
    return None


def load_sweep(path: str | FsPath) -> SweepSpec:
    """Read and validate a sweep file.

    Parameters
    ----------
    path : str or pathlib.Path
        The sweep TOML file.

    Returns
    -------
    SweepSpec

    Raises
    ------
    InputError
        Every problem of the file at once (``source`` is the file), including those of
        the scenarios of its cells.
    """
    source = str(path)
    p = FsPath(path)
    try:
        data = tomllib.loads(p.read_text(encoding="utf-8"))
    except OSError as exc:
        raise InputError([("", f"cannot read the file: {exc.strerror or exc}")], source) from None
    except UnicodeDecodeError:
        raise InputError([("", "expected UTF-8 text (TOML)")], source) from None
    except tomllib.TOMLDecodeError as exc:
        raise InputError([("", f"invalid TOML: {exc}")], source) from None
    return parse_sweep(data, source=source, folder=p.parent)


def parse_sweep(data: dict[str, Any], *, source: str = "<dict>", folder: str | FsPath = ".") -> SweepSpec:
    """Validate a sweep given as a dict (the parsed TOML); ``folder`` is where the
    scenario path is relative to. See :func:`load_sweep`."""
    problems: list[tuple[str, str]] = []
    for key in data:
        if key not in TOP_KEYS:
            problems.append((key, f"unknown key; expected one of {list(TOP_KEYS)}"))
    description = data.get("description", "")
    if not isinstance(description, str):
        problems.append(("description", f"expected a string, got {description!r}"))
        description = ""
    base: dict[str, Any] | None = None
    scenario_path = FsPath(folder)
    raw_scenario = data.get("scenario")
    if not isinstance(raw_scenario, str) or not raw_scenario:
        problems.append(("scenario", "missing; expected the path of a scenario file (relative to the sweep file)"
                         if raw_scenario is None else f"expected a file path (a string), got {raw_scenario!r}"))
    else:
        scenario_path = FsPath(folder) / raw_scenario
        if not scenario_path.is_file():
            problems.append(("scenario", f"no such file: {scenario_path}"))
        else:
            base = _read_toml(scenario_path, problems)
    seeds = _parse_seeds(data.get("seeds"), problems)
    batch = data.get("batch")
    if batch is not None and (not _is_int(batch) or batch < 1):
        problems.append(("batch", f"expected an integer >= 1, got {batch!r}"))
        batch = None
    metrics = _parse_metrics(data.get("metrics"), problems)
    grid = _parse_grid(data.get("grid"), problems)
    cells = _parse_cells(data.get("cells"), problems)
    populations = _parse_populations(data.get("populations"), problems)
    if problems or base is None:
        raise InputError(problems, source)
    if batch is not None:
        base = merged_tables(base, {"sim": {"batch": batch}})
    expanded = _expand(grid, cells)
    keys = tuple(dict.fromkeys(k for c in expanded for k in c.values))
    key_types = {k: value_type([c.values.get(k) for c in expanded]) for k in keys}
    spec = SweepSpec(source=source, scenario_path=scenario_path, base=base, seeds=seeds, batch=batch,
                     metrics=metrics, keys=keys, key_types=key_types, cells=tuple(expanded), populations=populations,
                     strategies={}, group={}, description=description)
    strategies, group = _check_scenarios(spec, problems)
    if problems:
        raise InputError(problems, source)
    return dataclasses.replace(spec, strategies=strategies, group=group)


def is_number_type(kind: str) -> bool:
    """Whether a column type is plotted as a number (int64 or float64)."""
    return kind in ("int64", "float64")


def finite(value: Any) -> bool:
    """Whether ``value`` is a finite int or float (not a bool)."""
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
