"""Reports: CI arithmetic, CSV/markdown/PNG output, and the reproduction claims."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from PIL import Image
from scipy import stats

from bench.experiments.records import Outcome
from bench.experiments.store import Store
from bench.experiments.sweeps import SCHEMES, expand, get_sweep
from bench.report import write_report
from bench.report.aggregate import ci95, sweep_data
from bench.report.claims import judge_fig5
from bench.report.claims_channel import judge_fig8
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
    row = table[(table["scheme"] == "local") & (table["K"] == 55)].iloc[0]
    # a grid point: seeds 0..4 add 0..4: mean = 200 + 55 + 2, CI = t4 * sd / sqrt(5)
    assert row["makespan_mean"] == pytest.approx(257.0)
    assert row["makespan_ci95"] == pytest.approx(
        2.776 * np.std(range(5), ddof=1) / math.sqrt(5), rel=1e-3
    )
    assert row["makespan_n"] == 5
    md = (tmp_path / "out" / "fig5.md").read_text()
    rows = md_rows(md)
    assert rows[0][:2] == ["scheme", "K"]
    got = rows[[r[:2] for r in rows].index(["local", "55"])]
    assert got[rows[0].index("makespan")] == "257 ± 2"
    verdict = table[(table["scheme"] == "local") & (table["K"] == 60)].iloc[0]
    assert verdict["makespan_n"] == 20  # a verdict point: 20 seeds, the grid's 5 among them
    for p in files.png:
        with Image.open(p) as im:
            assert im.format == "PNG" and im.size[0] > 300
    assert {p.name for p in files.png} == {"fig5.png", "fig7.png"}
    from bench.report import SECTION_BEGIN, SECTION_END

    section = (tmp_path / "out" / "reproduction.md").read_text().rstrip()  # a new file: marked
    want = f"{SECTION_BEGIN}\n{section}\n{SECTION_END}\n"
    assert (tmp_path / "docs" / "repro.md").read_text() == want


def test_fig5_claim_is_a_paired_test_at_the_verdict_points(tmp_path: Path) -> None:
    with Store(tmp_path / "r.sqlite") as st:
        _fill(st, "fig5", {"local": 200.0, "comm ideal": 100.0}, quick=False)
        data = sweep_data(st, "fig5")
    assert data is not None
    out = judge_fig5(data.runs)
    assert out is not None
    # verdict K in (30, 60] with 20 seeds: 40 and 60; per seed gain = mean of 100 / (200+s+K)
    gains = [100 * np.mean([100 / (200 + s + k) for k in (40, 60)]) for s in range(20)]
    ref = stats.ttest_1samp(gains, 0.0).confidence_interval(0.95)
    assert out.ours.startswith(f"{np.mean(gains):.2f}% at K = 40, 60")
    assert out.verdict == "refuted" and f"lies {54.42 - ref.high:.2f} pp above our CI" in out.ours
    assert "paired t, n = 20" in out.test and "sign 20+/0-" in out.test
    ratio = float(np.mean([(200 + s + k) / (100 + s + k) - 1 for s in range(20) for k in (40, 60)]))
    assert f"W_local / W_comm - 1 = {100 * ratio:.1f}%" in out.ours


def _runs(rows: list[dict[str, object]]) -> pd.DataFrame:
    return pd.DataFrame([{**r, "status": "done"} for r in rows])


def test_fig5_gain_inside_the_ci_is_reproduced_and_pairing_matters() -> None:
    rng = np.random.default_rng(3)
    rows = []
    for seed in range(20):
        hard = 400 + 300 * rng.random()  # the instance: shared by both schemes at this seed
        for k in (40, 60):
            gain = 0.5442 + rng.normal(0, 0.02)
            rows += [
                {"scheme": "local", "K": k, "seed": seed, "makespan": hard},
                {"scheme": "comm ideal", "K": k, "seed": seed, "makespan": hard * (1 - gain)},
            ]
    out = judge_fig5(_runs(rows))
    assert out is not None and out.verdict == "reproduced" and "inside our CI" in out.ours
    # 5 seeds (the grid) beside the 20 verdict seeds are left out of the test
    grid = [{"scheme": s, "K": 45, "seed": i, "makespan": 1.0} for s in SCHEMES for i in range(5)]
    assert judge_fig5(_runs(rows + grid)).test == out.test


def test_fig5_claim_fails_when_comm_is_worse(tmp_path: Path) -> None:
    with Store(tmp_path / "r.sqlite") as st:
        _fill(st, "fig5", {"local": 100.0, "comm ideal": 150.0})
        data = sweep_data(st, "fig5")
    assert data is not None
    out = judge_fig5(data.runs)
    assert out is not None and out.verdict == "refuted" and "above our CI" in out.ours
    assert judge_fig8(pd.DataFrame()) is None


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
    from bench.report.claims import trend_judge

    with Store(tmp_path / "t.sqlite") as st:
        _fill(st, "fig7", {})  # makespan = 100 + seed + K: rises with K from the start
        data = sweep_data(st, "fig7")
    assert data is not None
    rising = trend_judge("S", "S=")(data.runs)
    assert rising is not None and rising.verdict == "refuted"
    assert "S=1: K* = 10 (at the edge)" in rising.ours
    rows = [
        {"scheme": "x", "K": k, "seed": s, "makespan": (k - 20) ** 2 + s + 0.1 * (s * k % 7)}
        for k in (2, 10, 20, 60)
        for s in range(20)
    ]
    dip = trend_judge("scheme")(_runs(rows))
    assert dip is not None and dip.verdict == "reproduced" and "x: K* = 20" in dip.ours


def test_fig6_claim_lists_the_readings_that_reach_17(tmp_path: Path) -> None:
    from bench.report.claims_channel import gain_judge, judge_reservation

    w = {"local": 200.0, "comm": 190.0, "comm tdma": 165.0, "comm silent": 190.0}
    with Store(tmp_path / "6.sqlite") as st:
        _fill(st, "fig6", w, quick=False)
        data = sweep_data(st, "fig6")
    assert data is not None
    out = gain_judge("comm")(data.runs)
    assert out is not None and out.verdict == "refuted"
    # W = base + seed (seeds 0-19 at the verdict D): gains 10 / (200 + s) and 35 / (200 + s)
    assert out.ours.startswith(f"{np.mean([1000 / (200 + s) for s in range(20)]):.2f}% at D = 25")
    assert "inside the CI of: no swept curve and D" in out.ours
    res = judge_reservation(data.runs)
    assert res is not None and res.verdict == "reproduced" and "D=150" in res.ours


def test_fig7_readings_on_the_paper_downlink_and_broadcast(tmp_path: Path) -> None:
    from bench.report.claims import all_claims

    with Store(tmp_path / "7.sqlite") as st:
        _fill(st, "fig7", {})
        data = sweep_data(st, "fig7")
    assert data is not None
    claims = {c.figure: c for c in all_claims({"fig7": data})}
    for name in ("Fig. 7 (reading K = 60)", "Fig. 7 (reading K = 60 downlink=all)"):
        c = claims[name]  # W has no S: every difference is 0, nothing is shown
        assert c.verdict == "unresolved" and "S=10: 1" in c.ours and "n = 3" in c.test
        assert "agvbench sweep fig7 --quick" in c.command
    assert claims["Fig. 7 (reading K = 10)"].verdict == "unresolved"


def test_fig7_reading_k60_reproduced_when_10_beats_its_neighbours() -> None:
    from bench.report.claims_channel import judge_fig7_k60

    rng = np.random.default_rng(1)
    rows = [
        {
            "scheme": "comm",
            "K": 60,
            "S": s,
            "seed": i,
            "makespan": 500 + abs(s - 10) * 5 + rng.normal(0, 3),
        }
        for s in (1, 2, 5, 10, 20, 30)
        for i in range(20)
    ]
    out = judge_fig7_k60(_runs(rows))
    assert out is not None and out.verdict == "reproduced" and out.ours.startswith("S* = 10")


def test_quick_fig8_claim_is_judged_not_not_run(tmp_path: Path) -> None:
    with Store(tmp_path / "8.sqlite") as st:
        _fill(st, "fig8", {})  # W independent of C: C is never seen to help
        data = sweep_data(st, "fig8")
    assert data is not None
    c = judge_fig8(data.runs)
    assert c is not None and c.verdict == "unresolved" and "C 1 -> 10 gains 0.0%" in c.ours


def test_fig8_saturation_is_tested_within_the_papers_c_range() -> None:
    rows = []
    for i in range(20):
        for k in (20, 40, 60):
            for c, w in ((1, 900), (8, 850), (60, 700), (240, 690)):  # gains late: no saturation
                rows.append({"scheme": "comm", "K": k, "C": c, "seed": i, "makespan": w + i})
    out = judge_fig8(_runs(rows))
    assert out is not None and out.verdict == "refuted" and "C 8 -> 60" in out.ours


def test_report_shows_variants_bands_and_the_72_readings(tmp_path: Path) -> None:
    from bench.report.claims import reproduction_markdown

    with Store(tmp_path / "m.sqlite") as st:
        _fill(st, "fig6", {})
        _fill(st, "fig7", {})
        _fill(st, "sensitivity", {})
        names = ("fig6", "fig7", "sensitivity")
        md = reproduction_markdown({n: d for n in names if (d := sweep_data(st, n))})
    flat = " ".join(md.split())
    assert "Reference without a channel: comm silent = 101 ± 2" in flat
    assert "Variant downlink=all:" in md and "Variant nan" not in md
    assert "D \\ scheme | comm | comm fallback=local | comm tdma |" in flat
    assert "| S = 2 throughput peak read as the crossover | C=60, D=2 | K = 72 |" in flat
    assert "n = 1," not in md  # a single seed never prints a CI (no '± 0')
    assert "### Sensitivity: the verdict points" in md and "| collision_delay=1 |" in flat
    assert "holds at 1 of 1 settings" in md or "flips at 1 of 1" in md


def test_reproduction_names_its_two_commands_and_the_runs_code_version(tmp_path: Path) -> None:
    """The section says which command makes the main part and which the extended one, and the
    code version of its runs: one, or each version with its sweeps (never hidden)."""
    from bench.report.claims import reproduction_markdown

    with Store(tmp_path / "v.sqlite") as st:
        _fill(st, "fig6", {})
        _fill(st, "sensitivity", {})
        one = reproduction_markdown(
            {n: d for n in ("fig6", "sensitivity") if (d := sweep_data(st, n))}
        )
        spec = next(s for s in expand(get_sweep("fig7", quick=True)))
        out = Outcome(spec.key, "done", {"makespan": 1.0}, None, "h", 0.0, 1.0)
        st.register("fig7", "quick", [(spec.key, spec.point)])
        st.record(spec.kind, spec.config, spec.seed, out, "abc1234")
        names = ("fig6", "fig7", "sensitivity")
        two = reproduction_markdown({n: d for n in names if (d := sweep_data(st, n))})
    flat = " ".join(one.split())
    sweep = "agvbench sweep $s --db F --no-report --workers 2"
    main = "for s in gap fig4 fig5 fig6 fig7 fig8"
    assert f"main part (the table but its 'sensitivity' column; timed, at most 30 minutes): " \
        f"`{main}; do {sweep}; done`" in flat  # fmt: skip
    assert "extended part (the 'sensitivity' column and table, untimed): " \
        "`agvbench sweep sensitivity --db F --no-report --workers 2`" in flat  # fmt: skip
    assert "Every run is from code version `test`." in flat
    fig4a = next(r for r in md_rows(one) if r[0] == "Fig. 4(a)")  # no open parameter acts
    assert fig4a[6] == "- (closed form)"
    sigma = next(r for r in md_rows(one) if r[0] == "Fig. 5 (sigma)")  # fig5 not stored here
    assert sigma[5] == "not run" and sigma[6] == "flips at 1 of 1: refuted at collision_delay=1"
    flat = " ".join(two.split())
    assert "from 2 code versions, not one: `abc1234` (fig7); `test` (fig6, sensitivity)." in flat


def test_verdict_range_says_where_a_verdict_flips() -> None:
    from bench.report.sensitivity import verdict_range
    from bench.report.verdicts import Outcome

    sens = {
        "a": {"r": Outcome("refuted", "", "")},
        "b": {"r": Outcome("unresolved", "", "")},
        "c": {"r": None},
    }
    assert verdict_range("r", "refuted", sens) == "flips at 1 of 2: unresolved at b"
    assert verdict_range("r", "unresolved", {"b": sens["b"]}) == "holds at 1 of 1 settings"
    assert verdict_range("x", "refuted", sens) == "- (its points are not in the sensitivity sweep)"
    assert verdict_range("r", "refuted", None).startswith("- (sensitivity sweep not")


def test_quick_sensitivity_gives_every_simulated_row_its_range(tmp_path: Path) -> None:
    """Every row the simulator judges has a verdict range from the quick sensitivity sweep; the
    literal-A* rows (a setting of the sweep) name the row that carries them; the status line
    counts a run planned at two points (fig7 S = 1, K = 60 and fig8 C = 60, K = 60) once."""
    from bench.report.claims import SIMULATED, reproduction_markdown

    names = ("fig5", "fig6", "fig7", "fig8", "sensitivity")
    with Store(tmp_path / "s.sqlite") as st:
        for n in names:
            _fill(st, n, {"local": 200.0, "comm ideal": 100.0})
        datas = {n: d for n in names if (d := sweep_data(st, n))}
        md = reproduction_markdown(datas)
    claims = [r for r in md_rows(md) if len(r) == 9 and r[0].startswith(("Fig. 5", "Fig. 6",
              "Fig. 7", "Fig. 8", "Key finding", "Reservation", "S's influence"))]  # fmt: skip
    sens = datas["sensitivity"]
    keys = expand(get_sweep("sensitivity", quick=True))
    assert len(keys) > len({s.key for s in keys}) == sens.planned  # shared runs exist
    flat = " ".join(md.split())
    assert f"{sens.planned} runs done, 0 failed, of {sens.planned} planned" in flat
    assert len(claims) >= 20 and {"fig5", "fig6", "fig7", "fig8"} == SIMULATED
    for row in claims:
        assert "not in the sensitivity sweep" not in row[6] and row[6] != "-", row
        if "literal A*" in row[0]:
            carrier = "Fig. 5" if row[0].startswith("Fig. 5") else "Fig. 7 (reading K = 60)"
            assert row[6] == f"is the sweep's setting 'literal A*': carried by the {carrier} " \
                "row (not run there)"  # fmt: skip
        else:
            assert row[6].startswith(("holds at 1 of 1", "flips at 1 of 1")), row


def test_a_row_carried_by_a_setting_shows_the_carriers_verdict_there() -> None:
    from bench.report.claims import ROWS, row_id, sensitivity_cell
    from bench.report.verdicts import Outcome

    literal = next(r for r in ROWS if r.key == "fig5" and r.label == " literal A*")
    main = next(r for r in ROWS if r.key == "fig5" and not r.label)
    sens = {"literal A*": {row_id(main): Outcome("refuted", "", "")}, "x": {}}
    assert sensitivity_cell(literal, "refuted", sens) == (
        "is the sweep's setting 'literal A*': carried by the Fig. 5 row, refuted there (as here)"
    )
    assert sensitivity_cell(literal, "unresolved", sens).endswith("refuted there (here unresolved)")
    assert sensitivity_cell(literal, "refuted", None) == "- (sensitivity sweep not in the store)"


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


def test_gap_whiskers_stop_at_zero() -> None:
    """A gap is never negative; with n = 3 the t interval of its mean reached below 0."""
    from bench.report.figures import _cut_at_zero

    low, high = _cut_at_zero(pd.Series([10.0, 30.0, np.nan]), pd.Series([12.4, 5.0, np.nan]))
    assert list(low[:2]) == [10.0, 5.0] and list(high[:2]) == [12.4, 5.0]
    assert np.isnan(low[2]) and np.isnan(high[2])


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
    fig.canvas.draw()  # the legend beside the axes (it covered a bar), with each series' n
    leg = fig.axes[0].get_legend()
    assert leg.get_window_extent().x0 >= fig.axes[0].get_window_extent().x1
    n = sorted({int(v) for v in t["greedy_gap_n"] if v > 0})
    assert f"greedy (n = {n[0]}" in " ".join(x.get_text() for x in leg.get_texts())
    many = "mean over seeds, whiskers: 95% CI (cut at 0)"
    assert leg.get_title().get_text() == ("one seed: no CI" if n == [1] else many)
    plt.close(fig)
