"""The summary figures of a sweep: each plotted metric against each number key.

``plots/<metric>__vs__<key>.png``: for every swept key whose values are numbers
(int64 or float64 columns; at least two distinct values) and every plotted metric (the sweep's ``metrics``) that is a
number column of the table, one line per strategy (the ``strategy`` column: the cell's
``controller.strategy``, or the scenario's): at each value of the key, the mean of the
metric over the ok runs with that value (over the seeds, the populations and the other
swept keys), with error bars of one standard deviation. A metric missing from the table
(not computed by these strategies) is skipped. matplotlib is imported only here.
"""

from __future__ import annotations

import math
from pathlib import Path as FsPath
from typing import Any

from .spec import SweepSpec, finite, is_number_type


def _stats(values: list[float]) -> tuple[float, float]:
    mean = sum(values) / len(values)
    var = sum((v - mean) ** 2 for v in values) / (len(values) - 1) if len(values) > 1 else 0.0
    return mean, math.sqrt(var)


def series(rows: list[dict[str, Any]], key: str, metric: str) -> dict[str, tuple[list[float], list[float], list[float]]]:
    """Per strategy, ``(x, mean, std)`` of ``metric`` at each value ``x`` of ``key``
    (the ok rows with finite values only), ``x`` increasing."""
    groups: dict[str, dict[float, list[float]]] = {}
    for r in rows:
        if r["status"] == "ok" and finite(r.get(key)) and finite(r.get(metric)):
            groups.setdefault(r["strategy"], {}).setdefault(float(r[key]), []).append(float(r[metric]))
    out = {}
    for strategy, by_x in sorted(groups.items()):
        xs = sorted(by_x)
        stats = [_stats(by_x[x]) for x in xs]
        out[strategy] = (xs, [m for m, _ in stats], [s for _, s in stats])
    return out


def plot_summary(table: Any, spec: SweepSpec, folder: str | FsPath) -> list[FsPath]:
    """Draw the summary figures of a sweep's table (a pyarrow Table) into ``folder``.

    Returns
    -------
    list of pathlib.Path
        The files written (none when no swept key is a number).
    """
    from matplotlib.figure import Figure

    keys = [k for k in spec.keys if is_number_type(spec.key_types[k])
            and len({c.values[k] for c in spec.cells if k in c.values}) > 1]
    columns = set(table.column_names)
    metrics = [m for m in spec.metrics if m in columns]
    if not keys or not metrics:
        return []
    rows = table.select(["status", "strategy", *keys, *metrics]).to_pylist()
    folder = FsPath(folder)
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    for key in keys:
        for metric in metrics:
            lines = series(rows, key, metric)
            if not lines:
                continue
            fig = Figure(figsize=(6.0, 4.0))
            ax = fig.add_subplot()
            for strategy, (xs, means, stds) in lines.items():
                ax.errorbar(xs, means, yerr=stds, marker="o", capsize=3, label=strategy)
            ax.set_xlabel(key)
            ax.set_ylabel(metric)
            ax.set_title(f"{metric} vs {key}\nmean ± 1 sd over the seeds, populations and other keys", fontsize=9)
            ax.grid(True, alpha=0.3)
            ax.legend(title="strategy", fontsize=8)
            fig.tight_layout()
            path = folder / f"{metric}__vs__{key}.png"
            fig.savefig(path, dpi=110)
            written.append(path)
    return written
