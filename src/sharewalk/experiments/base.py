"""Named experiments: batches of simulations that reproduce a table or figure of the thesis.

An experiment is a function ``run(runs, seed, progress) -> ExperimentResult`` registered
under a name with the columns of its table. Its result holds a table (rows of plain
values), a JSON summary (with the thesis's reference values where there are some) and
figure builders; :func:`write_experiment` writes ``table.csv``, ``table.md``,
``summary.json``, ``table.parquet`` (with pyarrow) and the figures as PNG.

**Columns** are snake_case names that end in their unit (:data:`UNIT_SUFFIXES`: ``_m``,
``_s``, ``_deg``, ``_mps``, ``_radps``, ``_hz``, ``_percent``...; a standard deviation
puts the unit last too, ``braking_time_std_s``; unitless names have no suffix,
``braking_actions``, ``braking_actions_std``), keeping the thesis's symbols
(``theta_q2_deg``, ``l_o_m``, ``mean_abs_l_y_m``). :func:`column_unit` derives each
column's unit from its name, in this one place; an experiment may override it per column
(``ExperimentResult.units``).

**Progress**: an experiment receives a :class:`Progress` (keyword ``progress``). It
declares the walker-runs it will simulate (:meth:`Progress.expect`) before the work, as
soon as their number is known, and passes :meth:`Progress.simulation` of each batch as
the ``progress=`` of :func:`~sharewalk.sim.simulate_walkers` or
:func:`~sharewalk.group.sim.simulate_group`. :func:`run_experiment` reports
``(done, total)`` walker-runs to its caller; without a caller, a no-op :class:`Progress`
costs nothing.

An experiment may expose **options**: named parameter dataclasses (for example its
simulated user), each with the default instance the experiment uses. They are changed
with ``settings``, the scenario file's keys (``turn_rate_dps``, nested tables as dicts),
checked like a scenario file's (:func:`build_options`); on the command line,
``sharewalk experiment NAME --set user.haptic.turn_rate_dps=30``. The experiment receives
them as keyword arguments of ``run`` and reports what it used in its summary
(``options``).
"""

from __future__ import annotations

import csv
import json
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path as FsPath
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # figures are drawn on demand: listing or running an experiment loads no matplotlib
    from matplotlib.figure import Figure

from ..errors import InputError

#: Unit of a column by the last ``_``-separated part of its name (:func:`column_unit`).
UNIT_SUFFIXES = {"m": "m", "s": "s", "deg": "deg", "rad": "rad", "mps": "m/s", "mps2": "m/s^2", "radps": "rad/s",
                 "dps": "deg/s", "hz": "Hz", "percent": "%", "nm": "N m", "a2": "A^-2"}


def column_unit(name: str) -> str:
    """The unit of the column ``name`` from its suffix (:data:`UNIT_SUFFIXES`):
    ``"braking_time_std_s"`` -> ``"s"``, ``"robot_percent"`` -> ``"%"``; ``""`` for a
    unitless name (``"braking_actions"``)."""
    head, sep, suffix = name.rpartition("_")
    return UNIT_SUFFIXES.get(suffix, "") if sep and head else ""


def std_column(name: str) -> str:
    """The name of the standard deviation of the column ``name``, unit last:
    ``"braking_time_s"`` -> ``"braking_time_std_s"``, ``"braking_actions"`` ->
    ``"braking_actions_std"``."""
    if column_unit(name):
        head, _, suffix = name.rpartition("_")
        return f"{head}_std_{suffix}"
    return name + "_std"


@dataclass
class ExperimentResult:
    """Outcome of an experiment: ``rows`` (the table), ``columns`` (their order),
    ``summary`` (JSON-ready), ``figures`` (name -> callable building a Figure),
    ``animations`` (name -> callable writing an animation to the path it is given, without
    suffix, and returning the file it wrote: MP4 or GIF), ``runs`` (the simulation
    results behind the table, by name, for whoever draws or checks more), ``units``
    (column -> unit string, ``""`` for none): given, it overrides :func:`column_unit`
    for the columns it names; after construction it holds the unit of every column) and
    ``documents`` (file name -> text: further files of its own, e.g. a regenerated table
    of the thesis in Markdown)."""

    name: str
    title: str
    rows: list[dict[str, Any]]
    columns: list[str]
    summary: dict[str, Any] = field(default_factory=dict)
    figures: dict[str, Callable[[], Figure]] = field(default_factory=dict)
    animations: dict[str, Callable[[FsPath], FsPath]] = field(default_factory=dict)
    runs: dict[str, Any] = field(default_factory=dict)
    units: dict[str, str] = field(default_factory=dict)
    documents: dict[str, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.units = {c: self.units.get(c, column_unit(c)) for c in self.columns}


class Progress:
    """Progress of an experiment in walker-runs (one walker simulated over one run).

    ``report(done, total)`` is called whenever either changes; ``Progress()`` (no
    ``report``) is a no-op that keeps no count and gives the simulations no callback.
    """

    def __init__(self, report: Callable[[float, float], None] | None = None) -> None:
        self._report = report
        self.total = 0.0
        self._finished = 0.0  # walker-runs of the simulations that ended
        self._current = 0.0  # walker-runs done by the simulation under way

    @property
    def done(self) -> float:
        """Walker-runs simulated so far."""
        return self._finished + self._current

    def expect(self, runs: float) -> None:
        """Add ``runs`` walker-runs to the total; call it before the work, as soon as the
        sizes are known."""
        if self._report is None:
            return
        self.total += runs
        self._report(self.done, self.total)

    def cancel(self, runs: float) -> None:
        """Take back ``runs`` expected walker-runs that will not run after all (a search
        that stopped early)."""
        if self._report is None:
            return
        self.total -= runs
        self._report(self.done, self.total)

    def simulation(self, walkers: int) -> Callable[[float], None] | None:
        """The ``progress=`` callback of one simulation of ``walkers`` walkers: called with
        the simulated fraction in [0, 1], it advances the count by ``walkers * fraction``
        (``None`` for a no-op Progress: the simulation then reports nothing)."""
        if self._report is None:
            return None
        report = self._report
        seen = [0.0]

        def update(fraction: float) -> None:
            f = min(max(float(fraction), 0.0), 1.0)
            if f <= seen[0]:
                return
            seen[0] = f
            if f >= 1.0:
                self._finished += walkers
                self._current = 0.0
            else:
                self._current = walkers * f
            report(self.done, self.total)

        return update


#: The no-op :class:`Progress` (it keeps no state): the default of every experiment.
NO_PROGRESS = Progress()


@dataclass(frozen=True)
class Experiment:
    name: str
    title: str
    reproduces: str
    run: Callable[..., ExperimentResult]
    default_runs: int
    #: option name -> factory of the default parameter dataclass instance (module docstring)
    options: dict[str, Callable[[], Any]] = field(default_factory=dict)
    #: the columns of its table, in order (known without running it)
    columns: tuple[str, ...] = ()

    def defaults(self) -> dict[str, Any]:
        """The default instance of every option."""
        return {name: make() for name, make in self.options.items()}


EXPERIMENTS: dict[str, Experiment] = {}


def register(name: str, title: str, reproduces: str, default_runs: int,
             options: dict[str, Callable[[], Any]] | None = None, *, columns: Sequence[str]):
    """Decorator registering ``run(runs, seed, progress, **options)`` as the experiment
    ``name`` whose table has ``columns``."""
    def wrap(fn: Callable[..., ExperimentResult]) -> Callable[..., ExperimentResult]:
        EXPERIMENTS[name] = Experiment(name, title, reproduces, fn, default_runs, dict(options or {}), tuple(columns))
        return fn
    return wrap


#: Where the problems of experiment settings are said to come from.
SETTINGS_SOURCE = "--set"


def build_options(exp: Experiment, settings: dict[str, Any] | None) -> dict[str, Any]:
    """The options of ``exp`` with ``settings`` (option name -> config keys) applied to
    their defaults; every problem at once, as an :class:`~sharewalk.errors.InputError`
    whose keys are the dotted ``--set`` keys."""
    from ..sim.config import build_params, config_values, merged

    options = exp.defaults()
    problems: list[tuple[str, str]] = []
    for name, changes in (settings or {}).items():
        if name not in options:
            accepted = sorted(options) if options else "none (this experiment has no options)"
            problems.append((name, f"unknown option of experiment {exp.name!r}; expected one of {accepted}"))
        elif not isinstance(changes, dict):
            problems.append((name, "expected a table of keys (e.g. --set user.sigma_radps=0.2)"))
        else:
            default = options[name]
            built = build_params(type(default), merged(config_values(default), changes), (name,), problems)
            if built is not None:
                options[name] = built
    if problems:
        raise InputError(problems, SETTINGS_SOURCE)
    return options


def run_experiment(name: str, runs: int | None = None, seed: int = 0, settings: dict[str, Any] | None = None,
                   progress: Callable[[float, float], None] | None = None) -> ExperimentResult:
    """Run a registered experiment (``runs`` simulated users or seeds per configuration),
    its options changed by ``settings`` (:func:`build_options`). ``progress(done, total)``
    is called with the walker-runs simulated and expected so far (module docstring)."""
    exp = EXPERIMENTS[name]
    options = build_options(exp, settings)
    start = time.perf_counter()
    tracker = NO_PROGRESS if progress is None else Progress(progress)
    result = exp.run(runs=exp.default_runs if runs is None else runs, seed=seed, progress=tracker, **options)
    if list(result.columns) != list(exp.columns):
        raise RuntimeError(f"experiment {name!r} returned the columns {result.columns}, not the registered "
                           f"{list(exp.columns)}")
    if options:
        from ..sim.config import config_values

        result.summary.setdefault("options", {k: config_values(v) for k, v in options.items()})
    result.summary.setdefault("wall_time_s", time.perf_counter() - start)
    result.summary.setdefault("runs", exp.default_runs if runs is None else runs)
    result.summary.setdefault("seed", seed)
    return result


def _fmt(v: Any) -> str:
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def _cell(text: str) -> str:
    """A Markdown table cell: ``|`` escaped, line breaks as spaces."""
    return text.replace("\\", "\\\\").replace("|", "\\|").replace("\r", " ").replace("\n", " ")


def header_cell(name: str, unit: str) -> str:
    """``name [unit]``, or ``name`` for a unitless column."""
    return f"{name} [{unit}]" if unit else name


def markdown_table(rows: list[dict[str, Any]], columns: list[str], units: dict[str, str] | None = None) -> str:
    """The rows as a Markdown table: header cells ``name [unit]`` (``units``; by default
    :func:`column_unit`), every ``|`` of a cell escaped as ``\\|``."""
    units = units or {}
    header = [_cell(header_cell(c, units.get(c, column_unit(c)))) for c in columns]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(columns)]
    lines += ["| " + " | ".join(_cell(_fmt(r.get(c, ""))) for c in columns) + " |" for r in rows]
    return "\n".join(lines) + "\n"


def write_experiment(result: ExperimentResult, out_dir: str | FsPath) -> list[FsPath]:
    """Write ``table.csv`` (a header row of names, then one of units:
    ``pandas.read_csv(f, header=[0, 1])`` reads both), ``table.md``, ``summary.json``
    (rows by column name, and ``units``), ``table.parquet`` when pyarrow is installed
    (the extra ``data``; typed columns, each field's unit in its metadata under ``unit``),
    one PNG per figure, each animation and each of its ``documents``."""
    from ..io.outputs import json_ready
    from ..io.parquet import have_pyarrow, write_table
    from ..viz.plots import save

    out = FsPath(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    files = [out / "table.csv", out / "table.md", out / "summary.json"]
    units = {c: result.units.get(c, column_unit(c)) for c in result.columns}
    with open(files[0], "w", newline="", encoding="utf-8") as f:
        w = csv.DictWriter(f, fieldnames=result.columns, extrasaction="ignore")
        w.writeheader()
        w.writerow(units)
        w.writerows(result.rows)
    files[1].write_text(f"# {result.title}\n\n" + markdown_table(result.rows, result.columns, units), encoding="utf-8")
    summary = {"experiment": result.name, "title": result.title, "rows": result.rows, "units": units,
               **result.summary}
    files[2].write_text(json.dumps(json_ready(summary), indent=2) + "\n", encoding="utf-8")
    if have_pyarrow():
        files.append(write_table(out / "table.parquet", result.rows, result.columns, units))
    for name, build in result.figures.items():
        path = out / f"{name}.png"
        save(build(), str(path))
        files.append(path)
    for name, write in result.animations.items():
        files.append(write(out / name))
    for name, text in result.documents.items():
        if FsPath(name).name != name:
            raise ValueError(f"documents: expected a plain file name, got {name!r}")
        (out / name).write_text(text, encoding="utf-8")
        files.append(out / name)
    return files
