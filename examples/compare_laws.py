"""Compare Theorem 1 (2.12) and the attitude law (6.2) from (5 m, -5 m, 0) (thesis §2.2.4, §6.6).

Run: python examples/compare_laws.py [OUT_DIR]
Writes trajectory.png and errors.png for both laws and prints their metrics.
"""

import sys
from pathlib import Path as FsPath

import numpy as np

from sharewalk.control import AttitudeLaw, SoetantoLaw
from sharewalk.geometry import Path
from sharewalk.models import UnicycleWalker
from sharewalk.sim import SimSettings, simulate_walkers
from sharewalk.users import ConstantSpeed, SimulatedUser, StraightSteering
from sharewalk.viz.plots import plot_errors, plot_trajectory, save


def main(out: FsPath) -> dict:
    path = Path.line([0.0, 0.0], [40.0, 0.0])
    user = SimulatedUser(path, ConstantSpeed(mean=1.0), StraightSteering())  # v_user = 1 m/s
    results = {}
    for name, law in (("soetanto (2.12)", SoetantoLaw(path)), ("attitude (6.2)", AttitudeLaw(path))):
        results[name] = simulate_walkers(path, UnicycleWalker(), user, law, np.array([[5.0, -5.0, 0.0]]),
                                         SimSettings(duration=30.0), info={"strategy": name})
    out.mkdir(parents=True, exist_ok=True)
    save(plot_trajectory(list(results.values()), list(results)), str(out / "trajectory.png"))
    save(plot_errors(list(results.values()), list(results)), str(out / "errors.png"))
    for name, r in results.items():
        w = r.walker(0)
        settled = w["t"][np.argmax(np.abs(w["l_y"]) < 0.01)]
        print(f"{name:16s} mean |l| = {r.metrics['mean_abs_lateral_error_m']:.3f} m, "
              f"|l| < 1 cm after {settled:.1f} s")
    return {n: r.metrics for n, r in results.items()}


if __name__ == "__main__":
    main(FsPath(sys.argv[1] if len(sys.argv) > 1 else "out/compare_laws"))
