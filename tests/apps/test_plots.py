"""Figures a reader can trust: structure of Figures 3-6 and the sweep figure.

Structure, not pixels: every autopilot has its own visible trace (identical traces would
hide one another in a shared panel), legends lie outside the data, limits are drawn,
titles say what is plotted, no panel is empty.
"""

import numpy as np
import pytest

from coursekeeper.apps import plots
from coursekeeper.engine.results import SimulationResult

NAMES = ("smc", "asmc", "asmc_ndo", "pid")
LIMIT = np.deg2rad(35.0)


def fake_results(names=NAMES, identical=True):
    """Runs whose traces coincide exactly (the worst case for a shared panel)."""
    t = np.linspace(0.0, 50.0, 501)
    wave = np.deg2rad(20.0) * np.sin(0.7 * t)
    out = {}
    for i, name in enumerate(names):
        k = 1.0 if identical else 1.0 + i
        sig = {"heading_error": 0.01 * wave * k, "delta": np.clip(2 * wave * k, -LIMIT, LIMIT),
               "d": 1e6 * np.sin(0.7 * t), "d_hat": 0.9e6 * np.sin(0.7 * t)}
        if name != "pid":
            sig["s"] = 0.1 * wave
            sig["eta_hat"] = np.full_like(t, np.deg2rad(2.0 + i))
        out[name] = SimulationResult(t, sig, LIMIT)
    return out


def traces(ax):
    """Lines of ``ax`` that carry data (not horizontal reference lines)."""
    return [ln for ln in ax.get_lines() if np.ptp(np.asarray(ln.get_ydata(), float)) > 0
            or len(ln.get_xdata()) > 2]


def legend_outside(fig, ax):
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    canvas = FigureCanvasAgg(fig)  # the figure is closed: lay it out again to measure
    canvas.draw()
    renderer = canvas.get_renderer()
    leg = ax.get_legend()
    assert leg is not None and leg.get_texts()
    box, frame = leg.get_window_extent(renderer), ax.get_window_extent(renderer)
    return box.x0 >= frame.x1 or box.x1 <= frame.x0 or box.y0 >= frame.y1 or box.y1 <= frame.y0


def visible(line):
    return line.get_visible() and line.get_linewidth() > 0 and (line.get_alpha() or 1.0) > 0


@pytest.mark.parametrize("draw", ["yaw", "rudder"])
def test_each_autopilot_has_its_own_visible_trace(draw, tmp_path):
    results = fake_results()
    fig = (plots.figure_yaw(results, tmp_path / "f.png") if draw == "yaw"
           else plots.figure_rudder(results, tmp_path / "f.png", LIMIT))
    assert (tmp_path / "f.png").stat().st_size > 0
    data_axes = [ax for ax in fig.axes if traces(ax)]
    assert len(data_axes) == len(results)  # one panel per autopilot: none buried
    for ax, name in zip(data_axes, results, strict=True):
        lines = [ln for ln in traces(ax) if ln.get_label().startswith(plots.LABELS[name])]
        assert len(lines) == 1 and visible(lines[0])
        assert legend_outside(fig, ax)


def test_panels_share_their_axes(tmp_path):
    fig = plots.figure_yaw(fake_results(identical=False), tmp_path / "f.png")
    lims = {ax.get_ylim() for ax in fig.axes}
    assert len(lims) == 1  # sizes compare across panels


def test_yaw_title_says_heading_error(tmp_path):
    fig = plots.figure_yaw(fake_results(), tmp_path / "f.png")
    title = fig.axes[0].get_title()
    assert "heading error" in title
    assert all("ψ − ψd" in ax.get_ylabel() for ax in fig.axes)


def test_rudder_limit_drawn_in_every_panel_and_in_view(tmp_path):
    fig = plots.figure_rudder(fake_results(), tmp_path / "f.png", LIMIT)
    for ax in fig.axes:
        levels = {round(float(ln.get_ydata()[0]), 6) for ln in ax.get_lines()
                  if ln.get_linestyle() == "--"}
        assert levels == {35.0, -35.0}
        low, high = ax.get_ylim()
        assert low < -35.0 and high > 35.0
        assert any("limit" in t.get_text() for t in ax.get_legend().get_texts())


def test_sliding_legends_outside_and_bounds_drawn(tmp_path):
    bounds = {"asmc": (np.deg2rad(1.0), np.deg2rad(10.0)),
              "asmc_ndo": (np.deg2rad(1.0), np.deg2rad(10.0))}
    fig = plots.figure_sliding(fake_results(), tmp_path / "f.png", bounds=bounds)
    a, b = fig.axes
    for ax in (a, b):
        assert legend_outside(fig, ax)
    labels = [t.get_text() for t in b.get_legend().get_texts()]
    assert any("η_max = 10" in x for x in labels) and any("η_min = 1" in x for x in labels)
    assert sum("η_max" in x for x in labels) == 1  # shared bounds drawn once
    assert {"SMC", "ASMC", "ASMC+NDO"} <= set(labels)


def test_sliding_without_sliding_mode_says_so(tmp_path):
    fig = plots.figure_sliding(fake_results(("pid",)), tmp_path / "f.png")
    for ax in fig.axes:
        assert ax.get_legend() is None
        assert any("no sliding-mode" in t.get_text() for t in ax.texts)


@pytest.mark.parametrize("names", [("pid",), ("asmc_ndo",), NAMES])
def test_no_empty_panel(names, tmp_path):
    results = fake_results(names)
    for fig in (plots.figure_yaw(results, tmp_path / "a.png"),
                plots.figure_rudder(results, tmp_path / "b.png", LIMIT)):
        assert all(traces(ax) for ax in fig.axes)


def test_ndo_and_sweep_legends_outside(tmp_path):
    fig = plots.figure_ndo(fake_results(("asmc_ndo",))["asmc_ndo"], tmp_path / "n.png")
    assert all(legend_outside(fig, ax) for ax in fig.axes)
    fig = plots.figure_sweep([1.0, 2.0], [("yaw", [1, 2], [0, 1], [2, 3])],
                             tmp_path / "s.png", "Hs [m]", "t")
    assert legend_outside(fig, fig.axes[0])


def test_ndo_estimate_and_moment_both_visible(tmp_path):
    t = np.linspace(0.0, 200.0, 2001)
    d = 1e6 * np.sin(0.7 * t) * (1 + (np.abs(t - 150) < 1))  # largest near t = 150 s
    res = SimulationResult(t, {"d": d, "d_hat": 0.99 * d}, LIMIT)
    fig = plots.figure_ndo(res, tmp_path / "n.png")
    a, zoom, err = fig.axes
    for ax in (a, zoom):
        moment, estimate = traces(ax)[:2]
        # drawn apart although nearly equal: width or style or colour differ
        assert (moment.get_linewidth() != estimate.get_linewidth()
                or moment.get_linestyle() != estimate.get_linestyle())
        assert moment.get_color() != estimate.get_color()
    x = np.asarray(traces(zoom)[0].get_xdata())
    assert x.min() <= 150.0 <= x.max() and np.ptp(x) <= plots.ZOOM_S
    assert "error" in err.get_title()


def test_gains_on_the_same_bound_stay_distinguishable(tmp_path):
    results = fake_results(("smc", "asmc", "asmc_ndo"))
    top = np.deg2rad(10.0)
    for name in ("asmc", "asmc_ndo"):  # both on eta_max throughout: identical traces
        results[name].signals["eta_hat"] = np.full_like(results[name].t, top)
    bounds = {n: (np.deg2rad(1.0), top) for n in ("asmc", "asmc_ndo")}
    fig = plots.figure_sliding(results, tmp_path / "f.png", bounds=bounds)
    b = fig.axes[1]
    gains = [ln for ln in b.get_lines() if ln.get_linestyle() != ":"]
    assert len(gains) == 3
    looks = {(ln.get_linewidth(), ln.get_linestyle()) for ln in gains}
    assert len(looks) == 3  # none drawn exactly like another
    adaptive = [ln for ln in gains if "η_max" in ln.get_label()]
    assert len(adaptive) == 2
    on_top = sorted(adaptive, key=lambda ln: ln.get_zorder())
    widths = [ln.get_linewidth() for ln in on_top]
    assert widths == sorted(widths, reverse=True)  # the narrower above the wider
    labels = [t.get_text() for t in b.get_legend().get_texts()]
    assert sum("at η_max from 0 s" in x for x in labels) == 2


def test_numbered_titles_only_for_the_papers_run(tmp_path):
    """simulate named its figures "Fig. 3" for any run (issue 23)."""
    res = fake_results()
    for draw, args in ((plots.figure_yaw, ()), (plots.figure_rudder, (LIMIT,)),
                       (plots.figure_sliding, ()), (plots.figure_ndo, ())):
        first = res["asmc_ndo"] if draw is plots.figure_ndo else res
        own = draw(first, tmp_path / "own.png", *args, numbered=False)
        paper = draw(first, tmp_path / "paper.png", *args)
        assert not any("Fig." in ax.get_title() for ax in own.axes), draw.__name__
        assert any(ax.get_title().startswith("Fig. ") for ax in paper.axes), draw.__name__


def test_zigzag_legends_sit_outside_the_peaks(tmp_path, monkeypatch):
    """The zig-zag legend covered the last peaks (upper right, inside the data)."""
    import matplotlib.pyplot as plt

    from coursekeeper.apps.manoeuvres import manoeuvre_report

    figures = []
    close = plt.close
    monkeypatch.setattr(plt, "close", lambda fig=None: figures.append(fig) or close(fig))
    manoeuvre_report(tmp_path / "m")
    zig = [f for f in figures if f is not None and any(
        "zig-zag" in ax.get_title() for ax in f.axes)]
    assert len(zig) == 1
    for ax in zig[0].axes:
        assert legend_outside(zig[0], ax)
