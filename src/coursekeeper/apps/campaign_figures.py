"""A campaign's figures: heading error against encounter angle and wave height, rudder
cost against yaw cost (written by :func:`coursekeeper.apps.campaign.assemble`)."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def _polar_figure(plt, grouped, outside, out):
    """``yaw_rms_polar.png``: heading error RMS against the encounter angle, per law."""
    from coursekeeper.apps.plots import COLOURS, LABELS

    fig = plt.figure(figsize=(7.5, 6))
    ax = fig.add_subplot(projection="polar")
    for c, xs, ys, xr, yr in grouped("heading_deg"):
        colour = COLOURS.get(c)
        ax.plot(np.deg2rad(xs), ys, marker="o", label=LABELS.get(c, c), color=colour)
        if xr.size:
            ax.scatter(np.deg2rad(xr), yr, s=10, alpha=0.4, color=colour)
    ax.set_theta_zero_location("N")
    ax.set_theta_direction(-1)
    ax.set_title("heading error RMS [deg] against encounter angle\n(0 = following, "
                 "180 = head seas)", pad=18)
    outside(ax, fig, left=0.06, bottom=0.06, top=0.84)
    fig.savefig(out / "yaw_rms_polar.png", dpi=110)
    plt.close(fig)


def campaign_figures(rows: list[dict], out: Path, grid: dict | None = None) -> None:
    """Yaw RMS against encounter angle (polar) and wave height; rudder vs yaw cost.

    The polar figure is drawn only when the runs hold two encounter angles or more (one
    angle would be an empty grid).

    The curves join the means over the other conditions at the grid's values; runs of the
    random sample (values off the grid) are drawn as single faint points, so that a line
    never runs through random draws. Legends sit outside the data.

    Parameters
    ----------
    rows : list of dict
        Rows of ``runs.csv`` (inputs and metrics of every run).
    out : Path
        Folder the PNG figures are written to.
    grid : dict, optional
        The campaign's ``[grid]`` (lists of values by key); without it every value of a
        row counts as a grid value.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from coursekeeper.apps.plots import COLOURS, LABELS

    controllers = list(dict.fromkeys(r["controller"] for r in rows))

    def on_grid(key, value):
        return grid is None or key not in grid or value in grid[key]

    def grouped(x_key):
        for c in controllers:
            # runs that do not set x_key (their configuration's default) are not on its axis
            mine = [r for r in rows if r["controller"] == c and r.get(x_key) is not None]
            xs = sorted({r.get(x_key) for r in mine if on_grid(x_key, r.get(x_key))})
            ys = [np.mean([r["psi_rms_deg"] for r in mine if r.get(x_key) == x]) for x in xs]
            off = [r for r in mine if not on_grid(x_key, r.get(x_key))]
            yield (c, np.array(xs, dtype=float), np.array(ys),
                   np.array([r[x_key] for r in off], dtype=float),
                   np.array([r["psi_rms_deg"] for r in off]))

    def outside(ax, fig, left=0.1, bottom=0.12, top=0.88):
        # fixed margins, the legend in the right quarter: a tight layout measures every
        # text first and cost a third of the figures' time
        ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0)
        fig.subplots_adjust(left=left, right=0.74, bottom=bottom, top=top)

    headings = {r.get("heading_deg") for r in rows} - {None}
    if len(headings) >= 2:  # an encounter angle that is not varied: no polar curve to draw
        _polar_figure(plt, grouped, outside, out)

    fig, ax = plt.subplots(figsize=(8, 4))
    random_runs = False
    for c, xs, ys, xr, yr in grouped("hs_m"):
        colour = COLOURS.get(c)
        ax.plot(xs, ys, marker="o", label=LABELS.get(c, c), color=colour)
        if xr.size:
            random_runs = True
            ax.scatter(xr, yr, s=10, alpha=0.4, color=colour)
    if random_runs:
        ax.scatter([], [], s=10, alpha=0.4, color="0.4", label="random runs (one each)")
    ax.set(xlabel="significant wave height Hs [m]", ylabel="heading error RMS [deg]",
           title="heading error against wave height (grid: mean over the other conditions)")
    ax.grid(alpha=0.3)
    outside(ax, fig)
    fig.savefig(out / "yaw_rms_vs_hs.png", dpi=110)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(7.5, 5))
    for c in controllers:
        mine = [r for r in rows if r["controller"] == c]
        ax.scatter([r["yaw_cost"] for r in mine], [r["rudder_cost"] for r in mine], s=12,
                   alpha=0.6, label=LABELS.get(c, c), color=COLOURS.get(c))
    ax.set(xscale="log", xlabel="yaw cost ∫e² dt [rad² s]", ylabel="rudder cost ∫δ² dt [rad² s]",
           title="rudder cost against yaw cost, one point per run")
    ax.grid(alpha=0.3)
    outside(ax, fig)
    fig.savefig(out / "rudder_vs_yaw_cost.png", dpi=110)
    plt.close(fig)


__all__ = ["campaign_figures"]
