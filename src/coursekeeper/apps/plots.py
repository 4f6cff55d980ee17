"""Figures of the paper's Section IV (Figures 3-6) and of the reproduction report.

Degrees, seconds and N m on the axes; one colour per autopilot throughout.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")  # files only, no screen needed
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from coursekeeper.autopilots.registry import CONTROLLERS  # noqa: E402

LABELS = {name: spec.label for name, spec in CONTROLLERS.items()}
COLOURS = {name: spec.colour for name, spec in CONTROLLERS.items()}


def _finish(fig, path):
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _each(results):
    for name, res in results.items():
        yield name, res, dict(label=LABELS.get(name, name), color=COLOURS.get(name), lw=0.9)


def figure_yaw(results, path):
    """Figure 3: heading error of each autopilot, deg.

    Parameters
    ----------
    results : dict of str to SimulationResult
        The runs, by controller name.
    path : str or Path
        PNG file to write.
    """
    fig, ax = plt.subplots(figsize=(8, 3.6))
    for _, res, style in _each(results):
        ax.plot(res.t, np.rad2deg(res.heading_error), **style)
    ax.set(xlabel="time [s]", ylabel="heading error ψ − ψd [deg]",
           title="Fig. 3: yaw angle under each autopilot")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper right", ncol=4, fontsize=8)
    _finish(fig, path)


def figure_rudder(results, path, max_angle):
    """Figure 4: applied rudder angle, deg, with the limit.

    Parameters
    ----------
    results : dict of str to SimulationResult
        The runs, by controller name.
    path : str or Path
        PNG file to write.
    max_angle : float
        Rudder limit, rad (drawn in degrees).
    """
    fig, ax = plt.subplots(figsize=(8, 3.6))
    for _, res, style in _each(results):
        ax.plot(res.t, np.rad2deg(res.delta), **style)
    for sign in (-1, 1):
        ax.axhline(sign * np.rad2deg(max_angle), color="k", ls="--", lw=0.8)
    ax.set(xlabel="time [s]", ylabel="applied rudder δ [deg]",
           title="Fig. 4: rudder angle (dashed: limit)")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper right", ncol=4, fontsize=8)
    _finish(fig, path)


def figure_sliding(results, path):
    """Figure 5: (a) sliding variable, deg/s; (b) switching gain estimate, deg/s^2.

    Parameters
    ----------
    results : dict of str to SimulationResult
        The runs, by controller name.
    path : str or Path
        PNG file to write.
    """
    fig, (a, b) = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True)
    for name, res, style in _each(results):
        if "s" in res.signals:
            a.plot(res.t, np.rad2deg(res.s), **style)
        if "eta_hat" in res.signals and name != "pid":
            b.plot(res.t, np.rad2deg(res.eta_hat), **style)
    a.set(ylabel="s [deg/s]", title="Fig. 5(a): sliding surface")
    b.set(xlabel="time [s]", ylabel="η̂ [deg/s²]", title="Fig. 5(b): switching gain (η, η̂, η̂0)")
    for ax in (a, b):
        ax.grid(alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(loc="upper right", ncol=3, fontsize=8)
        else:  # e.g. PID only: say so rather than draw an empty legend
            ax.text(0.5, 0.5, "no sliding-mode autopilot in this run", ha="center",
                    va="center", transform=ax.transAxes, color="0.4")
    _finish(fig, path)


def figure_ndo(result, path):
    """Figure 6: (a) wave yaw moment and NDO estimate, N m; (b) estimation error, N m.

    Parameters
    ----------
    result : SimulationResult
        The ASMC+NDO run (with ``d`` and ``d_hat``).
    path : str or Path
        PNG file to write.
    """
    fig, (a, b) = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True)
    a.plot(result.t, result.d / 1e6, lw=0.9, label="d (wave yaw moment)")
    a.plot(result.t, result.d_hat / 1e6, lw=0.9, ls="--", label="d̂ (NDO estimate)")
    b.plot(result.t, (result.d - result.d_hat) / 1e6, lw=0.9, color="tab:red")
    a.set(ylabel="moment [MN m]", title="Fig. 6(a): disturbance and its estimate")
    b.set(xlabel="time [s]", ylabel="d − d̂ [MN m]", title="Fig. 6(b): estimation error")
    a.legend(loc="upper right", fontsize=8)
    for ax in (a, b):
        ax.grid(alpha=0.3)
    _finish(fig, path)


def figure_sweep(x, series, path, xlabel, title):
    """A report figure: each series ``(label, mean, low, high)`` against ``x``.

    Parameters
    ----------
    x : array_like
        Abscissae, in the unit named by ``xlabel``.
    series : iterable of tuple
        ``(label, mean, low, high)``: legend text, and the mean and 95 % interval
        bounds at each ``x``.
    path : str or Path
        PNG file to write.
    xlabel : str
        Label of the x axis, with its unit.
    title : str
        Figure title.
    """
    fig, ax = plt.subplots(figsize=(7, 4))
    for label, mean, low, high in series:
        ax.plot(x, mean, marker="o", label=label)
        ax.fill_between(x, low, high, alpha=0.2)
    ax.axhline(0.0, color="k", lw=0.6)
    ax.set(xlabel=xlabel, ylabel="change from ASMC to ASMC+NDO [%]", title=title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    _finish(fig, path)


__all__ = ["COLOURS", "LABELS", "figure_ndo", "figure_rudder", "figure_sliding", "figure_sweep",
           "figure_yaw"]
