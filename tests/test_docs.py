"""The documentation site: its tutorials run, its generated pages cover the code, and
``mkdocs build --strict`` succeeds (a broken reference or cross-reference fails it)."""

import importlib.util
import os
import re
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
TUTORIALS = sorted((DOCS / "tutorials").glob("*.py"))

#: The generator imports every package and the tutorials run in processes: seconds each.
pytestmark = pytest.mark.slow


def _env() -> dict[str, str]:
    """A child's environment: headless figures, no bytecode written into the repository."""
    env = dict(os.environ, MPLBACKEND="Agg", PYTHONDONTWRITEBYTECODE="1", NO_MKDOCS_2_WARNING="1")
    env.pop("COLUMNS", None)
    return env


@pytest.fixture(scope="module")
def hooks():
    """docs/hooks.py, imported as mkdocs imports it (without writing bytecode next to it)."""
    spec = importlib.util.spec_from_file_location("sharewalk_docs_hooks", DOCS / "hooks.py")
    module = importlib.util.module_from_spec(spec)
    old = sys.dont_write_bytecode
    sys.dont_write_bytecode = True
    try:
        spec.loader.exec_module(module)
    finally:
        sys.dont_write_bytecode = old
    return module


@pytest.fixture(scope="module")
def site(hooks):
    return hooks.generate()


def _shown_output(page: str) -> str | None:
    """The ```text block after "It prints" on a tutorial page (None if it shows none)."""
    m = re.search(r"It prints[^\n]*\n\n```text\n(.*?)```", page, re.S)
    return m.group(1) if m else None


def test_there_are_tutorials():
    assert {p.stem for p in TUTORIALS} >= {"simulate_scenario", "from_parts", "group"}


@pytest.mark.parametrize("script", TUTORIALS, ids=lambda p: p.stem)
def test_tutorial_runs_and_prints_what_its_page_shows(script, tmp_path):
    out = subprocess.run([sys.executable, str(script)], cwd=tmp_path, env=_env(), capture_output=True, text=True,
                         timeout=300)
    assert out.returncode == 0, out.stderr
    page = (script.with_suffix(".md")).read_text()
    assert f'--8<-- "tutorials/{script.name}"' in page  # the page includes the script itself
    shown = _shown_output(page)
    assert shown is not None, f"{script.with_suffix('.md').name} shows no output"
    assert out.stdout == shown
    if script.stem == "simulate_scenario":
        assert (tmp_path / "trajectory.png").stat().st_size > 0  # written in the working folder


def test_every_strategy_page_lists_every_key_of_its_strategy(site):
    from sharewalk.control.registry import STRATEGIES
    from sharewalk.group.scenario import GROUP_STRATEGIES
    from sharewalk.sim.keys import describe_keys

    classes = {name: list(spec.params.values()) for name, spec in STRATEGIES.items()}
    classes.update({name: [cls] for name, cls in GROUP_STRATEGIES.items()})
    for name, params in classes.items():
        page = site.pages[f"reference/strategies/{name}.md"]
        for cls in params:
            keys = [r["key"] for r in describe_keys(cls)]
            assert keys, cls
            missing = [k for k in keys if f"| `{k}` |" not in page]
            assert not missing, f"strategy {name}: keys {missing} of {cls.__name__} are not documented"
        if name in STRATEGIES:
            for vehicle in STRATEGIES[name].vehicles:
                assert f"(../walkers/{vehicle}.md)" in page


def test_every_scenario_key_is_on_a_page(site):
    from sharewalk.group.scenario import group_parameter_groups
    from sharewalk.sim.keys import describe_keys, parameter_groups

    pages = "\n".join(text for uri, text in site.pages.items() if uri.startswith("reference/"))
    for section, selector, cls in parameter_groups() + group_parameter_groups():
        for row in describe_keys(cls):
            assert f"| `{row['key']}` |" in pages, (section, selector, row["key"])


def test_walker_pages(site):
    from sharewalk.models.walkers import WALKERS

    for name in WALKERS:
        page = site.pages[f"reference/walkers/{name}.md"]
        assert "`axle_length_m`" in page
    assert "`motor_time_constant_s`" in site.pages["reference/walkers/diff_drive.md"]
    assert "`current_limit_a`" in site.pages["reference/walkers/front_steering.md"]
    assert "reference/walkers/acceleration.md" in site.pages


def test_experiment_and_api_pages(site):
    from sharewalk.experiments import EXPERIMENTS

    page = site.pages["experiments.md"]
    for name, e in EXPERIMENTS.items():
        assert f"## `{name}`" in page
        for option in e.options:
            assert f"### `{option}` option of `{name}`" in page
    for package in site.pages["api/index.md"].split("\n"):
        m = re.match(r"\| \[`([\w.]+)`\]", package)
        if m:
            assert f"api/{m.group(1)}.md" in site.pages
    api = site.pages["api/sharewalk.geometry.md"]
    assert "::: sharewalk.geometry.path.Path" in api
    for uri in ("api/sharewalk.group.md", "api/sharewalk.contract.md", "cli.md"):
        assert uri in site.pages
    assert "## `sharewalk run`" in site.pages["cli.md"] and "--no-log" in site.pages["cli.md"]


def test_an_undocumented_section_fails_the_build(hooks, monkeypatch):
    import sharewalk.sim.keys as keys
    from sharewalk.sim.faults import FaultParams

    groups = keys.parameter_groups
    monkeypatch.setattr(keys, "parameter_groups", lambda: groups() + [("new_section", "", FaultParams)])
    with pytest.raises(ValueError, match=r"\[new_section\]"):
        hooks.route_groups()


def test_site_needs_no_network():
    config = yaml.safe_load((ROOT / "mkdocs.yml").read_text())
    assert config["theme"]["font"] is False
    plugins = [p if isinstance(p, str) else next(iter(p)) for p in config["plugins"]]
    assert set(plugins) <= {"search", "mkdocstrings"}
    assets = [str(v) for v in config.get("extra_css", []) + config.get("extra_javascript", [])]
    assert not any(re.match(r"https?://", a) for a in assets)


def test_strict_build(tmp_path):
    from sharewalk.control.registry import STRATEGIES
    from sharewalk.sim.keys import describe_keys

    site = tmp_path / "site"
    start = time.perf_counter()
    out = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(site)], cwd=ROOT,
                         env=_env(), capture_output=True, text=True, timeout=600)
    elapsed = time.perf_counter() - start
    assert out.returncode == 0, out.stderr[-5000:]
    assert "WARNING" not in out.stderr, out.stderr[-5000:]
    print(f"mkdocs build --strict: {elapsed:.1f} s")
    for name, spec in STRATEGIES.items():
        html = (site / "reference" / "strategies" / name / "index.html").read_text()
        for cls in spec.params.values():
            for row in describe_keys(cls):
                assert f"<code>{row['key']}</code>" in html, (name, row["key"])
    api = (site / "api" / "sharewalk.geometry" / "index.html").read_text()
    assert 'id="sharewalk.geometry.path.Path"' in api  # mkdocstrings rendered the class
    for script in TUTORIALS:
        html = (site / "tutorials" / script.stem / "index.html").read_text()
        first = script.read_text().split('"""')[1].splitlines()[0]
        assert first in html, script.name  # the script is included in its page


def _merged(base: dict, changes: dict) -> dict:
    out = dict(base)
    for key, value in changes.items():
        out[key] = _merged(out[key], value) if isinstance(value, dict) and isinstance(out.get(key), dict) else value
    return out


def test_every_example_table_is_a_valid_scenario(site):
    """Each "Defaults, as a scenario table" block, put in a minimal scenario, is accepted."""
    import tomllib

    import sharewalk
    from sharewalk.control.registry import STRATEGIES

    single = {"path": {"waypoints": [[0, 0], [10, 0]]}, "vehicle": {"model": "unicycle", "pose": [0, 0, 0]},
              "user": {"model": "straight"}, "controller": {"strategy": "none"}}
    group = {"group": {"waypoints": [[0, 0], [10, 0]]}, "walkers": [{"pose": [0, 0, 0], "user": "cooperative"},
                                                                       {"pose": [0, 2, 0], "user": "cooperative"}]}
    checked = 0
    for uri, text in site.pages.items():
        for block in re.findall(r"Defaults, as a scenario table:\n\n```toml\n(.*?)```", text, re.S):
            table = tomllib.loads(block)
            if uri in ("reference/keys/group.md", "reference/strategies/social_force.md") or (
                    uri == "reference/keys/users.md" and "speed_gain" in block):
                sharewalk.parse_group_scenario(_merged(group, table))
            else:
                base = single
                strategy = table.get("controller", {}).get("strategy")
                if strategy:
                    base = _merged(base, {"vehicle": {"model": STRATEGIES[strategy].vehicles[0]}})
                model = table.get("vehicle", {}).get("model")
                if model == "front_steering" or str(table.get("user", {}).get("model")).startswith("steer_torque"):
                    base = _merged(base, {"vehicle": {"model": "front_steering"}})
                if table.get("localization", {}).get("model") == "ekf":  # an EKF needs landmarks (its page says so)
                    base = _merged(base, {"localization": {"landmarks": [[5, 1]]}})
                sharewalk.parse_scenario(_merged(base, table))
            checked += 1
    assert checked >= 30
