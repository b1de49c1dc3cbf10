"""The library against the paper: cot_positive and double support against speed.

Beside the library's entries (their header figures: mean over the three
starts), each plot shows the paper's three Table II gaits (Figs. 6, 4, 5:
k_d2 = 600, 700, 800, from fig6, fig4, fig5) simulated here in both modes
(`walktune.experiments.speeds.run_speeds`, 10 s, the speed over 5-10 s),
and the paper's published values (c_mt and double support of Sec. IV-B).
A gait that did not walk is left out of the plot and named in its legend.
"""
from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from walktune.experiments.gaits import SPEED_GAITS
from walktune.experiments.speeds import run_speeds
from walktune.library.report import library_rows
from walktune.library.spec import LibrarySpec
from walktune.plots import _figure, _save
from walktune.plant.variant import Actuation

__all__ = ["plot_library"]


def plot_library(lib: LibrarySpec, out_dir: str | os.PathLike, *, gaits: Any = None, workers: int = 1,
                 dpi: int = 90) -> list[Path]:
    """Write OUT_DIR/cot_vs_speed.png and OUT_DIR/double_support_vs_speed.png.

    gaits: a `GaitsResult` of the paper's three gaits in both modes (None:
    simulated now, six 10 s rollouts)."""
    rows = [r for r in library_rows(lib) if not r["foreign"]]  # a gain file the library did not build: no figures
    if gaits is None:
        gaits = run_speeds(modes=(Actuation.IDEAL, Actuation.JOINTS), duration=10.0, workers=workers)
    out = []
    for metric, paper_key, fname, ylabel in (
        ("cot_positive", "cot", "cot_vs_speed.png", "c_mt = cot_positive (actuators' positive work)"),
        ("double_support", "double_support", "double_support_vs_speed.png", "double support fraction"),
    ):
        fig = _figure((6.4, 5.2))
        ax = fig.add_subplot(1, 1, 1)
        if rows:
            ax.plot([r["speed"] for r in rows], [r[metric] for r in rows], "o-", color="tab:red", ms=6,
                    label=f"speed library ({lib.actuation}, mean of fig4/5/6)")
        for mode, marker, color in ((Actuation.IDEAL, "s", "tab:blue"), (Actuation.JOINTS, "^", "tab:green")):
            xs, ys, missing = [], [], []
            for spec in SPEED_GAITS:
                run = gaits.get(spec.key, mode)
                if run.summary.walked:
                    xs.append(run.speed)
                    ys.append(run.summary.metric(metric))
                else:
                    missing.append(spec.figure)
            note = f" ({', '.join(missing)} did not walk)" if missing else ""
            ax.plot(xs, ys, linestyle="none", marker=marker, color=color, ms=7,
                    label=f"Table II gaits, walktune {mode}{note}")
        ax.plot([g.paper["speed"] for g in SPEED_GAITS], [g.paper[paper_key] for g in SPEED_GAITS],
                linestyle="none", marker="*", color="k", ms=10, label="Table II gaits, published (Sec. IV-B)")
        ax.set_xlabel("speed, m/s")
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=2)  # below: no point hidden
        out.append(_save(fig, Path(out_dir) / fname, dpi))
    return out
