"""Figures of co-simulation results and sweeps (matplotlib, Agg backend, PNG files).

:func:`time_series` draws one figure per FMU instance, one axis per recorded variable, with the scenario's
checks drawn on top (the analytic value a check expects, beside the co-simulated curve).
:func:`sweep_map` draws a sweep's metrics over its parameters: a colour map for a two-parameter grid,
curves for one parameter, a scatter of the first two parameters otherwise; failed runs are crosses.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.colors import LogNorm, SymLogNorm

from .scenario import Scenario

MAX_AXES = 8  # per figure; an instance with more recorded variables gets several figures


def save_figure(fig: Any, path: Path, dpi: int) -> Path:
    """Lay out, write and close a figure (the one way every figure of the tools is saved)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path


def _check_marks(sc: Scenario, res: np.ndarray, variable: str) -> list[tuple[str, float | None, float]]:
    """(label, time or None for a horizontal line, value) of the checks on ``variable`` with a number."""
    marks: list[tuple[str, float | None, float]] = []
    for c in sc.checks:
        if c.variable != variable or "expected" not in c.options:
            continue

        def val(x: Any) -> float:
            return float(res[x][-1]) if isinstance(x, str) else float(x)

        try:
            exp = val(c.options["expected"])
            t = val(c.options["time"]) if c.kind == "at_time" else None
        except (KeyError, ValueError):
            continue
        marks.append((c.name, t, exp))
    return marks


def time_series(sc: Scenario, res: np.ndarray, out_dir: Path) -> list[Path]:
    """PNG files ``<instance>.png`` (``<instance>-2.png``, ... past :data:`MAX_AXES` variables)."""
    out_dir.mkdir(parents=True, exist_ok=True)
    names = [n for n in res.dtype.names or () if n != "time"]
    by_inst: dict[str, list[str]] = {}
    for n in names:
        by_inst.setdefault(n.split(".")[0], []).append(n)
    t = res["time"]
    files: list[Path] = []
    for inst, vars_ in by_inst.items():
        for part in range(math.ceil(len(vars_) / MAX_AXES)):
            chunk = vars_[part * MAX_AXES:(part + 1) * MAX_AXES]
            fig, axes = plt.subplots(len(chunk), 1, sharex=True, squeeze=False,
                                     figsize=(7.5, 1.9 * len(chunk) + 0.8))
            for ax, name in zip(axes[:, 0], chunk, strict=True):
                ax.plot(t, res[name], lw=1.2, label="co-simulation")
                for label, tc, val in _check_marks(sc, res, name):
                    if tc is None:
                        ax.axhline(val, color="C3", ls="--", lw=0.9, label=f"expected: {label}")
                    else:
                        ax.plot([tc], [val], "o", mfc="none", color="C3", ms=7, label=f"expected: {label}")
                ax.set_ylabel(name, fontsize=8)
                ax.grid(True, alpha=0.3)
                if len(ax.get_legend_handles_labels()[0]) > 1:
                    ax.legend(fontsize=7, loc="best")
            axes[-1, 0].set_xlabel("time [s]")
            suffix = "" if part == 0 else f"-{part + 1}"
            fig.suptitle(f"{sc.name}: {inst} ({sc.fmus[inst].fmu if inst in sc.fmus else ''})", fontsize=10)
            files.append(save_figure(fig, out_dir / f"{inst}{suffix}.png", dpi=90))
    return files


def _norm(values: np.ndarray) -> Any:
    """A colour norm: logarithmic when the finite values span more than four decades, else linear."""

    v = values[np.isfinite(values)]
    if v.size == 0:
        return None
    a = np.abs(v)
    nz = a[a > 0]
    if nz.size == 0 or a.max() / nz.min() < 1e4:
        return None
    if v.min() > 0:
        return LogNorm(vmin=v.min(), vmax=v.max())
    return SymLogNorm(linthresh=float(np.percentile(nz, 10)), vmin=v.min(), vmax=v.max())


def sweep_map(rows: list[dict[str, Any]], params: list[str], metrics: list[str], title: str,
              path: Path, grid_shape: tuple[int, ...] | None = None) -> Path:
    """One axis per metric (at most 4) over the swept parameters; failed runs marked with a cross."""
    shown = metrics[:4]
    fig, axes = plt.subplots(1, len(shown), figsize=(4.6 * len(shown), 3.8), squeeze=False)
    failed = [r for r in rows if r.get("error")]
    ok = [r for r in rows if not r.get("error")]
    for ax, m in zip(axes[0], shown, strict=True):
        if len(params) == 1:
            x = np.array([r[params[0]] for r in ok])
            y = np.array([r[m] for r in ok], dtype=float)
            order = np.argsort(x)
            ax.plot(x[order], y[order], ".-")
            if _norm(y) is not None:
                ax.set_yscale("log" if np.nanmin(y) > 0 else "symlog")
            for r in failed:
                ax.axvline(r[params[0]], color="C3", lw=0.8, ls=":")
            ax.set_xlabel(params[0])
            ax.set_ylabel(m)
        elif grid_shape is not None and len(params) == 2:
            z = np.array([r.get(m, math.nan) if not r.get("error") else math.nan for r in rows],
                         dtype=float).reshape(grid_shape)
            xs = np.array([r[params[0]] for r in rows]).reshape(grid_shape)[:, 0]
            ys = np.array([r[params[1]] for r in rows]).reshape(grid_shape)[0, :]
            im = ax.pcolormesh(np.arange(len(ys)), np.arange(len(xs)), z, shading="nearest", cmap="viridis",
                               norm=_norm(z))
            fig.colorbar(im, ax=ax, label=m)
            for setter, labels, vals in ((ax.set_xticks, ax.set_xticklabels, ys),
                                         (ax.set_yticks, ax.set_yticklabels, xs)):
                idx = np.unique(np.linspace(0, len(vals) - 1, min(len(vals), 6)).round().astype(int))
                setter(idx)
                labels([f"{vals[i]:.3g}" for i in idx], fontsize=7)
            ax.set_xlabel(params[1])
            ax.set_ylabel(params[0])
        else:
            xa, ya = (params[0], params[1]) if len(params) > 1 else (params[0], m)
            cvals = np.array([r[m] for r in ok], dtype=float)
            sc_ = ax.scatter([r[xa] for r in ok], [r[ya] for r in ok], c=cvals, cmap="viridis", s=14,
                             norm=_norm(cvals))
            fig.colorbar(sc_, ax=ax, label=m)
            ax.set_xlabel(xa)
            ax.set_ylabel(ya)
        if failed and len(params) >= 2:
            if grid_shape is not None and len(params) == 2:
                pos = [divmod(i, grid_shape[1]) for i, r in enumerate(rows) if r.get("error")]
                fx, fy = [j for _, j in pos], [i for i, _ in pos]
            else:
                fx, fy = [r[params[0]] for r in failed], [r[params[1]] for r in failed]
            ax.plot(fx, fy, "x", color="C3", ms=7, label=f"failed ({len(failed)})")
            ax.legend(fontsize=7)
        ax.set_title(m, fontsize=9)
        ax.grid(True, alpha=0.3)
    fig.suptitle(title, fontsize=10)
    return save_figure(fig, path, dpi=90)
