"""MkDocs hooks generating the reference pages of the sharewalk site from the code.

Nothing here is committed as Markdown: at every build (``mkdocs build --strict``,
``mkdocs serve``) :func:`on_config` imports sharewalk and writes, in memory,

* a page per strategy (:data:`sharewalk.control.registry.STRATEGIES` and the group's
  :data:`sharewalk.group.scenario.GROUP_STRATEGIES`) and per walker model, and pages for
  the users, ``[sim]``, ``[path]``/``[map]``, ``[localization]``, ``[faults]`` and the group
  sections: every key with its thesis symbol, unit, default, plausible range and source,
  from the same rows as ``sharewalk params`` (:func:`sharewalk.sim.keys.describe_keys` over
  :func:`sharewalk.sim.keys.parameter_groups` and
  :func:`sharewalk.group.scenario.group_parameter_groups`). A group of keys that no page
  takes is an error, so a new section cannot go undocumented;
* the experiments (:data:`sharewalk.experiments.EXPERIMENTS`), the command line (the
  ``--help`` of every subcommand) and the API reference (a mkdocstrings directive per name
  of each public package's ``__all__``);

then :func:`on_files` adds them to the site and the generated pages are appended to their
section of the ``nav`` of ``mkdocs.yml``.
"""

from __future__ import annotations

import contextlib
import dataclasses
import importlib
import inspect
import io
import math
import os
import re
import sys
import typing
from collections.abc import Iterable, Iterator
from pathlib import Path as FsPath
from typing import Any

from mkdocs.structure.files import File, Files


def _load_sibling(name: str) -> Any:
    """A module next to this file, loaded without putting docs/ on ``sys.path``."""
    import importlib.util

    spec = importlib.util.spec_from_file_location(f"sharewalk_docs_{name}", FsPath(__file__).with_name(f"{name}.py"))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


rst_to_markdown = _load_sibling("griffe_roles").rst_to_markdown

#: The public packages of the API reference, in the order of the nav.
API_PACKAGES = ("sharewalk", "sharewalk.geometry", "sharewalk.models", "sharewalk.control", "sharewalk.users",
                "sharewalk.sim", "sharewalk.metrics", "sharewalk.localization", "sharewalk.planning", "sharewalk.group",
                "sharewalk.testing", "sharewalk.contract", "sharewalk.envs",
                "sharewalk.prediction", "sharewalk.people", "sharewalk.runtime", "sharewalk.ros", "sharewalk.live",
                "sharewalk.tablet")

#: Generated pages of the last configuration: src_uri -> Markdown.
PAGES: dict[str, str] = {}


# ---------------------------------------------------------------- text helpers
def summary(obj: Any) -> str:
    """The first paragraph of the docstring of ``obj``, on one line, as Markdown."""
    doc = inspect.getdoc(obj) or ""
    return " ".join(rst_to_markdown(doc.split("\n\n", 1)[0]).split())


def paragraphs(obj: Any) -> str:
    """The docstring of ``obj`` as Markdown, up to its first numpy section."""
    doc = inspect.getdoc(obj) or ""
    doc = re.split(r"\n[A-Z][a-z]+( [a-z]+)?\n-{3,}\n", "\n" + doc, maxsplit=1)[0].strip()
    return rst_to_markdown(doc)


def cell(text: Any) -> str:
    """Text in a table cell: Markdown's specials escaped, code spans (single or double
    backticks) kept."""
    out = str(text).replace("\\", "\\\\").replace("|", "\\|").replace("\n", " ")
    parts = re.split(r"(``[^`]+``|`[^`]+`)", out)
    for i in range(0, len(parts), 2):  # outside code spans
        parts[i] = re.sub(r"([*_\[\]`])", r"\\\1", parts[i]).replace("<", "&lt;").replace(">", "&gt;")
    return "".join(parts)


def code(text: Any) -> str:
    """``text`` as a code span (empty for an empty text)."""
    text = str(text)
    if not text:
        return ""
    fence = "``" if "`" in text else "`"
    return f"{fence}{text}{fence}" if fence == "`" else f"{fence} {text} {fence}"


def number(v: float) -> str:
    if isinstance(v, float) and v.is_integer() and abs(v) < 1e15:
        return f"{v:.1f}"
    return f"{v:.6g}"


def toml_value(v: Any, exact: bool = True) -> str | None:
    """A default as TOML (``None`` for no value: the key is unset); ``exact=False``
    rounds floats to 6 significant digits (tables), else they read back the same."""
    if v is None:
        return None
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        out = repr(float(f"{v:.12g}")) if exact else number(v)  # 12 digits: 60 deg, not 59.99999999999999
        return out if any(c in out for c in ".en") else out + ".0"
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, (list, tuple)):
        items = [toml_value(x, exact) for x in v]
        return "[" + ", ".join("nan" if x is None else x for x in items) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{k} = {toml_value(x, exact)}" for k, x in v.items()) + " }"
    return toml_value(str(v), exact)


def shown_default(v: Any) -> str:
    out = toml_value(v, exact=False)
    return "unset" if out is None else code(out)


# ---------------------------------------------------------------- key tables
def key_rows(cls: type, defaults: dict[str, Any] | None = None) -> list[dict[str, Any]]:
    """The ``sharewalk params`` rows of ``cls`` (defaults replaced by ``defaults``, config keys)."""
    from sharewalk.sim.keys import describe_keys

    rows = describe_keys(cls)
    if defaults:
        rows = [{**r, "default": defaults.get(r["key"], r["default"])} for r in rows]
    return rows


def key_table(cls: type, defaults: dict[str, Any] | None = None) -> str:
    """A Markdown table of every scenario key of the parameter class ``cls``."""
    return rows_table(key_rows(cls, defaults))


def rows_table(rows: list[dict[str, Any]]) -> str:
    """A Markdown table of ``sharewalk params`` rows."""
    if not rows:
        return "No keys.\n"
    out = ["| thesis symbol | key | unit | default | plausible range | equation / source | description |",
           "|---|---|---|---|---|---|---|"]
    for r in rows:
        rng = r["range"]["text"] if r.get("range") else "–"
        out.append("| " + " | ".join((code(r["symbol"]), code(r["key"]), cell(r["unit"]), shown_default(r["default"]),
                                      code(rng) if r.get("range") else rng, cell(r["source"]), cell(r["doc"]))) + " |")
    return "\n".join(out) + "\n"


def toml_example(table: str, rows: list[dict[str, Any]], first: Iterable[str] = (), parent: Iterable[str] = ()) -> str:
    """The defaults as a TOML table (unset keys commented out) after the ``first`` lines;
    ``parent`` lines go in the parent table of a nested one (``[user] model = ...`` before
    ``[user.haptic]``)."""
    parent = list(parent)
    lines = ([f"[{table.rsplit('.', 1)[0]}]", *parent] if parent else []) + [f"[{table}]", *first]
    for r in rows:
        v = toml_value(r["default"])
        lines.append(f"{r['key']} = {v}" if v is not None else f"# {r['key']} = ...  (unset by default)")
    return "```toml\n" + "\n".join(lines) + "\n```\n"


def selector_values(selector: str) -> dict[str, str]:
    """``strategy = "x", law = "y"`` -> ``{"strategy": "x", "law": "y"}``."""
    return dict(re.findall(r'(\w+) = "([^"]+)"', selector))


def nested(cls: type) -> list[str]:
    hints = typing.get_type_hints(cls)
    return [f.name for f in dataclasses.fields(cls) if dataclasses.is_dataclass(hints[f.name])]


# ---------------------------------------------------------------- API names
def canonical(package: str, name: str) -> str:
    """The dotted path where the public ``package.name`` is defined (for mkdocstrings)."""
    module = importlib.import_module(package)
    obj = getattr(module, name)
    mod, qual = getattr(obj, "__module__", None), getattr(obj, "__qualname__", None)
    if isinstance(mod, str) and isinstance(qual, str) and mod in sys.modules:
        target: Any = sys.modules[mod]
        for part in qual.split("."):
            target = getattr(target, part, None)
        if target is obj:
            return f"{mod}.{qual}"
    # data: the module of the package that assigns it
    for mod_name, m in sorted(sys.modules.items()):
        if (mod_name == package or mod_name.startswith(package + ".")) and vars(m).get(name) is obj:
            source = inspect.getsource(m)
            if re.search(rf"^{re.escape(name)}\s*(:[^=\n]+)?=", source, re.M):
                return f"{mod_name}.{name}"
    raise LookupError(f"cannot find where {package}.{name} is defined")


def public_names(package: str) -> list[str]:
    module = importlib.import_module(package)
    names = getattr(module, "__all__", None)
    if names is None:  # the module's own public classes and functions
        names = [n for n, v in vars(module).items() if not n.startswith("_") and getattr(v, "__module__", None) == package
                 and (inspect.isclass(v) or inspect.isfunction(v))]
    return list(names)


# ---------------------------------------------------------------- pages
class Site:
    """Every generated page, and the nav entries of the generated sections."""

    def __init__(self) -> None:
        self.pages: dict[str, str] = {}
        self.sections: dict[str, list[tuple[str, str]]] = {}  # index page -> [(title, page)]
        self.api_paths: set[str] = set()

    def add(self, uri: str, text: str, section: str | None = None, title: str | None = None) -> None:
        self.pages[uri] = text
        if section is not None:
            self.sections.setdefault(section, []).append((title or uri, uri))

    def api_link(self, cls: type) -> str:
        """A cross-reference to the API page of ``cls`` when it is there, else its path in code."""
        path = f"{cls.__module__}.{cls.__qualname__}"
        return f"[`{cls.__name__}`][{path}]" if path in self.api_paths else code(path)


STRATEGIES_INDEX = "reference/strategies/index.md"
WALKERS_INDEX = "reference/walkers/index.md"
KEYS_INDEX = "reference/keys/index.md"
API_INDEX = "api/index.md"


def generate() -> Site:
    site = Site()
    api_pages(site)
    groups = route_groups()
    strategy_pages(site, groups.pop("controller"))
    walker_pages(site, groups.pop("vehicle"))
    key_pages(site, groups)
    experiments_page(site)
    cli_page(site)
    return site


def route_groups() -> dict[str, list[tuple[str, str, type, bool]]]:
    """Every ``(section, selector, class, group scenario?)`` group of keys, by the page that
    documents it; an unknown section is an error (it would go undocumented)."""
    from sharewalk.group.scenario import group_parameter_groups
    from sharewalk.sim.keys import parameter_groups

    pages = {"controller": [], "vehicle": [], "sim": [], "path-and-map": [], "users": [], "localization": [],
             "faults": [], "replanning": [], "group": []}
    for is_group, groups in ((False, parameter_groups()), (True, group_parameter_groups())):
        for section, selector, cls in groups:
            top = section.split(".")[0]
            if top == "controller":
                page = "controller"
            elif is_group:
                page = "users" if top == "user" else "group"
            elif top in ("path", "map"):
                page = "path-and-map"
            elif top == "user":
                page = "users"
            elif top in pages:
                page = top
            else:
                raise ValueError(f"docs/hooks.py: no page documents the scenario section [{section}] ({selector}); "
                                 "add it to route_groups()")
            pages[page].append((section, selector, cls, is_group))
    return pages


def heading_of(section: str, selector: str) -> str:
    return f"`[{section}]`" + (f" {code(selector)}" if selector else "")


def strategy_metrics(spec: Any) -> tuple[list[str], dict[str, tuple[str, ...]], list[str], list[str], type]:
    """(devices, step metric keys by accumulator, device metric keys, actuators, controller class)
    of a registered strategy, from a controller built on a straight path."""
    from sharewalk.devices import SIMULATED_DEVICES, device_metric_names
    from sharewalk.geometry import Path
    from sharewalk.metrics.core import step_metric_classes

    controller = spec.build(Path.from_waypoints([(0.0, 0.0), (10.0, 0.0)]))
    classes = step_metric_classes()
    steps = {n: tuple(classes[n].keys) for n in controller.step_metrics}
    devices = [n for n in (*controller.actuators, *controller.cues) if n in SIMULATED_DEVICES]
    device_keys = []
    for n in devices:
        names = device_metric_names(n)
        device_keys += [v for v in dataclasses.astuple(names) if isinstance(v, str)]
    return devices, steps, device_keys, list(controller.actuators) + list(controller.cues), type(controller)


def strategy_pages(site: Site, groups: list[tuple[str, str, type, bool]]) -> None:
    from sharewalk.control.registry import STRATEGIES
    from sharewalk.group.scenario import GROUP_STRATEGIES
    from sharewalk.metrics.core import CORE_METRIC_KEYS

    by_name: dict[str, list[tuple[str, str, type, bool]]] = {}
    for g in groups:
        name = selector_values(g[1]).get("strategy")
        if name is None or (name not in STRATEGIES and name not in GROUP_STRATEGIES):
            raise ValueError(f"docs/hooks.py: [controller] group {g[1]!r} names no registered strategy")
        by_name.setdefault(name, []).append(g)
    index = ["# Strategies", "",
             "Every `[controller] strategy` of a scenario file, generated from the strategy registry "
             "(`sharewalk.control.registry.STRATEGIES`) and the group strategies "
             "(`sharewalk.group.scenario.GROUP_STRATEGIES`). Each page maps the thesis symbols to their keys.", "",
             "| `strategy` | what it is | thesis | runs on |", "|---|---|---|---|"]
    for name, spec in STRATEGIES.items():
        devices, steps, device_keys, commands, cls = strategy_metrics(spec)
        walkers = ", ".join(f"[`{v}`](../walkers/{v}.md)" for v in spec.vehicles)
        index.append(f"| [`{name}`]({name}.md) | {cell(spec.title)} | {cell(spec.source)} | {walkers} |")
        lines = [f"# `{name}`", "", f"{spec.title[0].upper()}{spec.title[1:]}.", "", paragraphs(cls), "",
                 "| | |", "|---|---|",
                 f"| scenario | `[controller] strategy = \"{name}\"` |",
                 f"| thesis | {cell(spec.source) or '–'} |",
                 f"| runs on | {walkers} (`[vehicle] model`) |",
                 f"| controller | {site.api_link(cls)} |"]
        if spec.selector:
            variants = ", ".join(code(f'"{v}"') + (" (default)" if v == spec.default_variant else "")
                                 for v in spec.variants())
            lines.append(f"| variants | `{spec.selector}` = {variants} |")
        if spec.needs:
            lines.append("| walker geometry used | " + ", ".join(code(n) for n in spec.needs) + " |")
        lines.append("| commands | " + (", ".join(code(c) for c in commands) or "none: the user alone") + " |")
        lines += ["", "## Metrics", "",
                  "The [core metrics](index.md#core-metrics)" + (", plus:" if steps or device_keys else " only."), ""]
        for acc, keys in steps.items():
            lines.append(f"* per-step `{acc}` metrics: " + ", ".join(code(k) for k in keys))
        for dev in devices:
            from sharewalk.devices import device_metric_names

            keys = [v for v in dataclasses.astuple(device_metric_names(dev)) if isinstance(v, str)]
            lines.append(f"* the `{dev}` device: " + ", ".join(code(k) for k in keys))
        lines += ["", "## Parameters", ""]
        for section, selector, pcls, _ in by_name.pop(name, []):
            variant = selector_values(selector).get(spec.selector or "")
            if variant is not None:
                lines += [f"### `{spec.selector} = \"{variant}\"`", ""]
            lines += [f"From {site.api_link(pcls)}.", "", key_table(pcls), "Defaults, as a scenario table:", "",
                      toml_example(section, key_rows(pcls), [f'strategy = "{name}"']
                                   + ([f'{spec.selector} = "{variant}"'] if variant is not None else [])), ""]
        site.add(f"reference/strategies/{name}.md", "\n".join(lines), STRATEGIES_INDEX, name)
    for name, pcls in GROUP_STRATEGIES.items():
        from sharewalk.group.controller import SocialForceController

        index.append(f"| [`{name}`]({name}.md) | {cell(summary(pcls))} | chapter 9 | "
                     "[`acceleration`](../walkers/acceleration.md) (group scenarios) |")
        lines = [f"# `{name}` (groups)", "", paragraphs(SocialForceController), "",
                 "| | |", "|---|---|",
                 f"| scenario | `[controller] strategy = \"{name}\"` of a [group scenario](../../group-scenarios.md) |",
                 "| thesis | chapter 9 (§9.4-§9.8) |",
                 "| runs on | [`acceleration`](../walkers/acceleration.md), every walker of the group |",
                 f"| controller | {site.api_link(SocialForceController)} |", "",
                 "## Metrics", "", "The group metrics of the [group scenarios](../../group-scenarios.md#metrics).", "",
                 "## Parameters", ""]
        for section, _selector, gcls, _ in by_name.pop(name, []):
            lines += [f"From {site.api_link(gcls)}; the forces, cohesion and limit cycles it uses are on the "
                      "[group keys](../keys/group.md) page.", "", key_table(gcls), "Defaults, as a scenario table:", "",
                      toml_example(section, key_rows(gcls), [f'strategy = "{name}"']), ""]
        site.add(f"reference/strategies/{name}.md", "\n".join(lines), STRATEGIES_INDEX, f"{name} (groups)")
    if by_name:
        raise ValueError(f"docs/hooks.py: undocumented [controller] groups {sorted(by_name)}")
    index += ["", "## Core metrics", "",
              "Every single-walker run reports these (`sharewalk.metrics.CORE_METRIC_KEYS`); a strategy's page lists "
              "what it adds, and an estimator or `[faults]` add theirs "
              "([localization](../keys/localization.md), [faults](../keys/faults.md)).", "",
              ", ".join(code(k) for k in CORE_METRIC_KEYS), ""]
    site.add(STRATEGIES_INDEX, "\n".join(index))


def walker_pages(site: Site, groups: list[tuple[str, str, type, bool]]) -> None:
    from sharewalk.control.registry import STRATEGIES
    from sharewalk.models.acceleration import AccelerationWalker
    from sharewalk.models.walkers import WALKERS

    shared = [g for g in groups if not g[1]]
    own: dict[str, list[tuple[str, str, type, bool]]] = {}
    for g in groups:
        if g[1]:
            model = selector_values(g[1]).get("model")
            if model not in WALKERS:
                raise ValueError(f"docs/hooks.py: [vehicle] group {g[1]!r} names no walker model")
            own.setdefault(model, []).append(g)
    index = ["# Walkers", "",
             "The walker models (plants) of `[vehicle] model`, from `sharewalk.models.WALKERS`, and the walker of "
             "the group scenarios. Every walker has the [geometry keys](#geometry-keys).", "",
             "| `model` | what it is | strategies |", "|---|---|---|"]
    for name, cls in WALKERS.items():
        strategies = [s for s, spec in STRATEGIES.items() if name in spec.vehicles]
        links = ", ".join(f"[`{s}`](../strategies/{s}.md)" for s in strategies)
        index.append(f"| [`{name}`]({name}.md) | {cell(summary(cls))} | {links} |")
        lines = [f"# `{name}` walker", "", paragraphs(cls), "", "| | |", "|---|---|",
                 f"| scenario | `[vehicle] model = \"{name}\"` |", f"| plant | {site.api_link(cls)} |",
                 f"| strategies | {links} |",
                 "| motor commands | " + (", ".join(code(c) for c in cls.motor_commands) or "none") + " |", "",
                 "## Geometry keys", "", "Shared by every walker model.", ""]
        for section, _sel, gcls, _ in shared:
            lines += [f"`[{section}]`, from {site.api_link(gcls)}.", "", key_table(gcls), ""]
        hw = own.pop(name, [])
        if hw:
            lines += ["## Hardware keys", ""]
            for section, _sel, gcls, _ in hw:
                lines += [f"### `[{section}]`", "", f"From {site.api_link(gcls)}.", "", key_table(gcls),
                          "Defaults, as a scenario table:", "",
                          toml_example(section, key_rows(gcls), [f'model = "{name}"'] if section == "vehicle" else [],
                                       [f'model = "{name}"'] if section != "vehicle" else []),
                          ""]
        else:
            lines += ["This model has no hardware keys of its own.", ""]
        site.add(f"reference/walkers/{name}.md", "\n".join(lines), WALKERS_INDEX, name)
    if own:
        raise ValueError(f"docs/hooks.py: undocumented [vehicle] groups {sorted(own)}")
    name = AccelerationWalker.name
    module = sys.modules[AccelerationWalker.__module__]
    index.append(f"| [`{name}`]({name}.md) | {cell(summary(AccelerationWalker))} (group scenarios) | "
                 "[`social_force`](../strategies/social_force.md) |")
    lines = [f"# `{name}` walker (groups)", "", paragraphs(AccelerationWalker), "", paragraphs(module), "",
             "| | |", "|---|---|",
             "| scenario | every `[[walkers]]` table of a [group scenario](../../group-scenarios.md) |",
             f"| plant | {site.api_link(AccelerationWalker)} |",
             "| strategies | [`social_force`](../strategies/social_force.md) |",
             "| commands | " + ", ".join(code(c) for c in AccelerationWalker.actuators) + " |", "",
             "It has no `[vehicle]` keys (group scenarios refuse `[vehicle]`): each walker has the default geometry "
             "and the users that push it are set by the [group users](../keys/users.md#group-scenarios) keys.", ""]
    site.add(f"reference/walkers/{name}.md", "\n".join(lines), WALKERS_INDEX, f"{name} (groups)")
    index += ["", "## Geometry keys", ""]
    for section, _sel, gcls, _ in shared:
        index += [f"`[{section}]`, from {site.api_link(gcls)}.", "", key_table(gcls), ""]
    site.add(WALKERS_INDEX, "\n".join(index))


KEY_PAGES = {
    "sim": ("`[sim]`", "The simulation settings of a single-walker scenario (a group scenario's `[sim]` is on the "
            "[group keys](group.md) page)."),
    "path-and-map": ("`[path]` and `[map]`", "The path the walker follows, given by waypoints or planned on a map."),
    "users": ("Users", "The simulated people: `[user] model` (how they steer), `[user.speed] profile` (how fast "
              "they walk), and the users of group scenarios."),
    "localization": ("`[localization]`", "What pose the controller sees: the truth (`model = \"truth\"`, the "
                     "default), wheel odometry or the odometry corrected by a landmark EKF. The EKF needs landmarks: "
                     "`landmarks`, `landmark_spacing_m`, `landmark_grid_m` or a `[map]` with `[[landmarks]]` tables."),
    "faults": ("`[faults]`", "Sensor and actuator faults injected in a run (`sharewalk.sim.faults`)."),
    "replanning": ("`[replanning]`", "Re-planning the path around the people the walker predicts (thesis §3.3): "
                   "with `[[obstacles_moving]]` or `[pedestrians]` in a single-walker scenario (their keys are those "
                   "of a [group scenario](../../group-scenarios.md)), one walker (`sim.batch = 1`)."),
    "group": ("Group scenario keys", "The sections of a [group scenario](../../group-scenarios.md) (thesis "
              "chapter 9); the `[controller]` keys are on the [`social_force`](../strategies/social_force.md) page "
              "and the `[user]` keys on the [users](users.md#group-scenarios) page."),
}


#: Modules whose docstring a key page shows after its introduction (what the section adds to the metrics...).
KEY_PAGE_MODULES = {"localization": ("Metrics", "sharewalk.metrics.estimation"),
                    "replanning": ("How it works", "sharewalk.planning.reactive"),
                    "faults": ("Faults", "sharewalk.sim.faults")}


def key_pages(site: Site, groups: dict[str, list[tuple[str, str, type, bool]]]) -> None:
    """The pages of the sections besides ``[controller]`` and ``[vehicle]``; the classes of
    one section and selector (``[sim]``: the run options and the loop's settings) share a
    heading and a table."""
    import itertools

    index = ["# Scenario keys", "",
             "Every key of a scenario file, with its default, unit, plausible range and thesis source, as "
             "`sharewalk params` lists them (this site and the command share one source: the parameter "
             "dataclasses). Angles are in degrees in files, under keys ending in `_deg` (`_dps` for degrees per "
             "second); every other unit is SI. A value outside the plausible range is an input error.", "",
             "| section | page |", "|---|---|"]
    for page, entries in groups.items():
        title, intro = KEY_PAGES[page]
        lines = [f"# {title}", "", intro, ""]
        if page in KEY_PAGE_MODULES:
            heading, module = KEY_PAGE_MODULES[page]
            lines += [f"## {heading}", "", paragraphs(importlib.import_module(module)), ""]
        group_heading = False
        for (section, selector, is_group), same in itertools.groupby(entries, key=lambda g: (g[0], g[1], g[3])):
            classes = [g[2] for g in same]
            if page == "users" and is_group and not group_heading:
                lines += ["## Group scenarios", "", "The `[user]` table of a [group scenario](../../group-scenarios.md)"
                          ": every walker's user (`[[walkers]] user = \"cooperative\"` or `\"uncooperative\"`).", ""]
                group_heading = True
            sel = selector_values(selector)
            head = heading_of(section, "" if is_group else selector)
            lines += [f"## {head}" if not group_heading else f"### {head}", ""]
            for cls in classes:
                lines += [paragraphs(cls), ""]
            lines += ["From " + " and ".join(site.api_link(cls) for cls in classes) + ".", ""]
            rows = [r for cls in classes for r in key_rows(cls)]
            lines += [rows_table(rows), ""]
            sub = [n for cls in classes for n in nested(cls)]
            if sub:
                lines += ["Nested tables: " + ", ".join(code(f"[{section}.{n}]") for n in sub) + " (below).", ""]
            if rows:
                # the selector of a nested table is a key of its parent ([user] model), or its own ([user.speed] profile)
                chosen = {} if is_group else sel
                up = "." in section and "model" in chosen
                first = [f'{k} = "{v}"' for k, v in chosen.items()]
                lines += ["Defaults, as a scenario table:", "",
                          toml_example(section, rows, [] if up else first, first if up else []), ""]
            index.append(f"| {head}{' of a group scenario' if is_group else ''} | [{title}]({page}.md) |")
        site.add(f"reference/keys/{page}.md", "\n".join(lines), KEYS_INDEX, title.replace("`", ""))
    index += ["", "The [strategies](../strategies/index.md) have the `[controller]` keys and the "
              "[walkers](../walkers/index.md) the `[vehicle]` keys.", ""]
    site.add(KEYS_INDEX, "\n".join(index))


def experiments_page(site: Site) -> None:
    from sharewalk.experiments import EXPERIMENTS
    from sharewalk.sim.config import config_values

    lines = ["# Experiments", "",
             "Named experiments reproducing the thesis's tables and figures (`sharewalk.experiments.EXPERIMENTS`). "
             "Run one with `sharewalk experiment NAME [--runs N] [--seed S] [--out DIR] [--json]`, and change an "
             "option's keys with `--set OPTION.KEY=VALUE` (e.g. `--set user.sigma_radps=0.2`).", "",
             "| name | reproduces | default runs | options (`--set`) |", "|---|---|---|---|"]
    for e in EXPERIMENTS.values():
        lines.append(f"| [`{e.name}`](#{e.name}) | {cell(e.reproduces)} | {e.default_runs} | "
                     + (", ".join(code(o) for o in e.options) or "–") + " |")
    for e in EXPERIMENTS.values():
        lines += ["", f"## `{e.name}` {{ #{e.name} }}", "", f"{cell(e.title)}.", "",
                  f"Reproduces {cell(e.reproduces)}; {e.default_runs} runs by default.", ""]
        doc = paragraphs(e.run)
        if doc:
            lines += [doc, ""]
        for option, default in e.defaults().items():
            cls = type(default)
            lines += [f"### `{option}` option of `{e.name}`", "", f"`--set {option}.KEY=VALUE`, the keys of "
                      f"{site.api_link(cls)} (the defaults of this experiment):", "",
                      key_table(cls, config_values(default)), ""]
    site.add("experiments.md", "\n".join(lines) + "\n")


@contextlib.contextmanager
def _columns(n: int) -> Iterator[None]:
    old = os.environ.get("COLUMNS")
    os.environ["COLUMNS"] = str(n)
    try:
        yield
    finally:
        if old is None:
            os.environ.pop("COLUMNS", None)
        else:
            os.environ["COLUMNS"] = old


def cli_page(site: Site) -> None:
    import argparse

    from sharewalk import cli

    with _columns(100):
        parser = cli._parser()
        sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
        lines = ["# Command line", "",
                 "The `--help` of `sharewalk` and of each subcommand (generated from the command's parser). Exit "
                 "status: 0 on success, 2 on invalid input (the message names the file, the key path such as "
                 "`controller.kappa` and what was expected), 1 on an internal error.", "",
                 "## `sharewalk`", "", "```text", parser.format_help().rstrip(), "```"]
        helps = {a.dest: a.help for a in sub._choices_actions}
        for name, p in sub.choices.items():
            what = f"{helps[name][0].upper()}{helps[name][1:]}." if helps.get(name) else ""
            lines += ["", f"## `sharewalk {name}`", "", cell(what), "", "```text", p.format_help().rstrip(), "```"]
    site.add("cli.md", "\n".join(lines) + "\n")


def api_pages(site: Site) -> None:
    """A page per public package: a mkdocstrings directive per name of its ``__all__``.

    A name several packages export (``sharewalk.Result`` is ``sharewalk.sim.Result``) is
    documented once, on the page of the package that defines it (the longest package
    prefix of its defining module), and linked from the others."""
    index = ["# API reference", "",
             "The public names of each package (its `__all__`), from their numpy-style docstrings. Import them "
             "from the package: `from sharewalk.geometry import Path`.", "", "| package | what it is |", "|---|---|"]
    names = {package: [(n, canonical(package, n)) for n in public_names(package)] for package in API_PACKAGES}
    owner: dict[str, str] = {}
    for entries in names.values():
        for _n, path in entries:
            listed = [p for p, e in names.items() if any(q == path for _, q in e)]
            inside = [p for p in listed if path.startswith(p + ".")]
            owner.setdefault(path, max(inside, key=len) if inside else listed[0])
    site.api_paths.update(owner)
    for package, entries in names.items():
        module = importlib.import_module(package)
        lines = [f"# `{package}`", "", paragraphs(module), ""]
        if hasattr(module, "__all__"):
            lines += ["Public names: " + ", ".join(f"[`{n}`][{path}]" for n, path in entries) + ".", ""]
        elsewhere = [(n, path) for n, path in entries if owner[path] != package]
        if elsewhere:
            lines += ["Documented with the package that defines them: "
                      + ", ".join(f"[`{n}`][{path}] (`{owner[path]}`)" for n, path in elsewhere) + ".", ""]
        for _n, path in entries:
            if owner[path] == package:
                lines += [f"::: {path}", ""]
        index.append(f"| [`{package}`]({package}.md) | {cell(summary(module))} |")
        site.add(f"api/{package}.md", "\n".join(lines), API_INDEX, package)
    site.add(API_INDEX, "\n".join(index) + "\n")


# ---------------------------------------------------------------- mkdocs hooks
def _expand(nav: Any, sections: dict[str, list[tuple[str, str]]]) -> Any:
    """The nav with each generated index page followed by its generated pages."""
    if isinstance(nav, list):
        return [_expand(item, sections) for item in nav]
    if isinstance(nav, dict):
        out = {}
        for title, value in nav.items():
            if isinstance(value, str) and value in sections:
                value = [value, *({t: uri} for t, uri in sections[value])]
            out[title] = _expand(value, sections)
        return out
    return nav


def on_config(config: Any) -> Any:
    site = generate()
    PAGES.clear()
    PAGES.update(site.pages)
    if config.nav:
        config.nav = _expand(config.nav, site.sections)
    return config


def on_files(files: Files, config: Any) -> Files:
    for uri, text in PAGES.items():
        files.append(File.generated(config, uri, content=text))
    return files


def main() -> None:  # pragma: no cover - a debugging aid: print the generated pages
    site = generate()
    out = io.StringIO()
    for uri, text in site.pages.items():
        out.write(f"==== {uri}\n{text}\n")
    sys.stdout.write(out.getvalue())


if __name__ == "__main__":  # pragma: no cover
    main()
