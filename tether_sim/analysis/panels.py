"""Stacked time-history panels on a Figure of their own (not pyplot: no global state, nothing
to close), shared by the models' figure layouts."""

from __future__ import annotations

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

__all__ = ["stacked_panels", "finish_panels"]


def stacked_panels(n_panels: int, height: float) -> tuple[Figure, np.ndarray]:
    """A 7-inch-wide figure of n panels, one above the other, sharing the time axis."""
    fig = Figure(figsize=(7, height))
    FigureCanvasAgg(fig)
    return fig, fig.subplots(n_panels, 1, sharex=True, squeeze=False)[:, 0]


def finish_panels(fig: Figure, axes, title: str, xlabel: str) -> None:
    """Grids, the time axis's label on the lowest panel, the title, aligned labels."""
    for ax in axes:
        ax.grid(True, alpha=0.3)
    axes[-1].set_xlabel(xlabel)
    fig.suptitle(title)
    fig.align_ylabels(axes)
    fig.tight_layout()
