"""Figures of the paper's kind. The only module that imports matplotlib.

Every plot function takes ``ax=None`` (a new pyplot figure when omitted, drawn by whatever backend
the caller uses), returns the axes and never calls ``show()``. Nothing here selects a backend:
:func:`axes`, :func:`grid` and :func:`save` work on :class:`matplotlib.figure.Figure` objects,
which write PNG files without pyplot, so the report's figures need no display.
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

#: inch, size of a figure with one axes, and of the wide Table 2 bar chart.
SIZE, WIDE = (6.5, 4.8), (10.0, 6.5)


def _axes(ax, size=SIZE):
    if ax is None:
        import matplotlib.pyplot as plt  # only for interactive use: the caller's backend

        _, ax = plt.subplots(figsize=size, layout="constrained")
    return ax


def axes(size=SIZE):
    """The axes of a new :class:`~matplotlib.figure.Figure` of ``size`` inches, outside pyplot."""
    return Figure(figsize=size, layout="constrained").subplots()


def _finish(ax, xlabel: str, ylabel: str, title: str, *, grid: str | None = "both"):
    """Labels, a light grid on ``grid`` ticks (None: none), the legend and the title."""
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    if grid is not None:
        ax.grid(True, which=grid, alpha=0.3)
    ax.legend(loc="best", fontsize="small")
    ax.set_title(title, fontsize="medium", wrap=True)
    return ax


def plot_projection(kinematics, q_des, curves: dict, *, ax=None, title=None):
    """Figure 2: commanded and actual TCP paths projected on the xy-plane, in mm.

    ``curves`` maps a label to joint angles ``(n_samples, 6)`` rad (e.g. ``{"actual": run.measured}``).
    """
    ax = _axes(ax)
    p = kinematics.position(q_des) * 1e3
    ax.plot(p[:, 0], p[:, 1], "k-", lw=1.2, label="commanded (desired)")
    for label, q in curves.items():
        pa = kinematics.position(q) * 1e3
        ax.plot(pa[:, 0], pa[:, 1], lw=1.0, label=label)
    ax.set_aspect("equal", adjustable="datalim")
    return _finish(ax, "x [mm]", "y [mm]", title or "Projection of commanded and actual path to the xy-plane", grid=None)


def plot_error_along_path(errors: dict, dt: float, *, ax=None, title=None, log=True):
    """Figure 5: Cartesian pose error [mm] against time for each labelled ``PathErrors``."""
    ax = _axes(ax)
    for label, err in errors.items():
        t = np.arange(err.pose.size) * dt
        ax.plot(t, np.maximum(err.pose * 1e3, 1e-4), lw=1.0, label=label)
    if log:
        ax.set_yscale("log")
    return _finish(ax, "time [s]", "positional (pose) error [mm]", title or "Positional error along the path")


def plot_learning_curve(iterations, series: dict, *, ax=None, title=None):
    """Error against learning iteration, log scale; ``series`` maps a label to values in mm."""
    ax = _axes(ax)
    for label, values in series.items():
        ax.semilogy(iterations, values, "o-", ms=3, label=label)
    return _finish(ax, "iteration", "mean error [mm]", title or "Path-specific learning: error against iteration")


def plot_table2(rows: list[dict], paper: list[dict] | None = None, *, ax=None, title=None):
    """Table 2 as bars: pose error [mm] without and with feedforward, ours (and the paper's as markers)."""
    ax = _axes(ax, size=WIDE)
    x = np.arange(len(rows))
    labels = [f"{r['path']}\n{r['speed_mm_s']} mm/s" for r in rows]
    ax.bar(x - 0.2, [r["without_mm"] for r in rows], 0.4, label="without feedforward")
    ax.bar(x + 0.2, [r["feedforward_mm"] for r in rows], 0.4, label="with feedforward")
    if paper:
        ref = {(r["path"], r["speed_mm_s"]): r for r in paper}
        for key, dx in (("without_mm", -0.2), ("feedforward_mm", 0.2)):
            vals = [ref.get((r["path"], r["speed_mm_s"]), {}).get(key, np.nan) for r in rows]
            ax.plot(x + dx, vals, "k_", ms=18, mew=2, label="paper" if dx < 0 else None)
    ax.set_yscale("log")
    ax.set_xticks(x, labels, rotation=60, ha="right", fontsize="x-small")
    ax.grid(True, axis="y", which="both", alpha=0.3)
    return _finish(ax, "", "mean cartesian pose error [mm]", title or "Table 2: pose error without and with the learned feedforward", grid=None)


def plot_generalization(rows: list[dict], *, ax=None, title=None):
    """Beyond the paper: per path the mean Cartesian pose error [mm] without, with eq. (4) and
    with ours as grouped bars on a log axis; ``rows`` as :meth:`SuitePathOurs.table
    <pathlearn.reports.results.SuitePathOurs.table>` gives them (``path``, ``speed_mm_s``,
    ``payload_kg``, ``without_mm``, ``eq4_mm``, ``ours_mm``)."""
    ax = _axes(ax, size=WIDE)
    x = np.arange(len(rows))
    for k, (key, label) in enumerate((("without_mm", "without feedforward"), ("eq4_mm", "eq. (4), the paper's"), ("ours_mm", "ours"))):
        ax.bar(x + (k - 1) * 0.27, [r[key] for r in rows], 0.27, label=label)
    labels = [f"{r['path']}\n{r['speed_mm_s']} mm/s, {r['payload_kg']:g} kg" for r in rows]
    ax.set_yscale("log")
    ax.set_ylim(top=10 * max(r["without_mm"] for r in rows))  # room for the legend above the bars
    ax.set_xticks(x, labels, rotation=60, ha="right", fontsize="x-small")
    ax.grid(True, axis="y", which="both", alpha=0.3)
    return _finish(ax, "", "mean cartesian pose error [mm]", title or "Paths never trained on: without, eq. (4) and ours", grid=None)


def plot_error_vs_speed(curves: dict, *, ax=None, title=None, ylabel="mean cartesian pose error [mm]"):
    """A study's errors against speed: ``curves`` maps a label (a method, "without") to
    ``(speeds_mm_s, errors_mm)``, two equal-length sequences; drawn as lines with markers on a
    log axis (a missing value, NaN, leaves a gap), a label starting with "without" dashed grey."""
    ax = _axes(ax)
    for label, (speeds, values) in curves.items():
        style = {"color": "0.4", "ls": "--"} if label.startswith("without") else {}
        ax.plot(np.asarray(speeds, dtype=float), np.asarray(values, dtype=float), marker="o", ms=4, lw=1.2, label=label, **style)
    ax.set_yscale("log")
    return _finish(ax, "speed [mm/s]", ylabel, title or "Error against speed")


def plot_figure7(angle, curves: dict, *, ax=None, title=None):
    """Figure 7: ``|sensed - measured radial position|`` [mm] along the contour angle [rad] for
    each labelled ``(M,)`` curve."""
    ax = _axes(ax)
    for label, values in curves.items():
        ax.plot(np.degrees(angle), values, lw=1.0, label=label)
    return _finish(
        ax, "contour angle [deg]", "sensed minus measured radial position [mm]", title or "Difference between sensed and measured radial position", grid="major"
    )


def plot_static_calibration(deflection_mm, residual_mm, *, ax=None, title=None):
    """A static calibration's rests, sorted by their deflection: the deflection the sensor saw at
    each (mm) and what the feedforward's static term leaves of it (mm), log scale."""
    ax = _axes(ax)
    order = np.argsort(deflection_mm)
    x = np.arange(1, len(order) + 1)
    ax.semilogy(x, np.asarray(deflection_mm)[order], "o", ms=3, label="deflection seen at rest (encoders' TCP - sensor's)")
    ax.semilogy(x, np.asarray(residual_mm)[order], "o", ms=3, label="left by the static term")
    return _finish(ax, "rest (sorted by its deflection)", "TCP distance [mm]", title or "Static calibration")


def save(ax, path) -> None:
    """Write the figure of ``ax`` as PNG (120 dpi)."""
    ax.figure.savefig(path, dpi=120)


def grid(n: int, *, cols: int = 2):
    """A new :class:`~matplotlib.figure.Figure` with ``n`` axes in ``cols`` columns, outside pyplot;
    returns (figure, flat list of the n axes)."""
    rows = int(np.ceil(n / cols))
    fig = Figure(figsize=(6.0 * cols, 3.2 * rows), layout="constrained")
    flat = list(fig.subplots(rows, cols, squeeze=False).ravel())
    for ax in flat[n:]:
        ax.remove()
    return fig, flat[:n]
