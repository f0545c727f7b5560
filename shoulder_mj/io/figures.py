"""Figures written by the commands (matplotlib, no display needed)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from shoulder_mj.names import COORDINATES


def pyplot():
    """matplotlib.pyplot on the Agg backend (no display), imported on first use so that the
    command line starts fast."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def colormap(name: str):
    """A matplotlib colormap (RGBA in [0, 1] for values in [0, 1])."""
    import matplotlib

    return matplotlib.colormaps[name]


def figure(figsize: tuple[float, float]):
    """A matplotlib Figure drawn by Agg without pyplot (neither its import nor its figure
    manager: nothing to close)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize)
    FigureCanvasAgg(fig)
    return fig


PNG_COMPRESSION = 1
"""zlib level of the PNG files: 1 writes a figure in 60 % of the default 6's time (24 vs 40 ms
for `ik`'s), 10 % larger."""


def save_figure(fig, path: str | Path, dpi: int = 100, tight: bool = True) -> Path:
    """Lay out (tight_layout unless the figure set its own margins), write and close a
    figure (pyplot's; one of ``figure`` needs no closing); returns its path."""
    if tight:
        fig.tight_layout()
    fig.savefig(path, dpi=dpi, pil_kwargs={"compress_level": PNG_COMPRESSION})
    if fig.canvas.manager is not None:
        pyplot().close(fig)
    return Path(path)


def plot_moment_arms(result, path: str | Path) -> Path:
    """Per-string geometric (lines) and tendon-excursion (dots) moment arms, group mean bold."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig, ax = pyplot().subplots(figsize=(7, 4.5))
    deg = np.degrees(result.angles)
    for k, name in enumerate(result.strings):
        ax.plot(deg, result.moment_arms[:, k] * 1e3, lw=1, label=name)
        ax.plot(deg, result.excursion_moment_arms[:, k] * 1e3, ".", ms=2, color="k")
    ax.plot(deg, result.group_mean * 1e3, "k", lw=2.5, label="group mean")
    ax.set_xlabel(f"{result.coordinate} [deg]")
    ax.set_ylabel("moment arm [mm]")
    ax.set_title(f"{result.muscle}: geometric (lines) vs tendon excursion (dots)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    return save_figure(fig, path)


COORDINATE_PANELS = (("sternoclavicular", 0, 3), ("acromioclavicular", 3, 6),
                     ("glenohumeral", 6, 9), ("elbow and forearm", 9, 11))
"""The figure's panels: a joint's coordinates (COORDINATES[first:last]) together, one
line each (four axes draw in a fraction of the time of eleven)."""


def plot_coordinates(motion, path: Path, bands: np.ndarray | None = None) -> Path:
    """The 11 coordinates [deg] over time, a panel per joint (COORDINATE_PANELS), with ±1σ
    bands when given (n, 11) [rad]."""
    fig = figure((11, 7))
    axes = fig.subplots(2, 2, sharex=True)
    for (title, first, last), ax in zip(COORDINATE_PANELS, axes.flat):
        for j in range(first, last):
            angle = np.degrees(motion.q[:, j])
            line, = ax.plot(motion.time, angle, lw=1.2, label=COORDINATES[j])
            if bands is not None:
                spread = np.degrees(bands[:, j])
                ax.fill_between(motion.time, angle - spread, angle + spread,
                                color=line.get_color(), alpha=0.25)
        ax.set_title(title, fontsize=9, y=1.0)  # placed, not fitted around the ticks
        ax.legend(fontsize=7, loc="upper left")
        ax.grid(alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    fig.supylabel("angle [deg]")
    # fixed margins (what tight_layout chose for these labels): laying out costs a draw
    fig.subplots_adjust(left=0.07, right=0.985, bottom=0.07, top=0.96, wspace=0.15,
                        hspace=0.2)
    return save_figure(fig, path, dpi=100, tight=False)
