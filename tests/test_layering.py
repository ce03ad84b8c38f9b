"""The core never imports matplotlib, the CLI or file-format writers."""

import subprocess
import sys
from pathlib import Path

import pytest

ERRORS = Path(__file__).resolve().parents[1] / "src" / "sharewalk" / "errors.py"


def test_core_imports_without_matplotlib():
    code = (
        "import sys\n"
        "class Block:\n"
        "    def find_spec(self, name, path=None, target=None):\n"
        "        if name.split('.')[0] in ('matplotlib', 'rich'):\n"
        "            raise ImportError('blocked ' + name)\n"
        "sys.meta_path.insert(0, Block())\n"
        "import sharewalk, sharewalk.geometry, sharewalk.models, sharewalk.control, sharewalk.users\n"
        "import sharewalk.sim, sharewalk.metrics, sharewalk.planning, sharewalk.devices, sharewalk.localization\n"
        "import sharewalk.errors\n"
        "sc = sharewalk.parse_scenario({'path': {'waypoints': [[0, 0], [5, 0]]},"
        " 'vehicle': {'model': 'unicycle', 'pose': [0, 0.2, 0]}, 'user': {'model': 'straight'},"
        " 'controller': {'strategy': 'path_following'}, 'sim': {'duration_s': 1.0}})\n"
        "sharewalk.simulate(sc)\n"
        "outer = ('matplotlib', 'sharewalk.viz', 'sharewalk.cli', 'sharewalk.io')\n"
        "assert not any(m.startswith(outer) for m in sys.modules)\n"
    )
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr


#: Layer of each package or top-level module: a part may import only lower layers (the
#: outer layer's parts may also use each other). ``models`` must never import ``control``:
#: ``Observation`` and ``Command`` live in ``sharewalk.contract`` below both. The group
#: layer of chapter 9 stands on the simulator (its results are ``sim.Result``) and under
#: the figures, files and experiments.
LAYERS = {
    "_params": 0, "contract": 0, "noise": 0, "errors": 0, "__version__": 0, "kernels": 0,
    "geometry": 1,
    "models": 2,
    "control": 3,
    "users": 4, "localization": 4, "devices": 4, "people": 4,
    "prediction": 4,
    "planning": 5,
    "metrics": 6,
    "sim": 7,
    "group": 8,
    "viz": 9, "io": 9, "experiments": 9, "testing": 9, "envs": 9, "sweep": 9,
    "runtime": 9, "ros": 9, "live": 9, "tablet": 9,
    "cli": 10,
    "__init__": 11,
}
OUTER = 9


def _imports():
    import ast
    import pathlib

    root = pathlib.Path(__file__).resolve().parents[1] / "src" / "sharewalk"
    for f in sorted(root.rglob("*.py")):
        rel = f.relative_to(root)
        part = rel.parts[0] if len(rel.parts) > 1 else rel.stem
        for node in ast.walk(ast.parse(f.read_text(encoding="utf-8"))):
            if not isinstance(node, ast.ImportFrom):
                continue
            if node.level:
                base = list(rel.parts[:-1])[: len(rel.parts) - node.level]
                target = base + (node.module.split(".") if node.module else [node.names[0].name])
            elif node.module and node.module.split(".")[0] == "sharewalk":
                target = node.module.split(".")[1:] or [node.names[0].name]
            else:
                continue
            yield str(rel), part, target[0]


def test_packages_import_only_lower_layers():
    wrong = []
    for where, part, target in _imports():
        if target == part:
            continue
        assert part in LAYERS and target in LAYERS, f"{where}: add {part!r} or {target!r} to LAYERS"
        low, high = LAYERS[target], LAYERS[part]
        if not (low < high or (low == high == OUTER)):
            wrong.append(f"{where} imports {target} (layer {low} >= {high})")
    assert not wrong, "\n".join(wrong)


def test_models_never_import_control():
    assert not [w for w, part, target in _imports() if part == "models" and target == "control"]


def test_the_control_core_imports_no_heavy_library():
    """A walker's computer restarts its controller: ``import sharewalk.control`` loads numpy
    and the core only (issue 11; its time is reported by benchmarks/bench_import.py)."""
    code = ("import sys, sharewalk.control, sharewalk.models, sharewalk.contract\n"
            "heavy = ('pydantic', 'shapely', 'scipy', 'matplotlib', 'networkx', 'rich', 'Clothoids', 'numba')\n"
            "print([m for m in heavy if m in sys.modules])\n")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert p.returncode == 0 and p.stdout.strip() == "[]", (p.stdout, p.stderr)


def test_errors_module_imports_only_the_standard_library():
    """sharewalk.errors is below every layer: loaded on its own (without the package),
    with numpy, pydantic and shapely blocked."""
    code = (
        "import importlib.util, sys\n"
        "class Block:\n"
        "    def find_spec(self, name, path=None, target=None):\n"
        "        if name.split('.')[0] in ('numpy', 'pydantic', 'pydantic_core', 'shapely', 'scipy', 'sharewalk'):\n"
        "            raise ImportError('blocked ' + name)\n"
        "sys.meta_path.insert(0, Block())\n"
        f"spec = importlib.util.spec_from_file_location('errors', {str(ERRORS)!r})\n"
        "mod = importlib.util.module_from_spec(spec)\n"
        "spec.loader.exec_module(mod)\n"
        "assert str(mod.InputError([('k', 'm')], 'f')) == 'f: k: m'\n"
    )
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr


def test_cli_help_imports_neither_rich_nor_the_simulator():
    """``sharewalk --help`` answers at once: the commands import what they need (issue 12's
    0.25 s target; benchmarks/bench_import.py reports the time)."""
    code = ("import sys, contextlib, io\n"
            "from sharewalk.cli import main\n"
            "with contextlib.redirect_stdout(io.StringIO()):\n"
            "    main([])\n"
            "heavy = ('rich', 'pydantic', 'shapely', 'scipy', 'matplotlib', 'numpy', 'sharewalk.sim')\n"
            "print([m for m in heavy if m in sys.modules])\n")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert p.returncode == 0 and p.stdout.strip() == "[]", (p.stdout, p.stderr)


@pytest.mark.slow
def test_experiments_import_without_matplotlib():
    """Listing or running an experiment loads no matplotlib: figures are drawn on demand."""
    code = ("import sys\nimport sharewalk.experiments as e\nassert e.EXPERIMENTS\n"
            "assert not [m for m in sys.modules if m.startswith('matplotlib')], 'matplotlib loaded'\n")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
