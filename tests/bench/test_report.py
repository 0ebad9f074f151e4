"""Reports: CI arithmetic, CSV/markdown/PNG output, and the reproduction claims."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from PIL import Image

from bench.experiments.records import Outcome
from bench.experiments.store import Store
from bench.experiments.sweeps import expand, get_sweep
from bench.report import write_report
from bench.report.aggregate import ci95, sweep_data
from bench.report.claims import claim_fig5
from bench.report.claims_channel import claim_fig8
from tests.bench.conftest import Runner, md_rows


def test_ci95_is_student_t_half_width() -> None:
    assert ci95(np.array([1.0, 2.0, 3.0])) == pytest.approx(4.303 / math.sqrt(3), rel=1e-4)
    assert ci95(np.array([5.0])) == 0.0
    assert ci95(np.array([2.0, 2.0, 2.0, np.nan])) == 0.0


def _fill(store: Store, name: str, makespan: dict[str, float], quick: bool = True) -> None:
    """Plan ``name`` and store a fake done run for each spec: makespan by scheme, +seed noise."""
    sweep = get_sweep(name, quick=quick)
    specs = expand(sweep)
    store.register(sweep.name, sweep.variant, [(s.key, s.point) for s in specs])
    for s in specs:
        w = makespan.get(str(s.point.get("scheme")), 100.0) + s.seed + float(s.point.get("K", 0))
        out = Outcome(
            s.key,
            "done",
            {"makespan": w, "collisions": s.seed, "runtime_s": 0.1},
            None,
            "h",
            0.0,
            1.0,
        )
        store.record(s.kind, s.config, s.seed, out, "test")


def test_report_writes_csv_markdown_png_with_ci(tmp_path: Path) -> None:
    with Store(tmp_path / "r.sqlite") as st:
        _fill(st, "fig5", {"local": 200.0, "comm ideal": 100.0}, quick=False)
        _fill(st, "fig7", {})
        files = write_report(st, tmp_path / "out", reproduction=tmp_path / "docs" / "repro.md")
    assert [p.name for p in files.csv] == ["fig5.csv", "fig7.csv"]
    table = pd.read_csv(tmp_path / "out" / "fig5.csv")
    assert {"scheme", "K", "makespan_mean", "makespan_ci95", "makespan_n"} <= set(table.columns)
    row = table[(table["scheme"] == "local") & (table["K"] == 60)].iloc[0]
    # seeds 0..4 add 0..4: mean = 200 + 60 + 2, CI = t4 * sd / sqrt(5)
    assert row["makespan_mean"] == pytest.approx(262.0)
    assert row["makespan_ci95"] == pytest.approx(
        2.776 * np.std(range(5), ddof=1) / math.sqrt(5), rel=1e-3
    )
    assert row["makespan_n"] == 5
    md = (tmp_path / "out" / "fig5.md").read_text()
    rows = md_rows(md)
    assert rows[0][:2] == ["scheme", "K"]
    assert rows[[r[:2] for r in rows].index(["local", "60"])][:3] == ["local", "60", "262 ± 2"]
    for p in files.png:
        with Image.open(p) as im:
            assert im.format == "PNG" and im.size[0] > 300
    assert {p.name for p in files.png} == {"fig5.png", "fig7.png"}
    from bench.report import SECTION_BEGIN, SECTION_END

    section = (tmp_path / "out" / "reproduction.md").read_text().rstrip()  # a new file: marked
    want = f"{SECTION_BEGIN}\n{section}\n{SECTION_END}\n"
    assert (tmp_path / "docs" / "repro.md").read_text() == want


def test_fig5_claim_is_computed_from_the_runs(tmp_path: Path) -> None:
    with Store(tmp_path / "r.sqlite") as st:
        _fill(st, "fig5", {"local": 200.0, "comm ideal": 100.0}, quick=False)
        claim = claim_fig5(sweep_data(st, "fig5"))
    # K in {35..60}: gain = (W_local - W_comm) / W_local = 100 / (202 + K), averaged
    ks = [35, 40, 45, 50, 55, 60]
    want = float(np.mean([100 / (202 + k) for k in ks]))
    assert claim.ours.startswith(f"{100 * want:.2f}%")
    assert claim.verdict == ("reproduced" if abs(100 * want - 54.42) <= 10 else "refuted")
    ratio = float(np.mean([(202 + k) / (102 + k) - 1 for k in ks]))
    assert f"W_local / W_comm - 1 = {100 * ratio:.1f}%" in claim.ours
    assert claim.command == "agvbench sweep fig5; agvbench report"


def test_fig5_claim_fails_when_comm_is_worse(tmp_path: Path) -> None:
    with Store(tmp_path / "r.sqlite") as st:
        _fill(st, "fig5", {"local": 100.0, "comm ideal": 150.0})
        assert claim_fig5(sweep_data(st, "fig5")).verdict == "refuted"
        assert claim_fig8(None).verdict == "not run"


def test_failed_runs_are_excluded_from_means(tmp_path: Path) -> None:
    with Store(tmp_path / "r.sqlite") as st:
        sweep = get_sweep("smoke", quick=True)
        specs = expand(sweep)
        st.register(sweep.name, sweep.variant, [(s.key, s.point) for s in specs])
        for i, s in enumerate(specs):
            ok = i % 2 == 0
            st.record(
                s.kind,
                s.config,
                s.seed,
                Outcome(
                    s.key,
                    "done" if ok else "failed",
                    {"makespan": 10.0} if ok else {},
                    None if ok else "ValueError: x",
                    "h",
                    0.0,
                    1.0,
                ),
                "t",
            )
        data = sweep_data(st, "smoke")
    assert data is not None
    assert set(data.table["makespan_mean"]) == {10.0}
    assert data.table["makespan_n"].sum() == len(specs) // 2


def test_gap_table_shows_optimum_and_gaps(tmp_path: Path) -> None:
    from bench.report.gaps import gap_markdown

    sweep = get_sweep("gap", quick=True)
    specs = expand(sweep)
    with Store(tmp_path / "g.sqlite") as st:
        st.register(sweep.name, sweep.variant, [(s.key, s.point) for s in specs])
        for s in specs:
            if s.config["stage"] == "exact":
                m = {"cpsat_makespan": 40, "milp_makespan": 40, "cpsat_time_s": 0.5}
            elif s.config["stage"] == "heuristic":
                m = {"greedy_gap": 0.1, "sa_gap": 0.0, "sim_comm_makespan": 60}
                m["opt_makespan"] = 40
            else:
                continue  # the reference stage: its own test
            st.record(s.kind, s.config, s.seed, Outcome(s.key, "done", m, None, "h", 0, 1), "t")
        data = sweep_data(st, "gap")
    assert data is not None
    md = gap_markdown(data).split("####")[0]  # the small-set table, not the reference ones
    rows = [r for r in md_rows(md) if r[0] != "instance"]
    small = {s.point["instance"] for s in specs if s.config["stage"] != "reference"}
    assert len(rows) == len(small) == 4
    assert all("40" in r and "10.0%" in r and "0.0%" in r for r in rows)
    assert "greedy gap median 10.0%" in md and "simulated comm / W* mean 1.50" in md
    from bench.report.console import gap_tables  # the demo's: the same rows and titles

    exact, heur = gap_tables(data.table)
    assert exact.row_count == heur.row_count == 4
    assert [c.header for c in heur.columns][1:3] == ["greedy gap", "SA/LNS gap"]


def test_gap_report_has_each_sets_reference_gaps_with_registry_columns(tmp_path: Path) -> None:
    """Every shipped set with references gets a by-fleet table in the gap report (so in the
    reproduction section): mean gap to best and to bound per method, titled by the registry."""
    from bench.report.claims import reproduction_markdown
    from bench.report.gaps import gap_markdown

    sweep = get_sweep("gap", quick=True)
    specs = [s for s in expand(sweep) if s.config["stage"] == "reference"]
    assert {s.point["set"] for s in specs} == {"small", "medium", "paper"}
    with Store(tmp_path / "r.sqlite") as st:
        st.register(sweep.name, sweep.variant, [(s.key, s.point) for s in specs])
        seen: dict[str, int] = {}
        for s in specs:
            i = seen[s.point["set"]] = seen.get(s.point["set"], -1) + 1  # index within its set
            m = {"n_agents": 2, "n_tasks": 10, "ref_optimal": i % 2 == 0, "ref_gap": 0.05}
            m |= {"greedy_gap_best": 0.2, "greedy_gap_bound": 0.3 + 0.1 * (i % 2)}
            m |= {"sa_gap_best": 0.0, "sa_gap_bound": 0.1}
            st.record(s.kind, s.config, s.seed, Outcome(s.key, "done", m, None, "h", 0, 1), "t")
        data = sweep_data(st, "gap")
    assert data is not None
    md = gap_markdown(data)
    assert md in reproduction_markdown({"gap": data})
    for name in ("small", "medium", "paper"):
        table = md.split(f"references of the {name} set")[1].split("####")[0]
        head, *body = md_rows(table)
        assert head[5:] == [
            "greedy vs best",
            "greedy vs bound",
            "SA/LNS vs best",
            "SA/LNS vs bound",
        ]
        n = sum(s.point["set"] == name for s in specs)
        bound_gap = f"{100 * (0.3 + 0.1 * (n // 2) / n):.1f}%"
        optimal = str((n + 1) // 2)
        assert body == [["2", "10", str(n), optimal, "5.0%", "20.0%", bound_gap, "0.0%", "10.0%"]]


def test_turning_point_claim(tmp_path: Path) -> None:
    from bench.report.claims import claim_trend

    with Store(tmp_path / "t.sqlite") as st:
        _fill(st, "fig7", {})  # makespan = 100 + seed + K: rises with K from the start
        rising = claim_trend(sweep_data(st, "fig7"), "Fig. 7", "S")
    assert rising.verdict == "refuted" and "S=1: K*=10" in rising.ours
    assert claim_trend(None, "Fig. 7", "S").verdict == "not run"


def test_fig6_claim_has_both_bands_and_the_period_for_17(tmp_path: Path) -> None:
    from bench.report.claims_channel import claim_fig6

    w = {"local": 200.0, "comm": 190.0, "comm tdma": 150.0, "comm silent": 190.0}
    with Store(tmp_path / "6.sqlite") as st:
        _fill(st, "fig6", w, quick=False)
        c = claim_fig6(sweep_data(st, "fig6"))
    # W = base + seed (mean +2): gains vs local 202 at D = 25
    assert c.ours.startswith(f"contention: {100 * 10 / 202:.2f}% at D = 25")
    assert f"silent band: {100 * 10 / 202:.2f}%" in c.ours and "at 10 of 10 D" in c.ours
    assert f"tdma band: {100 * 50 / 202:.2f}% at D = 25" in c.ours
    assert "every D <= 50 slots" in c.ours and c.verdict == "refuted"


def test_fig7_claims_both_readings_and_broadcast(tmp_path: Path) -> None:
    from bench.report.claims_channel import claim_fig7

    with Store(tmp_path / "7.sqlite") as st:
        _fill(st, "fig7", {})
        claims = claim_fig7(sweep_data(st, "fig7"))
    assert [c.figure for c in claims] == [
        "Fig. 7 (reading K = 60)",
        "Fig. 7 (reading K = 10)",
        "Fig. 7 (reading K = 60 downlink=all)",
        "Fig. 7 (reading K = 10 downlink=all)",
    ]
    assert all(c.verdict != "not run" and "S=10: 1" in c.ours for c in claims)  # W has no S
    assert claims[0].verdict == "unresolved" and "agvbench sweep fig7 --quick" in claims[0].command


def test_quick_fig8_claim_is_judged_not_not_run(tmp_path: Path) -> None:
    with Store(tmp_path / "8.sqlite") as st:
        _fill(st, "fig8", {})  # W independent of C: C is never seen to help
        c = claim_fig8(sweep_data(st, "fig8"))
    assert c.verdict == "unresolved" and "K=30: 131 ± 2 at C=1, 131 ± 2 no contention" in c.ours


def test_report_shows_variants_bands_and_the_72_readings(tmp_path: Path) -> None:
    from bench.report.claims import reproduction_markdown

    with Store(tmp_path / "m.sqlite") as st:
        _fill(st, "fig6", {})
        _fill(st, "fig7", {})
        md = reproduction_markdown({n: d for n in ("fig6", "fig7") if (d := sweep_data(st, n))})
    flat = " ".join(md.split())
    assert "Reference without a channel: comm silent = 101 ± 2" in flat
    assert "Variant downlink=all:" in md and "Variant nan" not in md
    assert "D \\ scheme | comm | comm tdma |" in flat
    assert "| S = 2 throughput peak read as the crossover | C=60, D=2 | K = 72 |" in flat


def test_figures_keep_modes_and_variants_apart(tmp_path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from bench.report.figures_channel import fig6, heat

    with Store(tmp_path / "f.sqlite") as st:
        _fill(st, "fig6", {"comm": 190.0, "comm tdma": 150.0})
        _fill(st, "fig7", {})
        d6, d7 = sweep_data(st, "fig6"), sweep_data(st, "fig7")
    fig = fig6(d6, plt)
    labels = [ln.get_label() for ln in fig.axes[0].get_lines()]
    assert "comm, contention C = S = 1" in labels and "comm tdma (contention-free)" in labels
    for ln in fig.axes[0].get_lines():  # one point per D on a mode's line, never two
        xs = list(ln.get_xdata())
        assert len(xs) == len(set(xs)) or ln.get_label().endswith("(no D)")
    fig = heat(d7, plt, "S", "Fig. 7")
    for ln in fig.axes[1].get_lines():  # the downlink=all variant is not mixed into a line
        xs = list(ln.get_xdata())
        assert len(xs) == len(set(xs))
    plt.close("all")


def test_table_reference_gaps_command(cli: Runner) -> None:
    """``agvbench table reference-gaps``: the by-fleet table of a set computed directly; the
    small set's references are all optimal, so the gap to best is the gap to the bound."""
    r = cli("table", "reference-gaps", "--sets", "small", "--methods", "greedy")
    assert r.code == 0, r.err
    head, *body = md_rows(r.out)
    refs = ["K", "tasks", "n", "optimal", "(best - bound) / best"]
    assert head == [*refs, "greedy vs best", "greedy vs bound"]
    assert [(row[0], row[1]) for row in body] == [(k, m) for k in "234" for m in ("4", "8", "12")]
    assert all(row[2] == row[3] == "2" and row[4] == "0.0%" and row[5] == row[6] for row in body)
    assert any(row[5] != "0.0%" for row in body)
    bad = cli("table", "reference-gaps", "--sets", "small,nope")
    assert bad.code == 2 and "--sets" in bad.err and len(bad.err.strip().splitlines()) == 1


def test_table_bound_probes_command(cli: Runner) -> None:
    """``agvbench table bound-probes``: the small set is all optimal (an empty table); a bad
    set name is a one-line error naming --sets."""
    r = cli("table", "bound-probes", "--sets", "small")
    assert r.code == 0, r.err
    head, *body = md_rows(r.out)
    assert head[:4] == ["instance", "K", "best", "a-priori bound"] and body == []
    bad = cli("table", "bound-probes", "--sets", "nope")
    assert bad.code == 2 and "--sets" in bad.err and len(bad.err.strip().splitlines()) == 1


def test_bound_probe_row_of_a_travel_bound_entry() -> None:
    """A K = 2 medium entry: the stored plan travels at least the route LP, and its makespan
    is at least its travel / K."""
    from bench.report.bound_probes import probe
    from instances.build_sets import SETS_DIR

    row = probe(str(SETS_DIR / "medium" / "medium-s1-k2-m16.json"), 1.0, 5)
    name, k, best, bound, travel_k, lp_k, over = row[:7]
    assert (name, k) == ("medium-s1-k2-m16", 2)
    assert float(lp_k) <= float(travel_k) <= best and bound <= best
    assert not over.startswith("-")
    assert row[8] == "route LP binds" or row[8] == "-" or row[8][0] in "+-"


def test_gap_table_and_figure_never_guess_an_optimum(tmp_path: Path) -> None:
    """An instance without a proven W* shows [bound, best] and the gap interval, never an
    unproven makespan as W*; the figure's bars are the table's gap numbers."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from bench.report.figures import _gap_fig
    from bench.report.gaps import gap_markdown

    sweep = get_sweep("gap", quick=True)
    specs = [s for s in expand(sweep) if s.config["stage"] == "heuristic"]
    proven = specs[0].point["instance"]
    with Store(tmp_path / "g.sqlite") as st:
        st.register(sweep.name, sweep.variant, [(s.key, s.point) for s in specs])
        for i, s in enumerate(specs):
            m: dict[str, object] = {"ref_best": 44, "ref_bound": 40, "greedy_gap": None}
            m.update(greedy_gap_best=0.1, greedy_gap_bound=0.21, cpsat_makespan=44)
            if s.point["instance"] == proven:
                m.update(opt_makespan=40, greedy_gap=0.05 * (i + 1), ref_best=40)
            st.record(s.kind, s.config, s.seed, Outcome(s.key, "done", m, None, "h", 0, 1), "t")
        data = sweep_data(st, "gap")
    assert data is not None
    rows = [r for r in md_rows(gap_markdown(data).split("####")[0]) if r[0] != "instance"]
    assert len(rows) == 4
    for r in rows:
        if proven.endswith(r[0]):
            assert r[3] == "40" and r[8].endswith("%") and "[" not in r[8]
        else:  # the W* column and the greedy gap
            assert r[3] == "[40, 44]" and r[8] == "[10.0%, 21.0%]"
    t = data.table[data.table["set"].isna()] if "set" in data.table else data.table
    fig = _gap_fig(data, plt)
    heights = [p.get_height() for p in fig.axes[0].patches]
    want = list(100 * t["greedy_gap_mean"].astype(float))
    assert len(heights) == len(want)
    for h, w in zip(heights, want, strict=True):
        assert (h != h and w != w) or abs(h - w) < 1e-9  # NaN (no W*) or the same number
    plt.close(fig)
