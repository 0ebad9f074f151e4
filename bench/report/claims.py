"""The reproduction section: each of the paper's claims (:mod:`bench.report.paper`) judged
from our runs by a paired test on per-seed differences (:mod:`bench.report.paired`), with the
command that made them and, where the sensitivity sweep is stored, the verdict under each
parameter the paper leaves open. 'Ours' is always computed, never copied. The channel
figures (6-8) are judged in :mod:`bench.report.claims_channel`."""

from __future__ import annotations

import numpy as np
import pandas as pd

from bench.experiments.paper_sweeps import LITERAL
from bench.experiments.sensitivity import POINTS
from bench.experiments.sweeps import EXTENDED, REPRODUCTION
from bench.report.aggregate import SweepData, select, values
from bench.report.channel import crossover_k
from bench.report.claims_channel import CHANNEL_ROWS, readings_72
from bench.report.gaps import gap_markdown
from bench.report.paired import NOT_RUN, combine_all, direction, paired
from bench.report.paper import PAPER
from bench.report.sensitivity import (
    Outcomes,
    sensitivity_markdown,
    sensitivity_outcomes,
    verdict_range,
)
from bench.report.tables import md_table, pivot_markdown, status_line
from bench.report.verdicts import (
    Claim,
    Judge,
    Outcome,
    Row,
    cube,
    levels,
    numeric,
    series,
    trend,
    variant_runs,
)
from sim.channel import ChannelConfig


def command(d: SweepData | None, sweep: str | None) -> str:
    """The commands that produce a claim's runs and report (the variant actually stored)."""
    if d is None and sweep is None:
        return "agvbench report (closed form)"
    name = d.sweep.name if d is not None else sweep
    variant = d.sweep.variant if d is not None else "full"
    flags = (" --quick" if variant.startswith("quick") else "") + (
        " --mrta sa" if variant.endswith("+sa") else ""
    )
    return f"agvbench sweep {name}{flags}; agvbench report"


# ---------------------------------------------------------------- Fig. 4 (closed form)
def judge_fig4a(runs: pd.DataFrame) -> Outcome | None:
    a = select(runs, panel="a")
    if not len(a) or "throughput" not in a:
        return None
    k = values(a, "K")[-1]
    sub = select(a, K=k).groupby("D")["throughput"].first()
    sub = sub.sort_index(key=lambda i: pd.to_numeric(i))
    eta = sub.to_numpy(float)
    rising = bool(np.all(np.diff(eta) > 0))
    curve = ", ".join(f"D={float(dd):g}: {e:.3g}" for dd, e in zip(sub.index, eta, strict=True))
    return Outcome("reproduced" if rising else "refuted", f"at K = {k}: {curve}", _EXACT)


_EXACT = "closed form (exact, no sampling)"


def judge_fig4c() -> Outcome:
    n = PAPER["fig4c"].numbers
    single = ChannelConfig(int(n["C"]), 1, int(n["D"]))
    xs = {
        s: crossover_k(single, ChannelConfig(int(n["C"]), s, int(n["D"]))) for s in (2, 3, 4, 5, 10)
    }
    ours = ", ".join(f"S={s}: K={k}" for s, k in xs.items())
    k2 = xs[2]
    if k2 == n["K"]:
        return Outcome("reproduced", ours, _EXACT)
    by = f"{abs((k2 or 0) - n['K']):g} AGVs" if k2 is not None else "no crossover"
    return Outcome("refuted", f"{ours}; S = 2 crosses {by} from 72 (readings: table below)", _EXACT)


# ---------------------------------------------------------------- Fig. 5
def _fig5(runs: pd.DataFrame) -> pd.DataFrame:
    return cube(runs, ["scheme", "K"])


def judge_fig5(runs: pd.DataFrame) -> Outcome | None:
    n, c = PAPER["fig5"].numbers, _fig5(runs)
    ks = [k for k in levels(c, "local") if n["K_above"] < k <= n["K_max"]]
    ks = [k for k in ks if k in levels(c, "comm ideal")]
    w = series(c, *[("local", k) for k in ks], *[("comm ideal", k) for k in ks])
    if not ks or not len(w):
        return None
    lo, co = w[:, : len(ks)], w[:, len(ks) :]
    test = paired(100 * ((lo - co) / lo).mean(axis=1))
    ratio = 100 * float((lo / co - 1).mean())
    verdict, far = numeric(test, n["gain_pct"], "%")
    at = ", ".join(f"{k:g}" for k in ks)
    ours = f"{test.mean:.2f}% at K = {at} (W_local / W_comm - 1 = {ratio:.1f}%); {far}"
    failed = cube(runs, ["scheme", "K"], "failed")
    capped = series(failed, *[("local", k) for k in ks]) if len(failed) else np.empty((0, 0))
    if capped.size and capped.mean() > 0:
        ours += (
            f"; local hit the slot cap in {100 * capped.mean():.0f}% of these runs (its "
            "makespan is then the cap, so the gain is a lower bound)"
        )
    return Outcome(verdict, ours, f"gain per seed {test.text(unit='%')}")


def judge_fig5_beyond10(runs: pd.DataFrame) -> Outcome | None:
    k0, c = PAPER["fig5_beyond10"].numbers["K"], _fig5(runs)
    verdicts, ours, tests = [], [], []
    for scheme in ("uncontrolled", "local"):
        ks = [k for k in levels(c, scheme) if k0 <= k <= 60]
        w = series(c, *[(scheme, k) for k in ks])
        if len(ks) < 2 or not len(w):
            return None
        slope = paired(np.polyfit(np.asarray(ks), w.T, 1)[0])
        verdicts.append(direction(slope))
        ours.append(f"{scheme}: W {'rises' if slope.mean > 0 else 'falls'} {slope.mean:+.2f}/AGV")
        tests.append(f"{scheme} slope over K = {', '.join(f'{k:g}' for k in ks)}: {slope.text()}")
    return Outcome(combine_all(verdicts), "; ".join(ours), "; ".join(tests))


def _loss(c: pd.DataFrame, scheme: str, ref: str, ks: list[float]) -> np.ndarray:
    """Per seed: mean over ``ks`` of (W_scheme - W_ref) / W_ref."""
    w = series(c, *[(scheme, k) for k in ks], *[(ref, k) for k in ks])
    if not len(w):
        return np.empty(0)
    a, b = w[:, : len(ks)], w[:, len(ks) :]
    return np.asarray(((a - b) / b).mean(axis=1))


def _common(c: pd.DataFrame, schemes: tuple[str, ...], k_min: float) -> list[float]:
    sets = [set(levels(c, s)) for s in schemes]
    return sorted(k for k in set.intersection(*sets) if k >= k_min) if sets else []


def judge_fig5_sigma(runs: pd.DataFrame) -> Outcome | None:
    k_min, c = PAPER["fig5_sigma"].numbers["K_min"], _fig5(runs)
    verdicts, ours, tests = [], [], []
    for sigma in ("comm sigma=0.1", "comm sigma=0.3"):
        ks = _common(c, ("local", "comm ideal", sigma), k_min)
        if not ks:
            return None
        w = series(c, *[(x, k) for x in ("local", "comm ideal", sigma) for k in ks])
        if not len(w):
            return None
        lo, ideal, sig = (w[:, i * len(ks) : (i + 1) * len(ks)] for i in range(3))
        a, b = ((lo - ideal) / ideal).mean(axis=1), ((sig - ideal) / ideal).mean(axis=1)
        test = paired(100 * (a - b))
        verdicts.append(direction(test))
        ours.append(f"{sigma}: loss {100 * b.mean():.1f}% vs local's {100 * a.mean():.1f}%")
        tests.append(f"{sigma}: local's loss - its loss {test.text(unit=' pp')}")
    ks_text = ", ".join(f"{k:g}" for k in ks)
    return Outcome(combine_all(verdicts), f"{'; '.join(ours)} (K = {ks_text})", "; ".join(tests))


def judge_fig5_duplication(runs: pd.DataFrame) -> Outcome | None:
    k_min, c = PAPER["fig5_duplication"].numbers["K_min"], _fig5(runs)
    verdicts, ours, tests = [], [], []
    for sigma in ("0.1", "0.3"):
        one, two = f"comm sigma={sigma}", f"comm sigma={sigma} S=2"
        ks = _common(c, (one, two), k_min)
        gain = -_loss(c, two, one, ks) if ks else np.empty(0)  # (W_S1 - W_S2) / W_S1
        if not len(gain):
            return None
        test = paired(100 * gain)
        verdicts.append(direction(test))
        ours.append(f"sigma={sigma}: S = 2 {100 * gain.mean():+.1f}% shorter")
        tests.append(f"sigma={sigma}: (W_S1 - W_S2) / W_S1 {test.text(unit=' pp')}")
    return Outcome(combine_all(verdicts), "; ".join(ours), "; ".join(tests))


def trend_judge(group: str, label: str = "") -> Judge:
    """Every curve of ``group`` has an interior turning point in K (paired, see trend)."""

    def judge(runs: pd.DataFrame) -> Outcome | None:
        c = cube(runs, [group, "K"])
        curves = sorted({k[0] for k in c.columns}, key=lambda v: (isinstance(v, str), v))
        found = [trend(c, g, f"{label}{g:g}" if label else str(g)) for g in curves]
        got = [f for f in found if f is not None]
        if not got:
            return None
        return Outcome(
            combine_all([v for v, _, _ in got]),
            "; ".join(o for _, o, _ in got),
            "paired per curve: " + "; ".join(t for _, _, t in got),
        )

    return judge


# ---------------------------------------------------------------- the rows
ROWS: tuple[Row, ...] = (
    Row("fig4a", "fig4", judge_fig4a),
    Row("fig4c", None, None),
    Row("fig5", "fig5", judge_fig5),
    Row("fig5", "fig5", judge_fig5, variant_runs(LITERAL), " literal A*"),
    Row("fig5_beyond10", "fig5", judge_fig5_beyond10),
    Row("fig5_sigma", "fig5", judge_fig5_sigma),
    Row("fig5_duplication", "fig5", judge_fig5_duplication),
    Row("trend", "fig5", trend_judge("scheme"), fill=(("figure", "Fig. 5"), ("what", "scheme"))),
    *CHANNEL_ROWS,
    Row("trend", "fig7", trend_judge("S", "S="), fill=(("figure", "Fig. 7"), ("what", "S"))),
)


# the sweeps whose runs the simulator makes: the sensitivity sweep's parameters act on them
# only (Fig. 4 is the channel's closed form, exact)
SIMULATED = frozenset(POINTS)


def row_id(row: Row) -> str:
    return f"{row.key}{row.label}{dict(row.fill).get('figure', '')}"


def judge_all(frames: dict[str, pd.DataFrame]) -> dict[str, Outcome | None]:
    """Every row's outcome on ``frames`` (sweep name -> its runs)."""
    out: dict[str, Outcome | None] = {}
    for row in ROWS:
        if row.sweep is None:
            out[row_id(row)] = judge_fig4c() if row.key == "fig4c" else None
            continue
        runs = frames.get(row.sweep)
        if runs is None or not len(runs) or row.judge is None:
            out[row_id(row)] = None
            continue
        picked = row.runs(runs)
        out[row_id(row)] = row.judge(picked) if len(picked) else None
    return out


def _figure(row: Row) -> str:
    fill = dict(row.fill)
    figure = PAPER[row.key].figure.format(**fill)
    if not row.label:
        return figure
    return figure[:-1] + row.label + ")" if figure.endswith(")") else f"{figure} ({row.label[1:]})"


def all_claims(datas: dict[str, SweepData], sensitivity: dict[str, Outcomes] | None = None
               ) -> list[Claim]:  # fmt: skip
    """The reproduction table's rows; ``sensitivity`` maps each setting of the sensitivity
    sweep to its outcomes (:func:`judge_all` on that setting's runs)."""
    got = judge_all({n: d.runs for n, d in datas.items()})
    claims = []
    for row in ROWS:
        p, fill = PAPER[row.key], dict(row.fill)
        out = got[row_id(row)]
        verdict = out.verdict if out else NOT_RUN
        d = datas.get(row.sweep) if row.sweep else None
        claims.append(
            Claim(
                _figure(row),
                p.claim.format(**fill),
                p.paper,
                out.ours if out else "-",
                out.test if out else "-",
                verdict,
                verdict_range(row_id(row), verdict, sensitivity)
                if row.sweep in SIMULATED
                else "- (closed form)",
                p.how,
                command(d, p.sweep or row.sweep),
            )
        )
    return claims


def _cells(c: Claim) -> tuple[str, ...]:
    return (c.figure, c.claim, c.paper, c.ours, c.test, c.verdict, c.sensitivity, c.how, c.command)


def regenerate() -> str:
    """The two commands of the reproduction and the report that writes this section."""

    def run(names: tuple[str, ...]) -> str:
        sweep = "agvbench sweep {} --db F --no-report --workers 2"
        if len(names) == 1:
            return sweep.format(names[0])
        return f"for s in {' '.join(names)}; do {sweep.format('$s')}; done"

    return (
        f"The reproduction's main part (the table but its 'sensitivity' column; timed, at "
        f"most 30 minutes): `{run(REPRODUCTION)}`; its extended part (the 'sensitivity' "
        f"column and table, untimed): `{run(EXTENDED)}`; both "
        "into one store F, then `agvbench report --db F --out DIR --reproduction "
        "docs/benchmarks.md` writes this section (figures: `DIR/<sweep>.png`; sweep "
        "definitions and timings: docs/results/sweeps.md)."
    )


def versions(datas: dict[str, SweepData]) -> str:
    """The code version of the runs behind the section: one, or which sweep ran at which."""
    by: dict[str, list[str]] = {}
    for name, d in datas.items():
        got = sorted(set(d.runs["version"].dropna())) if "version" in d.runs else []
        for v in got or ["?"]:
            by.setdefault(str(v), []).append(name)
    if len(by) == 1:
        return f"Every run is from code version `{next(iter(by))}`."
    each = "; ".join(f"`{v}` ({', '.join(names)})" for v, names in sorted(by.items()))
    return f"The runs are from {len(by)} code versions, not one: {each}." if by else ""


def reproduction_markdown(datas: dict[str, SweepData]) -> str:
    """The reproduction section: every claim judged, then the figure-shaped tables."""
    sens_data = datas.get("sensitivity")
    sens = sensitivity_outcomes(sens_data, judge_all) if sens_data is not None else None
    claims = all_claims(datas, sens)
    variants = ", ".join(f"{n}: {d.sweep.variant}" for n, d in datas.items()) or "none"
    head = ["figure", "claim", "paper", "ours", "test (paired, per seed)", "verdict"]
    lines = [
        "## Reproduction of the paper's Section 5 claims",
        "",
        "Generated by `agvbench report` from the results store (sweep variants: "
        f"{variants}). 'Paper' is the number in the paper's text (its figures are blank "
        "in our copy); 'ours' is computed from our runs, never copied, and no default was "
        "tuned to meet the paper. Every scheme at one seed shares its instance and channel "
        "trace, so each verdict is a paired test on per-seed differences at the verdict "
        "points (20 seeds in the full sweeps): the paired-t 95% CI with its p-value, and "
        "the exact sign test (wins+/losses-) as a check. A numeric claim is reproduced when "
        "the paper's number lies inside our CI and refuted when outside (the row says by "
        "how much); a directional claim is reproduced when the CI lies on the claimed side "
        "of 0, refuted when on the other, unresolved when it contains 0. No tolerance "
        "decides a verdict. 'Sensitivity' is the verdict under each setting of the "
        "sensitivity sweep (`agvbench sweep sensitivity`: one parameter the paper leaves "
        "open moved to an end of its range, 10 seeds). " + regenerate() + " " + versions(datas),
        "",
        md_table(
            [*head, "sensitivity", "how ours is computed", "command"],
            [list(_cells(c)) for c in claims],
        ),
        "",
        "### Fig. 4(c): readings that would put the crossover at K = 72",
        "",
        readings_72(),
    ]
    if sens_data is not None:
        labels = {row_id(r): _figure(r) for r in ROWS if r.sweep is not None}
        lines += ["", sensitivity_markdown(sens_data, sens or {}, labels).rstrip()]
    for name in ("gap", "fig5", "fig6", "fig7", "fig8"):
        d = datas.get(name)
        pivot = (pivot_markdown(d) or gap_markdown(d)) if d is not None else ""
        if pivot and d is not None:
            lines += [
                "",
                f"### {d.sweep.title} ({d.sweep.variant})",
                "",
                status_line(d) + ". Cells: mean ± 95% CI over seeds (n in the sweep's CSV).",
                "",
                pivot.rstrip(),
            ]
    return "\n".join(lines) + "\n"
