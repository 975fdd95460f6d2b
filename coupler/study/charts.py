"""One chart per study axis: the scene's headline numbers (Scene.study_outputs, one panel per
chart label: the conveyor's sag, bearing loads and flexure resistance, the pipe's sag, ovality and
roll forces, the rig's sag and frame forces) and the wall time against the axis, with ± 2
standard-error bars where the runs have them.

With several axes (a grid) the other axes' values draw one line each, so a chart never
mixes runs that differ in a key it does not show.
"""
from __future__ import annotations

import re
from pathlib import Path

MAX_PANELS = 6  # a 2 x 3 sheet; the wall time takes the last one


def panels(shown) -> list:
    """(columns, their SE columns, scale, y label, dashed flags) per chart label of the outputs, in their
    order, then the wall time."""
    out: dict = {}
    for o in shown:
        if o.chart is None:
            continue
        cols = out.setdefault(o.chart, ([], [], o.scale, []))
        cols[0].append(f"{o.name} [{o.unit}]")
        cols[1].append(f"{o.name}_se [{o.unit}]" if o.has_se else None)
        cols[3].append(o.dashed)
    rows = [(tuple(c), tuple(se), scale, ylabel, tuple(d)) for ylabel, (c, se, scale, d) in out.items()]
    return rows[:MAX_PANELS - 1] + [(("wall_time [s]",), (None,), 1.0, "wall time [s]", (False,))]


def _numeric(rows, col) -> bool:
    return all(isinstance(r[col], (int, float)) and not isinstance(r[col], bool) for r in rows)


def _groups(rows, axis, axes):
    """Rows split by the values of the other axes, each sorted along ``axis``."""
    others = [a for a in axes if a != axis]
    groups = {}
    for r in rows:
        groups.setdefault(tuple((a, r[a]) for a in others), []).append(r)
    return {k: sorted(v, key=lambda r: r[axis]) for k, v in groups.items()}


def _series(ax, xs, rows, col, se_col, scale, label, **kw):
    y = [None if r[col] is None else r[col] * scale for r in rows]
    pts = [(x, v, (r.get(se_col) or 0.0) * 2 * scale if se_col else None) for x, v, r in zip(xs, y, rows) if v is not None]
    if not pts:
        return
    x, v, e = zip(*pts)
    ax.errorbar(x, v, yerr=None if se_col is None else e, marker="o", ms=4, capsize=3, label=label, **kw)


def plot_axes(folder: Path, name: str, table: list[dict], axes: list[str], shown=()) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    done = [r for r in table if r["status"] == "done"]
    paths = []
    for axis in axes:
        if not done or not _numeric(done, axis):
            continue  # a text axis (cell_type, a preset) has no line to draw; the CSV holds it
        fig, axs = plt.subplots(2, 3, figsize=(13, 7), dpi=110)
        for key, rows in _groups(done, axis, axes).items():
            xs = [r[axis] for r in rows]
            # the other axes by their own key name: 'membrane_T = 131500' (the unit is on that axis' chart)
            tag = ", ".join(f"{a.split(' [')[0].split('.')[-1]} = {v:g}" if isinstance(v, float) else
                            f"{a.split(' [')[0].split('.')[-1]} = {v}" for a, v in key)
            for ax, (cols, se_cols, scale, ylabel, dashed) in zip(axs.flat, panels(shown)):
                for col, se_col, dash in zip(cols, se_cols, dashed):
                    what = col.split(" [")[0] if len(cols) > 1 else ""
                    _series(ax, xs, [{c: r.get(c) for c in (col, se_col) if c} for r in rows], col, se_col, scale,
                            " ".join(filter(None, (what, tag))) or None, **({"ls": "--"} if dash else {}))
                ax.set_ylabel(ylabel)
        for ax in axs.flat:
            ax.set_xlabel(axis)
            ax.grid(True, alpha=0.3)
            if ax.get_legend_handles_labels()[0]:
                ax.legend(fontsize=7, frameon=False)
        fig.suptitle(f"study {name}: outputs against {axis} (error bars ± 2 SE of each run's last window)",
                     fontsize=11)
        fig.tight_layout()
        path = Path(folder) / f"study_{re.sub(r'[^A-Za-z0-9._-]+', '_', axis.split(' [')[0])}.png"
        fig.savefig(path)
        plt.close(fig)
        paths.append(path)
    return paths
