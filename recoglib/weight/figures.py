"""Figures of the weight chapter."""

from __future__ import annotations

import matplotlib.pyplot as plt

from recoglib.sim.ft_sensor import GRAVITY
from recoglib.weight.trace import TraceAnalysis

__all__ = ["plot_force_trace", "plot_weighing"]

_SHADE = {"tare": "#4c72b0", "settle": "#dd8452", "measure": "#55a868"}


def plot_force_trace(analysis: TraceAnalysis, true_mass: float | None = None, ax=None, labels: bool = True):
    """The force along gravity over a grasp-lift, with the tare, settling and measurement windows
    shaded, the phase boundaries marked and the estimate (and the true weight) drawn; ``labels``
    writes the phases' names along the top."""
    if not isinstance(analysis, TraceAnalysis):
        raise ValueError(f"analysis must be a TraceAnalysis, got {type(analysis).__name__}")
    ax = ax or plt.gca()
    ax.plot(
        analysis.time,
        analysis.force,
        lw=0.8,
        color="k",
        label="tared force along gravity",
    )
    for name, (a, b) in analysis.windows.items():
        if name in _SHADE:
            ax.axvspan(a, b, color=_SHADE[name], alpha=0.2, label=f"{name} window")
        ax.axvline(a, color="0.6", lw=0.5)
        if not labels:
            continue
        ax.text(
            a,
            1.0,
            f" {name}",
            transform=ax.get_xaxis_transform(),
            fontsize=7,
            va="top",
            rotation=90,
        )
    ax.axhline(
        analysis.mass * GRAVITY,
        color="#55a868",
        ls="--",
        lw=1,
        label=f"estimate {analysis.mass * 1000:.1f} g",
    )
    if true_mass is not None:
        ax.axhline(
            true_mass * GRAVITY,
            color="#c44e52",
            ls=":",
            lw=1,
            label=f"true weight {true_mass * 1000:.1f} g",
        )
    if analysis.still_at is not None:
        ax.axvline(analysis.still_at, color="#dd8452", ls="--", lw=1, label="load at rest")
    ax.set(xlabel="time from the tare (s)", ylabel="force along gravity (N)")
    ax.legend(loc="center left", fontsize=7)
    return ax


def plot_weighing(analysis: TraceAnalysis, true_mass: float | None = None, plateau_halfwidth: float = 0.5):
    """A grasp-lift's force trace in two panels: the whole procedure (the closing spike and the
    lift at their own scale) and, beside it, the settling and measurement windows at a scale
    ``plateau_halfwidth`` (N) either side of the estimate, where a sensor noise of 0.1 N is seen."""
    if not isinstance(analysis, TraceAnalysis):
        raise ValueError(f"analysis must be a TraceAnalysis, got {type(analysis).__name__}")
    if not plateau_halfwidth > 0:
        raise ValueError(f"plateau_halfwidth must be a positive force (N), got {plateau_halfwidth!r}")
    fig, (whole, plateau) = plt.subplots(1, 2, figsize=(11, 3.8), width_ratios=(1.2, 1.0))
    plot_force_trace(analysis, true_mass, ax=whole)
    whole.set_title("the whole grasp-lift", fontsize=9)
    whole.get_legend().remove()
    plot_force_trace(analysis, true_mass, ax=plateau, labels=False)
    start = analysis.window("settle")[0]
    end = analysis.window("measure")[1]
    weight = analysis.mass * GRAVITY
    plateau.set(
        xlim=(start, end + 0.05 * (end - start)),
        ylim=(weight - plateau_halfwidth, weight + plateau_halfwidth),
        title="settling and measuring, close up",
    )
    plateau.title.set_fontsize(9)
    plateau.legend(loc="lower right", fontsize=7)
    fig.tight_layout()
    return fig
