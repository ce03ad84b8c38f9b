"""The core never imports matplotlib, the CLI or file-format writers."""

import subprocess
import sys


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
        "sc = sharewalk.parse_scenario({'path': {'waypoints': [[0, 0], [5, 0]]},"
        " 'vehicle': {'model': 'unicycle', 'pose': [0, 0.2, 0]}, 'user': {'model': 'straight'},"
        " 'controller': {'strategy': 'path_following'}, 'sim': {'duration_s': 1.0}})\n"
        "sharewalk.simulate(sc)\n"
        "outer = ('matplotlib', 'sharewalk.viz', 'sharewalk.cli', 'sharewalk.io')\n"
        "assert not any(m.startswith(outer) for m in sys.modules)\n"
    )
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
