"""Quick start-up of the command line (issue 12): with ``--json``, ``plan`` and ``run`` draw
no figure and do not load matplotlib unless ``--figures`` or an explicit ``--out DIR``
asks for them; their data files are written as without ``--json``.

Each command runs in a fresh interpreter (``sys.modules`` says what it imported), in a
temporary working folder (the default output folders are relative to it). Wall times are
not asserted here: ``benchmarks/bench_import.py`` reports them.
"""

import json
import subprocess
import sys

import pytest

from sharewalk.cli import main

#: Runs ``sharewalk.cli.main(argv)`` and writes its exit code and the heavy libraries it
#: imported to the file named by argv[1] (stdout stays the command's own).
RUNNER = (
    "import json, sys\n"
    "from sharewalk.cli import main\n"
    "report, argv = sys.argv[1], sys.argv[2:]\n"
    "code = main(argv)\n"
    "heavy = ('matplotlib', 'scipy.optimize', 'rich')\n"
    "with open(report, 'w') as f:\n"
    "    json.dump({'code': code, 'imported': [m for m in heavy if m in sys.modules]}, f)\n"
)

PLAN = ["plan", "department", "--from", "1,1,0", "--to", "restrooms"]

SCENARIO = """
[sim]
dt_s = 0.007
duration_s = 2.0
seed = 1
[path]
waypoints = [[0, 0], [4, 1], [8, 0]]
[vehicle]
model = "unicycle"
pose = [0.0, 0.3, 5.0]
[user]
model = "drift"
[controller]
strategy = "path_following"
"""


def cli(tmp_path, *argv):
    """Run the command line in a subprocess from ``tmp_path``: (exit code, stdout, heavy
    modules imported, files written under ``tmp_path`` relative to it)."""
    report = tmp_path / "report.json"
    before = set(tmp_path.rglob("*"))
    p = subprocess.run([sys.executable, "-c", RUNNER, str(report), *argv], cwd=tmp_path, capture_output=True,
                       text=True, timeout=300)
    assert report.exists(), p.stderr
    r = json.loads(report.read_text())
    report.unlink()
    written = sorted(str(f.relative_to(tmp_path)) for f in set(tmp_path.rglob("*")) - before if f.is_file())
    return r["code"], p.stdout, r["imported"], written


def one_json_object(stdout):
    lines = stdout.splitlines()
    assert len(lines) == 1, stdout
    return json.loads(lines[0])


@pytest.fixture()
def scenario(tmp_path):
    f = tmp_path / "small.toml"
    f.write_text(SCENARIO)
    return f


@pytest.mark.slow
def test_plan_json_without_out_draws_nothing_and_skips_matplotlib(tmp_path):
    code, out, imported, written = cli(tmp_path, *PLAN, "--json")
    assert code == 0
    plan = one_json_object(out)
    assert written == ["out/plan/plan.json"]  # the data, where plan writes it without --json; no PNG
    assert json.loads((tmp_path / "out" / "plan" / "plan.json").read_text()) == plan
    assert "matplotlib" not in imported and "rich" not in imported


@pytest.mark.slow
def test_plan_json_with_figures_draws_the_png(tmp_path):
    code, out, imported, written = cli(tmp_path, *PLAN, "--json", "--figures")
    assert code == 0
    one_json_object(out)
    assert written == ["out/plan/plan.json", "out/plan/plan.png"]
    assert "matplotlib" in imported


@pytest.mark.slow
def test_plan_json_with_an_explicit_out_draws_the_png(tmp_path):
    code, out, imported, written = cli(tmp_path, *PLAN, "--json", "--out", "here")
    assert code == 0
    one_json_object(out)
    assert written == ["here/plan.json", "here/plan.png"]


@pytest.mark.slow
def test_plan_without_json_is_unchanged(tmp_path):
    code, out, imported, written = cli(tmp_path, *PLAN)
    assert code == 0
    assert "wrote out/plan/plan.json, out/plan/plan.png" in out.replace("\n", "")
    assert written == ["out/plan/plan.json", "out/plan/plan.png"] and "matplotlib" in imported


@pytest.mark.slow
def test_plan_bad_input_still_exits_2_without_traceback(tmp_path):
    p = subprocess.run([sys.executable, "-m", "sharewalk.cli", "plan", "lab", "--from", "1,2", "--to", "corner_ne",
                        "--json"], cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert p.returncode == 2 and "--from" in p.stderr and "Traceback" not in p.stderr and p.stdout == ""
    assert not list(tmp_path.rglob("*.png"))


@pytest.mark.slow
def test_run_json_without_out_writes_the_data_but_no_figure(tmp_path, scenario):
    code, out, imported, written = cli(tmp_path, "run", scenario.name, "--json")
    assert code == 0
    metrics = one_json_object(out)
    assert written == ["out/small/log.npz", "out/small/metrics.json", "out/small/run.json"]
    assert json.loads((tmp_path / "out" / "small" / "metrics.json").read_text()) == metrics
    assert "matplotlib" not in imported


@pytest.mark.slow
def test_run_json_with_figures_draws_them(tmp_path, scenario):
    code, out, imported, written = cli(tmp_path, "run", scenario.name, "--json", "--figures")
    assert code == 0
    one_json_object(out)
    assert written == ["out/small/errors.png", "out/small/log.npz", "out/small/metrics.json", "out/small/run.json",
                       "out/small/trajectory.png"]
    assert "matplotlib" in imported


@pytest.mark.slow
def test_run_json_with_an_explicit_out_still_draws_the_figures(tmp_path, scenario):
    """The shared contract checker runs ``sharewalk run s.toml --out DIR --json`` and wants
    trajectory.png and errors.png in DIR."""
    code, out, _, written = cli(tmp_path, "run", scenario.name, "--out", "o", "--json")
    assert code == 0
    one_json_object(out)
    assert written == ["o/errors.png", "o/log.npz", "o/metrics.json", "o/run.json", "o/trajectory.png"]


@pytest.mark.slow
def test_run_json_no_log_writes_the_metrics_only_without_matplotlib(tmp_path, scenario):
    code, out, imported, written = cli(tmp_path, "run", scenario.name, "--json", "--no-log")
    assert code == 0
    one_json_object(out)
    assert written == ["out/small/metrics.json", "out/small/run.json"]
    assert "matplotlib" not in imported  # (rich may load: the progress bar shows after 1 s)


@pytest.mark.slow
def test_importing_the_planner_leaves_scipy_optimize_for_the_fit():
    code = "import sys, sharewalk.planning, sharewalk.io.outputs\nprint('scipy.optimize' in sys.modules)\n"
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0 and p.stdout.strip() == "False", p.stderr


@pytest.mark.parametrize("command", ["run", "plan"])
def test_help_documents_figures(capsys, command):
    with pytest.raises(SystemExit):
        main([command, "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "--figures" in text and "draw the figures even with --json" in text


def test_a_bad_kernel_backend_in_the_environment_exits_2(tmp_path):
    import os
    import subprocess
    import sys

    env = {**os.environ, "SHAREWALK_KERNELS": "gpu"}
    p = subprocess.run([sys.executable, "-m", "sharewalk.cli", "maps", "--json"], capture_output=True, text=True,
                       env=env, cwd=tmp_path)
    assert p.returncode == 2 and "SHAREWALK_KERNELS='gpu'" in p.stderr and "Traceback" not in p.stderr
    assert not p.stdout
