"""The report's figures show what a reviewer checks: the paper's number on each figure where
the paper gives one, bands labelled as 95% CIs, readable colour scales, distinct colours,
legends off the curves (issue 25). Each test draws a figure from a store of fake runs and
inspects its artists."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import matplotlib
import numpy as np
import pytest

from bench.experiments.records import Outcome
from bench.experiments.store import Store
from bench.experiments.sweeps import expand, get_sweep
from bench.report.aggregate import SweepData, sweep_data
from bench.report.figures import PAPER_STYLE, draw
from bench.report.paper import PAPER
from sim.channel import ChannelConfig, p_success, throughput

matplotlib.use("Agg")
import matplotlib.pyplot as plt

Metrics = Callable[[dict[str, Any], int], dict[str, float]]
RED = matplotlib.colors.to_rgba(PAPER_STYLE["color"])


def _episode(p: dict[str, Any], seed: int) -> dict[str, float]:
    """Plausible episode metrics: K = 2 five times slower than the rest (the scale that
    swamped the old heat maps), local slower than comm, collisions mostly 0 with one large
    value (a band that an unclipped CI pushes below 0)."""
    k = float(p.get("K", 60))
    scheme = str(p.get("scheme", "comm"))
    w = (3000.0 if k == 2 else 600.0 + 2 * k) * {"local": 1.8, "uncontrolled": 2.5}.get(scheme, 1)
    w *= 1 + 0.02 * float(p.get("S", 0)) + 0.3 / float(p.get("C", 1)) + 0.01 * seed
    return {
        "makespan": w,
        "collisions": 20.0 if seed == 4 else 0.0,
        "uplink_success_rate": 0.01,
        "failed": 0.0,
        "runtime_s": 0.1,
    }


def _channel(p: dict[str, Any], seed: int) -> dict[str, float]:
    cfg = ChannelConfig(int(p.get("C", 60 if p["panel"] == "bc" else 1)), int(p.get("S", 1)))
    cfg = cfg.model_copy(update={"interval": int(p.get("D", 2))})
    k = int(p["K"])
    return {"p_success": p_success(cfg, k), "throughput": throughput(cfg, k)}


def _data(tmp: Path, name: str, metrics: Metrics = _episode, quick: bool = False) -> SweepData:
    sweep = get_sweep(name, quick=quick)
    specs = expand(sweep)
    with Store(tmp / f"{name}.sqlite") as st:
        st.register(sweep.name, sweep.variant, [(s.key, s.point) for s in specs])
        for s in specs:
            out = Outcome(s.key, "done", metrics(s.point, s.seed), None, "h", 0.0, 1.0)
            st.record(s.kind, s.config, s.seed, out, "test")
        data = sweep_data(st, name)
    assert data is not None
    return data


@pytest.fixture(autouse=True)
def _close() -> Iterator[None]:
    yield
    plt.close("all")


def _paper_artists(ax: Any) -> list[Any]:
    """Artists of ``ax`` labelled as the paper's value."""
    found = [*ax.get_lines(), *ax.collections, *ax.patches]
    return [a for a in found if str(a.get_label()).startswith("paper:")]


def _legend_text(ax: Any) -> str:
    leg = ax.get_legend()
    # the words of the entries: a long entry under the axes is wrapped onto several lines
    return " | ".join(t.get_text().replace("\n", " ") for t in leg.get_texts()) if leg else ""


def _band_label(t: Any, x: str) -> str:
    """The band entry the runs call for when the seed count depends on ``x`` alone: the most
    common count per point, and the x values of the other (the verdict points)."""
    per_x = t.groupby(x)["makespan_n"].agg(set)
    assert all(len(ns) == 1 for ns in per_x)  # every curve has one count at an x
    counts = {float(v): int(next(iter(ns))) for v, ns in per_x.items()}
    few, many = sorted(set(counts.values()))  # the grid's and the verdict points'
    assert sum(n == few for n in counts.values()) > sum(n == many for n in counts.values())
    at = ", ".join(f"{v:g}" for v in sorted(v for v, n in counts.items() if n == many))
    return f"95% CI of the mean (n = {few} seeds per point; {many} at {x} = {at})"


def _number(claim: str, key: str) -> float:
    return float(PAPER[claim].numbers[key])


def test_fig4c_marks_k72_and_keeps_its_legends_off_the_curves(tmp_path: Path) -> None:
    from bench.report.figures import _fig4

    fig = _fig4(_data(tmp_path, "fig4", _channel, quick=True), plt)
    (mark,) = [a for a in _paper_artists(fig.axes[2]) if "72" in a.get_label()]
    assert list(mark.get_xdata()) == [_number("fig4c", "K")] * 2
    assert mark.get_color() == PAPER_STYLE["color"]
    fig.canvas.draw()
    for ax in fig.axes:  # every legend below its axes: it cannot cover a curve, S = 1's or any
        box = ax.get_legend().get_window_extent()
        assert box.y1 <= ax.get_window_extent().y0 + 1
    s1 = next(ln for ln in fig.axes[2].get_lines() if ln.get_label() == "S = 1")
    pts = fig.axes[2].transData.transform(np.column_stack([s1.get_xdata(), s1.get_ydata()]))
    box = fig.axes[2].get_legend().get_window_extent()
    assert not any(box.contains(x, y) for x, y in pts)


def test_fig5_draws_54_42_and_a_non_negative_collision_band(tmp_path: Path) -> None:
    from bench.report.figures import _fig5

    data = _data(tmp_path, "fig5")
    fig = _fig5(data, plt)
    w_ax, gain_ax, coll_ax = fig.axes
    gain = _number("fig5", "gain_pct")
    (line,) = _paper_artists(gain_ax)
    ys = {float(y) for seg in line.get_segments() for _, y in seg}
    assert ys == {gain} and f"{gain:g}%" in line.get_label()
    implied = next(a for a in _paper_artists(w_ax) if f"{gain:g}%" in a.get_label())
    local = data.table[data.table["scheme"] == "local"].set_index("K")["makespan_mean"]
    for k, w in zip(implied.get_xdata(), implied.get_ydata(), strict=True):
        assert 30 < k <= 60 and w == pytest.approx((1 - gain / 100) * local[k])
    assert fig.axes[0].get_title().startswith("Fig. 5")
    bands = [c for c in coll_ax.collections if c.get_paths()]
    assert bands and all(p.vertices[:, 1].min() >= 0 for c in bands for p in c.get_paths())
    # the collision band would reach below 0 unclipped (one seed with 20, the rest 0)
    assert coll_ax.get_yscale() == "symlog" and coll_ax.get_ylim()[0] >= 0
    for ax in (w_ax, gain_ax, coll_ax):
        assert _band_label(data.table[data.table["extra"].isna()], "K") in _legend_text(ax)


def test_fig5_gain_is_paired_per_seed(tmp_path: Path) -> None:
    """The gain panel is the mean of per-seed gains (not the gain of the means)."""
    from bench.report.figures import paired_gain

    data = _data(tmp_path, "fig5")
    g = paired_gain(data.runs, "K", {"scheme": "local"}, {"scheme": "comm ideal"})
    runs = data.runs[data.runs["extra"].isna()]  # the literal-A* variant is not paired in
    assert len(runs) < len(data.runs)
    for k, mean, n in zip(g["K"], g["gain_mean"], g["gain_n"], strict=True):
        loc = runs[(runs["scheme"] == "local") & (runs["K"] == k)].set_index("seed")["makespan"]
        com = runs[(runs["scheme"] == "comm ideal") & (runs["K"] == k)].set_index("seed")
        assert n == len(loc) == len(com) >= 5
        assert mean == pytest.approx((100 * (loc - com["makespan"]) / loc).mean())


def test_the_channel_sweep_is_not_titled_fig5(tmp_path: Path) -> None:
    from bench.report.figures import _fig5

    data = _data(tmp_path, "channel", quick=True)
    fig = _fig5(data, plt)
    titles = [ax.get_title() for ax in fig.axes]
    assert not any("Fig. 5" in t for t in titles) and data.sweep.title in titles
    assert not any(_paper_artists(ax) for ax in fig.axes)  # not the paper's setting


def test_fig6_marks_17_27_at_d25_and_names_the_uplink_curve(tmp_path: Path) -> None:
    from bench.report.figures_channel import fig6

    data = _data(tmp_path, "fig6")
    fig = fig6(data, plt)
    w_ax, gain_ax = fig.axes[0], fig.axes[1]
    gain, d = _number("fig6", "gain_pct"), _number("fig6", "D")
    local = data.table[data.table["scheme"] == "local"]["makespan_mean"].iloc[0]
    (star,) = _paper_artists(w_ax)
    assert list(star.get_xdata()) == [d]
    assert star.get_ydata()[0] == pytest.approx((1 - gain / 100) * local)
    (star,) = _paper_artists(gain_ax)
    assert (star.get_xdata()[0], star.get_ydata()[0]) == (d, gain)
    text = _legend_text(w_ax)
    assert "uplink success (right axis" in text and "95% CI of the mean" in text


def test_fig6_band_label_gives_the_seed_count_of_each_point(tmp_path: Path) -> None:
    """The grid has 5 seeds, the verdict points 20: the label says which (it said 20)."""
    from bench.report.figures_channel import fig6

    data = _data(tmp_path, "fig6")
    fig = fig6(data, plt)
    t = data.table
    want = _band_label(t[t["D"].notna()], "D")
    for ax in fig.axes[:2]:
        assert want in _legend_text(ax)
    for ref in t[t["D"].isna()].itertuples():  # the no-D references: each its own count
        assert f"{ref.scheme} (no D; 95% CI, n = {ref.makespan_n} seeds)" in _legend_text(
            fig.axes[0]
        )


def test_fig6_d_axis_is_log_over_the_swept_d_and_fig7_keeps_s10_inside(tmp_path: Path) -> None:
    """D spans 1-150 (the curves change below 25): a log axis ticked at every swept D; the
    paper's S* = 10 line is not on the edge of a quick Fig. 7's axes (S up to 10)."""
    from bench.report.figures_channel import fig6, heat

    data = _data(tmp_path, "fig6")
    ds = sorted({float(d) for d in data.table["D"].dropna()})
    for ax in fig6(data, plt).axes[:2]:
        assert ax.get_xscale() == "log" and list(ax.get_xticks()) == ds
        lo, hi = ax.get_xlim()
        assert lo < ds[0] and hi > ds[-1]
    fig = heat(_data(tmp_path, "fig7", quick=True), plt, "S", "Fig. 7")
    (vline,) = _paper_artists(fig.axes[2])
    lo, hi = fig.axes[2].get_xlim()
    assert lo < vline.get_xdata()[0] < hi and fig.axes[2].get_xscale() == "log"


def test_fig4_names_the_monte_carlo_seed_count(tmp_path: Path) -> None:
    from bench.report.figures import _fig4

    def with_mc(p: dict[str, Any], seed: int) -> dict[str, float]:
        exact = _channel(p, seed)
        return {**exact, **{f"mc_{k}": v * (1 + 0.01 * seed) for k, v in exact.items()}}

    data = _data(tmp_path, "fig4", with_mc)
    n = int(data.table["mc_throughput_n"].max())
    assert n > 1
    fig = _fig4(data, plt)
    assert fig.axes[0].get_xscale() == "log"  # (a): each D peaks near K = D, 1 ... 100
    for ax in fig.axes:
        title = ax.get_legend().get_title().get_text()
        assert f"dots: Monte Carlo (bars: 95% CI of the mean (n = {n} seeds))" in title


def test_band_label_names_the_curves_when_the_count_depends_on_them() -> None:
    from bench.report.plot_parts import ci_label

    same = [("S = 1", "K", 2.0, 3), ("S = 1", "K", 10.0, 3)]
    assert ci_label(same) == "shaded: 95% CI of the mean (n = 3 seeds)"
    # Fig. 7's panel vs S: the curves K = 2 and 60 carry 20 seeds at every S, K = 40 five
    pts = [(f"K = {k}", "S", s, 20 if k != 40 else 5) for k in (2, 40, 60) for s in (1.0, 10.0)]
    assert ci_label(pts).endswith("(n = 20 seeds per point; 5 on K = 40)")
    pts = [(f"K = {k}", "S", s, 20 if k < 40 else 5) for k in (2, 10, 40) for s in (1.0, 10.0)]
    assert ci_label(pts).endswith("(n = 20 seeds per point; 5 on K = 40)")
    pts += [("K = 60", "S", 1.0, 5), ("K = 60", "S", 10.0, 5)]
    assert ci_label(pts).endswith("(n = 5 seeds per point; 20 on K = 2, 10)")
    # Fig. 8's panel vs K: C = 1 has 20 seeds at K = 20, 40 only, C = 2 five everywhere
    pts = [("C = 1", "K", k, 20 if k >= 20 else 5) for k in (2.0, 10.0, 20.0, 40.0)]
    pts += [("C = 2", "K", k, 5) for k in (2.0, 10.0, 20.0, 40.0)]
    assert ci_label(pts).endswith("(n = 5 seeds per point; 20 at K = 20, 40 on C = 1)")


def test_fig7_heat_map_is_relative_per_k_and_marks_s10_at_k60(tmp_path: Path) -> None:
    from bench.report.figures_channel import heat
    from bench.report.tables import main_rows

    data = _data(tmp_path, "fig7")
    fig = heat(data, plt, "S", "Fig. 7")
    img = fig.axes[0].get_images()[0].get_array()
    t = main_rows(data.table)
    ss, ks = sorted(set(t["S"])), sorted(set(t["K"]))
    for j, k in enumerate(ks):  # each K column: 0 at its best S, the rest in % above it
        col = t[t["K"] == k].set_index("S")["makespan_mean"]
        want = [100 * (col[s] / col.min() - 1) for s in ss]
        assert np.allclose(np.asarray(img[:, j]), want)
    assert float(np.nanmax(img)) < 100  # K = 2's 3000 slots do not set the scale
    (box,) = _paper_artists(fig.axes[0])
    assert box.get_xy() == (ks.index(60) - 0.5, ss.index(10) - 0.5)
    (vline,) = _paper_artists(fig.axes[2])
    assert list(vline.get_xdata()) == [_number("fig7_k60", "S")] * 2
    assert "95% CI" in _legend_text(fig.axes[1])


def test_fig8_lines_have_distinct_colours_and_a_makespan_vs_c_panel(tmp_path: Path) -> None:
    from bench.report.figures_channel import heat

    data = _data(tmp_path, "fig8")
    fig = heat(data, plt, "C", "Fig. 8")
    per_c = [ln for ln in fig.axes[1].get_lines() if ln.get_label().startswith("C = ")]
    assert len(per_c) == 12  # 11 finite C and the no-contention row
    colours = {matplotlib.colors.to_hex(ln.get_color()) for ln in per_c}
    assert len(colours) == len(per_c)
    vs_c = fig.axes[2]
    assert "channels C" in vs_c.get_xlabel() and vs_c.get_xscale() == "log"
    per_k = [ln for ln in vs_c.get_lines() if ln.get_label().startswith("K = ")]
    assert len(per_k) == 8 and len({matplotlib.colors.to_hex(ln.get_color()) for ln in per_k}) == 8
    assert all(len(ln.get_xdata()) == 12 for ln in per_k)


def test_fig8_legends_under_neighbouring_panels_do_not_meet(tmp_path: Path) -> None:
    """The band entry (its seed counts per point) ran from the middle panel's legend into
    the right one's K = 10 entry."""
    from bench.report.figures_channel import heat

    fig = heat(_data(tmp_path, "fig8"), plt, "C", "Fig. 8")
    fig.canvas.draw()
    mid, right = (fig.axes[i].get_legend().get_window_extent() for i in (1, 2))
    assert mid.x1 < right.x0
    for ax in fig.axes[1:3]:  # and each stays within its panel's width, give or take
        box, panel = ax.get_legend().get_window_extent(), ax.get_window_extent()
        assert box.width <= 1.15 * panel.width


def test_log_makespan_axes_label_several_ticks() -> None:
    """Makespans of Figs. 7 and 8 span less than a decade: 1, 2, 5 x 10^n labelled only 700
    and 1000 there."""
    from bench.report.figures_channel import _plain_log_y

    fig, ax = plt.subplots()
    ax.plot([1, 2, 3], [560.0, 900.0, 1850.0])
    ax.set_yscale("log")
    _plain_log_y(ax)
    fig.canvas.draw()
    lo, hi = ax.get_ylim()
    shown = [t for t in ax.get_yticks() if lo <= t <= hi]
    assert 4 <= len(shown) <= 9
    labels = [t.get_text() for t in ax.get_yticklabels() if t.get_text()]
    assert all(lab.replace(".", "").isdigit() for lab in labels)  # plain numbers, not 10^n


def test_the_sensitivity_sweep_draws_no_empty_figure(tmp_path: Path) -> None:
    """Its first axis is a label (the figure), not a number: it drew empty axes."""
    data = _data(tmp_path, "sensitivity", quick=True)
    assert len(data.table) and draw(data, tmp_path / "sensitivity.png") is None
    assert not (tmp_path / "sensitivity.png").exists()
    smoke = _data(tmp_path, "smoke", lambda p, s: {"makespan": 1.0 + s}, quick=True)
    assert draw(smoke, tmp_path / "smoke.png") is not None  # a plain sweep over K still draws


@pytest.mark.parametrize("name", ["fig4", "fig5", "fig6", "fig7", "fig8"])
def test_every_figure_draws_a_png(tmp_path: Path, name: str) -> None:
    from PIL import Image

    data = _data(tmp_path, name, _channel if name == "fig4" else _episode, quick=True)
    png = draw(data, tmp_path / f"{name}.png")
    assert png is not None
    with Image.open(png) as im:
        assert im.size[0] > 1000 and im.size[1] > 400
