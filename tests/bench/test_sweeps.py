"""Sweep definitions: expansion, labels, keys, and the quick/full versions."""

from __future__ import annotations

import json

import pytest

from bench.experiments.keys import canonical
from bench.experiments.plan import Axis, Block, Sweep, expand, set_path
from bench.experiments.runner import unique
from bench.experiments.sweeps import SCHEMES, SWEEPS, get_sweep
from instances.build_sets import SETS_DIR as SETS
from instances.errors import InputError

REF_KEYS = ("best_makespan", "lower_bound", "status")


def test_expand_is_the_grid_product_with_labels_and_paths() -> None:
    """Variants merge partial configs; a run carries its settings in one compact form
    whatever their spelling (the planner part's scheme is the flat ``scheme``)."""
    sweep = Sweep(
        name="x",
        title="x",
        figure="table",
        metrics=("makespan",),
        blocks=(
            Block(
                "episode",
                {"sim": {"mrta": "sa"}},
                (
                    Axis(
                        "scheme",
                        ("a", "b"),
                        variants={
                            "a": {"sim": {"scheme": "local"}},
                            "b": {"sim": {"planner": {"scheme": "comm"}, "sigma": 0.1}},
                        },
                    ),
                    Axis("K", (2, 5, 10), paths=("instance.agents",)),
                ),
                seeds=(0, 1),
                point={"fixed": 1},
            ),
        ),
    )
    specs = expand(sweep)
    assert len(specs) == 2 * 3 * 2
    b10 = [s for s in specs if s.point == {"fixed": 1, "scheme": "b", "K": 10}]
    assert [s.seed for s in b10] == [0, 1]
    assert b10[0].config == {
        "sim": {"mrta": "sa", "scheme": "comm", "sigma": 0.1},
        "instance": {"agents": 10},
    }
    assert len({s.key for s in specs}) == len(specs)
    # the base is not mutated by expansion
    assert sweep.blocks[0].base == {"sim": {"mrta": "sa"}}


def test_set_path_creates_parents() -> None:
    c: dict[str, object] = {"a": {"b": 1}}
    set_path(c, "a.c.d", 2)
    assert c == {"a": {"b": 1, "c": {"d": 2}}}


def test_axis_checks_itself() -> None:
    with pytest.raises(ValueError):
        Axis("K", ())
    with pytest.raises(ValueError):
        Axis("s", ("a",), variants={"b": {}})
    with pytest.raises(ValueError):
        Axis("K", (1,))


@pytest.mark.parametrize("name", list(SWEEPS))
def test_every_sweep_plans_json_configs_and_quick_is_smaller(name: str) -> None:
    full, quick = get_sweep(name), get_sweep(name, quick=True)
    assert (full.variant, quick.variant) == ("full", "quick")
    nf, nq = len(unique(expand(full))), len(unique(expand(quick)))
    assert 0 < nq < nf
    for spec in expand(full):
        canonical(spec.config)  # JSON-able, no NaN


def test_paper_grids() -> None:
    fig5 = get_sweep("fig5")
    pts = {(s.point["scheme"], s.point["K"]) for s in expand(fig5)}
    ks = {k for _, k in pts}
    assert {2, 30, 60, 80, 100} <= ks and min(ks) == 2
    assert [p for p in SCHEMES if p in {q for q, _ in pts}] == list(SCHEMES)  # all, in order
    assert len({p for p, _ in pts}) == 7
    assert all(
        len({s.seed for s in expand(fig5) if s.point == p}) == 20
        for p in [{"scheme": "local", "K": 60}]
    )
    fig8 = get_sweep("fig8")
    grid = {(s.point["C"], s.point["K"]) for s in expand(fig8)}
    paper_c = {1, 2, 4, 6, 8, 10, 20, 40, 60}  # the paper's 9 x 8 = 72, plus 120, 240, 10000
    assert len({(c, k) for c, k in grid if c in paper_c}) == 72
    assert {c for c, _ in grid} == paper_c | {120, 240, 10_000}
    fig7 = expand(get_sweep("fig7"))
    assert {s.point["K"] for s in fig7} == {2, 5, 10, 20, 30, 40, 50, 60}
    assert {s.point["K"] for s in fig7 if "extra" in s.point} == {10, 60}
    broadcast = [s for s in fig7 if s.point.get("extra") == "downlink=all"]
    assert broadcast and all(s.config["sim"]["channel"]["downlink"] == "all" for s in broadcast)
    assert all(
        s.config["sim"]["channel"]["C"] == 60 and s.config["sim"]["channel"]["D"] == 2 for s in fig7
    )
    fig6 = expand(get_sweep("fig6"))
    assert all(s.config["instance"]["agents"] == 60 for s in fig6)
    contention = [s for s in fig6 if s.point.get("scheme") == "comm"]
    assert len({(s.point["D"], s.seed) for s in contention}) == 12 * 5 + 5 * 15
    assert all(
        s.config["sim"]["channel"]["C"] == s.config["sim"]["channel"]["S"] == 1 for s in contention
    )
    modes = {s.point["scheme"]: s.config["sim"].get("channel", {}).get("model") for s in fig6}
    assert modes["comm tdma"] == "tdma" and modes["comm silent"] == "silent"


def test_identical_runs_are_shared_between_sweeps() -> None:
    fig5_local60 = {
        s.key for s in expand(get_sweep("fig5")) if s.point == {"scheme": "local", "K": 60}
    }
    fig6_local = {s.key for s in expand(get_sweep("fig6")) if s.point == {"scheme": "local"}}
    assert len(fig5_local60) == 20 and fig5_local60 == fig6_local


@pytest.mark.parametrize("name", ["fig4", "fig5", "fig6", "fig7", "fig8"])
def test_full_figures_have_five_seeds_per_point_and_twenty_at_verdict_points(name: str) -> None:
    from bench.experiments.paper_sweeps import VERDICT_SEEDS

    seeds: dict[str, set[int]] = {}
    for spec in expand(get_sweep(name)):
        seeds.setdefault(canonical(spec.point), set()).add(spec.seed)
    assert seeds and all(v in ({0, 1, 2, 3, 4}, set(VERDICT_SEEDS)) for v in seeds.values())
    assert len(VERDICT_SEEDS) >= 20
    if name != "fig4":  # closed form: no verdict points
        assert any(v == set(VERDICT_SEEDS) for v in seeds.values())


def test_verdict_points_and_variants_of_the_figure_sweeps() -> None:
    from bench.experiments.paper_sweeps import (
        LITERAL,
        VERDICT_D6,
        VERDICT_K5,
        VERDICT_SEEDS,
    )

    def twenty(name: str) -> list[dict[str, object]]:
        got: dict[str, set[int]] = {}
        for spec in expand(get_sweep(name)):
            got.setdefault(canonical(spec.point), set()).add(spec.seed)
        return [json.loads(p) for p, v in got.items() if v == set(VERDICT_SEEDS)]

    fig5 = twenty("fig5")
    assert {(p["scheme"], p["K"]) for p in fig5 if "extra" not in p} == {
        (s, k) for s in SCHEMES for k in VERDICT_K5
    }
    assert {(p["scheme"], p["K"]) for p in fig5 if p.get("extra") == LITERAL} == {
        ("local", 60),
        ("comm ideal", 60),
    }
    literal = [s for s in expand(get_sweep("fig5")) if s.point.get("extra") == LITERAL]
    assert all(
        s.config["sim"]["astar_heuristic"] == "manhattan" and s.config["sim"]["count_self"] is False
        for s in literal
    )
    fig6 = twenty("fig6")
    assert {p["D"] for p in fig6 if p["scheme"] == "comm"} == set(VERDICT_D6)
    assert {60, 80, 100, 150} <= {s.point.get("D") for s in expand(get_sweep("fig6"))}
    fig7 = twenty("fig7")
    assert {(p["K"], p.get("extra")) for p in fig7 if p["S"] == 10} >= {
        (10, None),
        (60, None),
        (10, "downlink=all"),
        (60, "downlink=all"),
        (60, LITERAL),
    }


def test_sensitivity_sweep_moves_one_parameter_per_setting() -> None:
    from bench.experiments.sensitivity import SETTINGS

    specs = expand(get_sweep("sensitivity"))
    assert {s.point["setting"] for s in specs} == set(SETTINGS)
    assert {s.point["figure"] for s in specs} == {"fig5", "fig6", "fig7", "fig8"}
    for s in specs:
        for field, value in SETTINGS[s.point["setting"]]["sim"].items():
            assert s.config["sim"][field] == value
    assert {"collision_delay=1", "collision_jitter=0", "congestion_delay=6", "literal A*"} <= set(
        SETTINGS
    )


def test_sensitivity_sweep_plans_the_points_every_verdict_row_reads() -> None:
    """Per setting: Fig. 5 every scheme at K 2-60 (sigma, S = 2 and trend rows), Fig. 6's
    contention curve over the D* row's grid, Fig. 7 every listed S at 4 K (trend) and its
    downlink=all and fallback=local readings at their own K; no literal-A* variant (it is a
    setting); 10 seeds, 6 at the trend-only K = 2."""
    from bench.experiments.paper_sweeps import FALLBACK, LITERAL
    from bench.experiments.sensitivity import SENSITIVITY_SEEDS, SETTINGS, TREND_SEEDS

    specs = expand(get_sweep("sensitivity"))
    assert len({s.key for s in specs}) == 3636  # docs/results/sweeps.md
    got: dict[tuple[object, ...], set[int]] = {}
    for s in specs:
        p = s.point
        at = (p["setting"], p["figure"], p.get("scheme"), p.get("extra"), p.get("K"), p.get("D"))
        got.setdefault((*at, p.get("S"), p.get("C")), set()).add(s.seed)
    assert LITERAL not in {k[3] for k in got} and {k[3] for k in got} > {None}

    def seeds(*at: object) -> set[int]:  # (setting, figure, scheme, extra, K, D, S)
        return got.get((*at, None), set())

    for setting in SETTINGS:
        for scheme in SCHEMES:
            assert seeds(setting, "fig5", scheme, None, 2, None, None) == set(TREND_SEEDS)
            for k in (10, 20, 60):
                assert seeds(setting, "fig5", scheme, None, k, None, None) == set(SENSITIVITY_SEEDS)
        for d in (2, 5, 25, 60, 150):
            assert seeds(setting, "fig6", "comm", None, None, d, None) == set(SENSITIVITY_SEEDS)
        assert seeds(setting, "fig6", f"comm {FALLBACK}", None, None, 25, None)
        for s_ in (1, 2, 10, 20):
            assert seeds(setting, "fig7", "comm", None, 2, None, s_) == set(TREND_SEEDS)
            for k in (10, 20, 60):
                assert seeds(setting, "fig7", "comm", None, k, None, s_) == set(SENSITIVITY_SEEDS)
            for k in (10, 60):
                assert seeds(setting, "fig7", "comm", "downlink=all", k, None, s_)
            assert seeds(setting, "fig7", "comm", FALLBACK, 60, None, s_)
            assert not seeds(setting, "fig7", "comm", FALLBACK, 10, None, s_)


def test_unknown_sweep_is_an_input_error() -> None:
    with pytest.raises(InputError, match="unknown sweep"):
        get_sweep("fig9")


def test_mrta_choice_changes_configs_and_variant() -> None:
    sa, greedy = get_sweep("fig5", quick=True), get_sweep("fig5", quick=True, mrta="greedy")
    assert greedy.variant == "quick+greedy" and sa.variant == "quick"  # SA is the default
    assert all(s.config["sim"]["mrta"] == "greedy" for s in expand(greedy))
    assert all(s.config["sim"]["mrta"] == "sa" for s in expand(sa))
    assert not {s.key for s in expand(greedy)} & {s.key for s in expand(sa)}
    gap = expand(get_sweep("gap", quick=True))
    assert all(s.config["sim"]["mrta"] == "sa" for s in gap if "sim" in s.config)
    with pytest.raises(InputError, match="unknown method 'optimal'"):
        get_sweep("fig5", mrta="optimal")
    with pytest.raises(InputError, match="no online task assigner"):
        get_sweep("smoke", quick=True, mrta="cpsat")


def test_gap_sweep_plans_every_referenced_set_with_its_entries() -> None:
    """Every shipped set with a references.json is in the gap sweep (all of its referenced
    instances in the full version), each run carrying its instance's entry."""
    from bench.references import load_references

    full = [s for s in expand(get_sweep("gap")) if s.config["stage"] == "reference"]
    for name in ("small", "medium", "paper"):
        refs = load_references(SETS / name)
        mine = [s for s in full if s.point["set"] == name]
        assert {s.point["instance"] for s in mine} == set(refs)
        for s in mine:
            entry = refs[s.point["instance"]]
            assert s.config["reference"] == {k: entry[k] for k in REF_KEYS}
            assert s.config["instance"]["file"].endswith(f"{name}/{s.point['instance']}.json")


def test_reference_stage_gaps_are_the_excess_over_best_and_bound() -> None:
    from bench.experiments.files import reference_cases
    from bench.experiments.gap_sweep import compared_methods
    from bench.experiments.runs import gap_run

    # an open entry (the quick cases, 16 tasks, are all proven since the time-indexed bound)
    case = reference_cases("medium", quick=False)["medium-s0-k2-m24"]
    best, bound = case["reference"]["best_makespan"], case["reference"]["lower_bound"]
    assert bound < best  # an open reference: the two gaps differ
    config = {"stage": "reference", "methods": compared_methods(("greedy", "sa"), True), **case}
    m = gap_run(config, 0)
    for method in ("greedy", "sa"):
        w = m[f"{method}_makespan"]
        assert w >= bound and m[f"{method}_valid"] is True
        assert m[f"{method}_gap_best"] == pytest.approx((w - best) / best)
        assert m[f"{method}_gap_bound"] == pytest.approx((w - bound) / bound)
    assert m["ref_gap"] == pytest.approx((best - bound) / best) and m["ref_optimal"] is False
