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


LEGEND_OUTSIDE = {"loc": "upper left", "bbox_to_anchor": (1.01, 1.0), "borderaxespad": 0.0,
                  "fontsize": 8}
"""Legend placement of every figure: right of the axes, outside the data."""


def _finish(fig, path):
    fig.tight_layout()
    # bbox_inches="tight" keeps the legends placed outside the axes inside the file
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)
    return fig


def _each(results):
    for name, res in results.items():
        yield name, res, dict(label=LABELS.get(name, name), color=COLOURS.get(name), lw=0.9)


def _panels(n, height=1.6, width=8.0):
    """``n`` stacked panels sharing both axes (one per autopilot), as a list."""
    fig, axes = plt.subplots(n, 1, figsize=(width, 0.9 + height * n), sharex=True, sharey=True,
                             squeeze=False)
    return fig, list(axes[:, 0])


def _rms(x):
    x = np.asarray(x, dtype=float)
    return float(np.sqrt(np.mean(x * x))) if x.size else float("nan")


def _fig(number: str, numbered: bool) -> str:
    """A title's figure number of the paper (``"Fig. 3: "``), or nothing for another run."""
    return f"Fig. {number}: " if numbered else ""


def figure_yaw(results, path, *, numbered=True):
    """Figure 3: heading error ψ − ψd of each autopilot, deg, one panel per autopilot.

    The panels share their axes, so the sizes compare at a glance, and no trace lies
    under another (ASMC+NDO's, near zero, would be buried in one panel); each panel's
    legend, outside the data, gives the autopilot and its RMS heading error.

    Parameters
    ----------
    results : dict of str to SimulationResult
        The runs, by controller name.
    path : str or Path
        PNG file to write.
    numbered : bool, optional
        Title it with the paper's figure number (default; False for a run of one's own).

    Returns
    -------
    matplotlib.figure.Figure
        The figure written (closed).
    """
    fig, axes = _panels(len(results))
    for ax, (_, res, style) in zip(axes, _each(results), strict=True):
        e = np.rad2deg(res.heading_error)
        style["label"] += f" (RMS {_rms(e):.2f} deg)"
        ax.plot(res.t, e, **style)
        ax.axhline(0.0, color="k", lw=0.5)
        ax.set_ylabel("ψ − ψd [deg]")
        ax.grid(alpha=0.3)
        ax.legend(**LEGEND_OUTSIDE)
    axes[0].set_title(_fig("3", numbered) + "heading error ψ − ψd under each autopilot "
                      "(the paper's \"yaw angle\")")
    axes[-1].set_xlabel("time [s]")
    return _finish(fig, path)


def figure_rudder(results, path, max_angle, *, numbered=True):
    """Figure 4: applied rudder angle, deg, one panel per autopilot, with the limit.

    Parameters
    ----------
    results : dict of str to SimulationResult
        The runs, by controller name.
    path : str or Path
        PNG file to write.
    max_angle : float
        Rudder limit, rad (drawn in degrees, dashed, in every panel).
    numbered : bool, optional
        Title it with the paper's figure number (default; False for a run of one's own).

    Returns
    -------
    matplotlib.figure.Figure
        The figure written (closed).
    """
    limit = float(np.rad2deg(max_angle))
    fig, axes = _panels(len(results))
    for ax, (_, res, style) in zip(axes, _each(results), strict=True):
        d = np.rad2deg(res.delta)
        on_stops = 100.0 * float(np.mean(np.abs(d) >= limit * (1.0 - 1e-6))) if d.size else 0.0
        style["label"] += f" (RMS {_rms(d):.1f} deg, {on_stops:.1f} % on the stops)"
        ax.plot(res.t, d, **style)
        ax.axhline(limit, color="k", ls="--", lw=0.8, label=f"limit ±{limit:g} deg")
        ax.axhline(-limit, color="k", ls="--", lw=0.8)
        ax.set_ylim(-1.15 * limit, 1.15 * limit)
        ax.set_ylabel("δ [deg]")
        ax.grid(alpha=0.3)
        ax.legend(**LEGEND_OUTSIDE)
    axes[0].set_title(_fig("4", numbered)
                      + "applied rudder angle δ under each autopilot (dashed: limit)")
    axes[-1].set_xlabel("time [s]")
    return _finish(fig, path)


def figure_sliding(results, path, bounds=None, *, numbered=True):
    """Figure 5: (a) sliding variable, deg/s; (b) switching gain estimate, deg/s^2.

    Parameters
    ----------
    results : dict of str to SimulationResult
        The runs, by controller name.
    path : str or Path
        PNG file to write.
    bounds : dict of str to tuple of float, optional
        Projection bounds ``(eta_min, eta_max)`` of the adaptive autopilots, rad/s^2, by
        controller name: drawn dotted in panel (b); the legend says when a gain reaches
        ``eta_max``.
    numbered : bool, optional
        Title it with the paper's figure number (default; False for a run of one's own).

    Returns
    -------
    matplotlib.figure.Figure
        The figure written (closed).
    """
    fig, (a, b) = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True)
    drawn = set()
    for name, (low, high) in (bounds or {}).items():
        if name not in results:
            continue
        for value, what in ((low, "η_min"), (high, "η_max")):
            key = round(float(np.rad2deg(value)), 9)
            if key in drawn:
                continue
            drawn.add(key)
            b.axhline(key, color="0.35", ls=":", lw=1.0, zorder=1,
                      label=f"{what} = {key:g} deg/s²")
    # gains that reach the same bound coincide there: each drawn narrower and in another
    # style than the one before, so that every trace shows on top of the others
    widths, styles = (2.4, 1.0, 0.8), ("-", "--", "-.")
    k = 0
    for name, res, style in _each(results):
        if "s" in res.signals:
            a.plot(res.t, np.rad2deg(res.s), **style)
        if "eta_hat" in res.signals and name != "pid":
            eta = np.rad2deg(res.eta_hat)
            if name not in (bounds or {}):  # a fixed gain (SMC): no bound to share
                b.plot(res.t, eta, **style, zorder=2)
                continue
            label = style["label"]
            top = float(np.rad2deg(bounds[name][1]))
            on = np.flatnonzero(eta >= top * (1.0 - 1e-9))
            if on.size:
                label += f" (at η_max from {res.t[on[0]]:.0f} s)"
            b.plot(res.t, eta, color=style["color"], lw=widths[min(k, 2)],
                   ls=styles[min(k, 2)], alpha=0.85, zorder=3 + k, label=label)
            k += 1
    a.set(ylabel="s [deg/s]", title=_fig("5(a)", numbered) + "sliding variable s")
    b.set(xlabel="time [s]", ylabel="η̂ [deg/s²]",
          title=_fig("5(b)", numbered)
          + "switching gain (SMC η, ASMC η̂, ASMC+NDO η̂0; dotted: bounds)")
    for ax in (a, b):
        ax.grid(alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(**LEGEND_OUTSIDE)
        else:  # e.g. PID only: say so rather than draw an empty legend
            ax.text(0.5, 0.5, "no sliding-mode autopilot in this run", ha="center",
                    va="center", transform=ax.transAxes, color="0.4")
    return _finish(fig, path)


ZOOM_S = 40.0
"""Length of the zoomed window of Figure 6, s."""

TRANSIENT_S = 5.0
"""Start-up time of the NDO left off the scale of Figure 6(c) when it dwarfs the rest, s."""


def figure_ndo(result, path, *, numbered=True):
    """Figure 6: (a) wave yaw moment and NDO estimate, N m; (b) the same in a 40 s window
    around the largest moment, where the two traces part; (c) estimation error, N m.

    Over the whole run the estimate follows the moment so closely that one trace hides
    the other: (a) draws the moment wide and pale under the estimate dashed, and (b)
    zooms in.

    Parameters
    ----------
    result : SimulationResult
        The ASMC+NDO run (with ``d`` and ``d_hat``).
    path : str or Path
        PNG file to write.
    numbered : bool, optional
        Title it with the paper's figure number (default; False for a run of one's own).

    Returns
    -------
    matplotlib.figure.Figure
        The figure written (closed).
    """
    t, d, d_hat = result.t, result.d / 1e6, result.d_hat / 1e6
    fig, (a, z, b) = plt.subplots(3, 1, figsize=(8, 7.5))
    if t.size:
        centre = float(t[int(np.argmax(np.abs(d)))])
        lo = min(max(centre - ZOOM_S / 2, float(t[0])), max(float(t[-1]) - ZOOM_S, float(t[0])))
        window = (t >= lo) & (t <= lo + ZOOM_S)
    else:
        lo, window = 0.0, np.zeros(0, bool)
    for ax, keep in ((a, slice(None)), (z, window)):
        ax.plot(t[keep], d[keep], lw=2.2, color="tab:blue", alpha=0.45,
                label="d (wave yaw moment)")
        ax.plot(t[keep], d_hat[keep], lw=0.9, ls="--", color="k", label="d̂ (NDO estimate)")
        ax.set_ylabel("moment [MN m]")
    a.axvspan(lo, lo + ZOOM_S, color="0.85", zorder=0, label="zoomed in (b)")
    err = d - d_hat
    b.plot(t, err, lw=0.9, color="tab:red", label="d − d̂")
    settled = err[t >= (t[0] + TRANSIENT_S)] if t.size else err
    title = _fig("6(c)", numbered) + "estimation error"
    if settled.size and np.max(np.abs(err)) > 2.0 * np.max(np.abs(settled)) > 0:
        # the start-up transient would flatten the rest: keep it off scale, and say so
        span = 1.3 * float(np.max(np.abs(settled)))
        b.set_ylim(-span, span)
        title += (f" (start-up transient off scale: peak {np.max(np.abs(err)):.2g} MN m "
                  f"in the first {TRANSIENT_S:g} s)")
    a.set(title=_fig("6(a)", numbered) + "disturbance and its estimate")
    z.set(title=_fig("6(b)", numbered) + f"the same, {ZOOM_S:g} s around the largest moment")
    b.set(xlabel="time [s]", ylabel="d − d̂ [MN m]", title=title)
    for ax in (a, z, b):
        ax.grid(alpha=0.3)
        ax.legend(**LEGEND_OUTSIDE)
    return _finish(fig, path)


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

    Returns
    -------
    matplotlib.figure.Figure
        The figure written (closed).
    """
    fig, ax = plt.subplots(figsize=(7, 4))
    for label, mean, low, high in series:
        ax.plot(x, mean, marker="o", label=label)
        ax.fill_between(x, low, high, alpha=0.2)
    ax.axhline(0.0, color="k", lw=0.6)
    ax.set(xlabel=xlabel, ylabel="change from ASMC to ASMC+NDO [%]", title=title)
    ax.grid(alpha=0.3)
    ax.legend(**LEGEND_OUTSIDE)
    return _finish(fig, path)


__all__ = ["COLOURS", "LABELS", "LEGEND_OUTSIDE", "TRANSIENT_S", "ZOOM_S", "figure_ndo",
           "figure_rudder", "figure_sliding", "figure_sweep", "figure_yaw"]
