"""The reproductions of issue 28 ("hostile input, round two"), each through ``agvbench``:
exit 2 with one line naming the field, never exit 70, and nothing written or replaced."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from tests.bench.conftest import SETS, Runner, assert_one_line_error

SMALL = SETS / "small" / "small-s0-k2-m4.json"


def _doc() -> dict[str, Any]:
    return json.loads(SMALL.read_text())


def _write(tmp_path: Path, doc: Any, name: str = "x.json") -> Path:
    p = tmp_path / name
    p.write_text(json.dumps(doc) if not isinstance(doc, str) else doc)
    return p


# ------------------------------------------------------------------ numbers in files
def _task0(d: dict[str, Any]) -> dict[str, Any]:
    return d["batches"][0]["lines"][0]["tasks"][0]  # type: ignore[no-any-return]


@pytest.mark.parametrize(
    ("edit", "field"),
    [
        (lambda d: _task0(d).__setitem__("t_p", 2**63), "tasks[0].t_p"),
        (lambda d: d["params"].__setitem__("refill_time", 2**63), "params.refill_time"),
        (lambda d: _task0(d).__setitem__("deadline", 10**30), "tasks[0].deadline"),
        (lambda d: _task0(d).__setitem__("tau", 2**64), "tasks[0].tau"),
        (lambda d: d["agents"][0].__setitem__("capacity", 10**20), "agents[0].capacity"),
        (lambda d: d["agents"][0].__setitem__("stock", 10**9 + 1), "agents[0].stock"),
    ],
)
@pytest.mark.parametrize("cmd", ["validate", "solve", "simulate"])
def test_integers_past_their_range_are_refused_by_every_reader(
    cli: Runner, tmp_path: Path, edit: Any, field: str, cmd: str
) -> None:
    d = _doc()
    edit(d)
    r = cli(cmd, _write(tmp_path, d))
    assert_one_line_error(r, field, "must be at most 1,000,000,000")


def test_the_largest_documented_time_is_accepted(cli: Runner, tmp_path: Path) -> None:
    d = _doc()
    _task0(d)["deadline"] = 10**9
    _task0(d)["tau"] = 10**9
    assert cli("validate", _write(tmp_path, d)).code == 0


def test_a_plan_with_times_past_2_53_is_refused(cli: Runner, tmp_path: Path) -> None:
    plan = {"format": "agvbench-plan", "version": 1, "sequences": [[0]], "makespan": 2**60}
    r = cli("validate", SMALL, "--plan", _write(tmp_path, plan))
    assert_one_line_error(r, "makespan", "must be at most")


@pytest.mark.parametrize(
    "text",
    [
        '{"format": "agvbench-instance", "format": "agvbench-instance", "version": 1}',
        '{"format": "agvbench-instance", "version": 1, "width": 999, "width": 7}',
    ],
)
def test_duplicate_json_keys_are_refused(cli: Runner, tmp_path: Path, text: str) -> None:
    assert_one_line_error(cli("validate", _write(tmp_path, text)), "duplicate key")


def test_a_duplicate_key_deep_inside_is_refused(cli: Runner, tmp_path: Path) -> None:
    text = SMALL.read_text().replace('"t_p": ', '"t_p": 5, "t_p": ', 1)
    assert_one_line_error(cli("validate", _write(tmp_path, text)), "duplicate key 't_p'")


def test_a_float_version_is_refused(cli: Runner, tmp_path: Path) -> None:
    d = _doc()
    d["version"] = 1.0
    assert_one_line_error(cli("validate", _write(tmp_path, d)), "version", "integer")


def test_non_ascii_digits_are_not_ids(cli: Runner, tmp_path: Path) -> None:
    plan = {
        "format": "agvbench-plan",
        "version": 1,
        "sequences": [[0, 1, 2], [3, 4, 5]],
        "resupply": {"\u0663": 0},
    }
    r = cli("validate", SMALL, "--plan", _write(tmp_path, plan))
    assert_one_line_error(r, "resupply", "not a non-negative integer id")


def test_non_ascii_digits_in_a_station_layout_file_are_refused(tmp_path: Path) -> None:
    from instances.errors import InputError
    from instances.maps import read_station_file, resolve_map

    gm = resolve_map("room-32-32-4.map")
    layout = tmp_path / "l.txt"
    layout.write_text("0 1 \u0662\n")
    with pytest.raises(InputError, match="expected 'TYPE X Y'"):
        read_station_file(layout, gm)


# ------------------------------------------------------------------ numbers in flags
@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (("sweep", "smoke", "--quick", "--no-report", "--lease", "1e308"), "--lease: must be <="),
        (("simulate", SMALL, "--mrta", "greedy", "--map-horizon", "2147483648"), "--map-horizon"),
        (("simulate", SMALL, "--hold-slots", "99999999999999999999"), "--hold-slots"),
        (("simulate", SMALL, "--select", "65"), "--select: must be <= 64"),
        (("simulate", SMALL, "--sigma", "0.5", "--select", "99999999999999999999"), "--select"),
        (("simulate", SMALL, "--radius", "5000"), "--radius"),
        (
            ("solve", SMALL, "--method", "cpsat", "--param", "threads=99999999999999999999"),
            "--param threads",
        ),
        (("table", "exact", "--threads", "99999999999999999999"), "--threads"),
        (("references", "medium", "--threads", "99999999999999999999"), "--threads"),
        (("sweep", "smoke", "--quick", "--workers", "99999999999999999999"), "--workers"),
        (("generate", "--preset", "small", "--deadline-slack", "1e308"), "--deadline-slack"),
        (("generate", "--preset", "small", "--name", "n" * 3000), "--name"),
        (("simulate", "gen:small,agents=99999999999999999999"), "--agents"),
        (("mapd", "x.map", "--pd", "x.pd", "--frequency", "1e-320"), "--frequency"),
        (("mapd", "x.map", "--pd", "x.pd", "--tasks", "2147483648"), "--tasks: must be <="),
        (("channel", "trace", "--slots", "nan"), "--slots"),
        (("solve", SMALL, "--param", "time_limit=nan"), "--param time_limit"),
    ],
)
def test_numeric_flags_past_their_range_are_one_line(
    cli: Runner, tmp_path: Path, argv: tuple[Any, ...], needle: str
) -> None:
    before = sorted(tmp_path.iterdir())
    assert_one_line_error(cli(*argv, *_db(argv, tmp_path)), needle)
    assert sorted(tmp_path.iterdir()) == before


def _db(argv: tuple[Any, ...], tmp_path: Path) -> tuple[str, ...]:
    return ("--db", str(tmp_path / "s.sqlite")) if argv[0] == "sweep" else ()


def test_every_numeric_flag_has_a_documented_range() -> None:
    from bench.cli import command
    from bench.cli.limits import numeric_kind, range_of
    from instances.limits import INT64_MAX

    missing, seen = [], 0

    def walk(cmd: Any, path: tuple[str, ...]) -> None:
        nonlocal seen
        if hasattr(cmd, "commands"):
            for name, sub in cmd.commands.items():
                walk(sub, (*path, name))
            return
        for p in cmd.params:
            kind = numeric_kind(p)
            if kind is None or p.param_type_name != "option":
                continue
            seen += 1
            r = range_of(" ".join(path), max(p.opts, key=len), kind)
            if r is None or not -INT64_MAX <= r.lo <= r.hi <= INT64_MAX:
                missing.append((path, p.opts))
            elif "(range: " not in (p.help or ""):
                missing.append((path, "help", p.opts))
            elif isinstance(p.default, int | float) and not isinstance(p.default, bool):
                try:
                    r.check(p.default, "default")
                except ValueError:
                    missing.append((path, "default", p.opts, p.default))

    walk(command().load_all(), ())
    assert seen > 60 and missing == []


def test_a_zero_standard_error_has_no_z_score(cli: Runner) -> None:
    r = cli("channel", "repro", "--mc-slots", "2")
    assert r.code == 0, r.err
    assert "n/a" in r.out


@pytest.mark.parametrize(
    "argv",
    [
        ("table", "schemes", "--seeds", ""),
        ("table", "sim-gap", "--seeds", ""),
        ("table", "sa-sets", "--seeds", ""),
        ("table", "exact", "--agents", ""),
        ("table", "schemes", "--agents", ""),
        ("table", "sa-floor", "--agents", ""),
    ],
)
def test_an_empty_value_list_is_not_an_empty_table(cli: Runner, argv: tuple[str, ...]) -> None:
    assert_one_line_error(cli(*argv), argv[-2], "expected K")


def test_table_sa_on_a_missing_set_dir(cli: Runner, tmp_path: Path) -> None:
    r = cli("table", "sa", "--set-dir", tmp_path / "nope")
    assert_one_line_error(r, "--set-dir", "no such folder")


def test_generate_set_check_on_a_missing_root(cli: Runner, tmp_path: Path) -> None:
    r = cli("generate-set", "--check", "--root", tmp_path / "nope")
    assert_one_line_error(r, "--root", "no such directory")


def test_generated_numbers_past_the_file_limits_are_never_written(
    cli: Runner, tmp_path: Path
) -> None:
    out = tmp_path / "x.json"
    argv = ("--preset", "small", "--deadline-slack", "999", "--t-p", "100000000:100000000")
    assert_one_line_error(cli("generate", *argv, "-o", out), "deadline", "must be at most")
    assert not out.exists()


@pytest.mark.parametrize(
    "argv",
    [
        ("generate", "--preset", "small", "-o", "{long}.json"),
        ("solve", str(SMALL), "-o", "{long}.json"),
        ("simulate", str(SMALL), "--events", "{long}.jsonl"),
        ("channel", "trace", "-o", "{long}.npz"),
        ("table", "sim-gap", "-o", "{long}.md"),
        ("sweep", "smoke", "--quick", "--db", "{long}.sqlite"),
        ("report", "--db", str(SMALL), "--out", "{long}"),
    ],
)
def test_a_file_name_past_255_bytes_is_refused_before_any_work(
    cli: Runner, tmp_path: Path, argv: tuple[str, ...]
) -> None:
    long = str(tmp_path / ("n" * 300))
    r = cli(*(a.format(long=long) for a in argv))
    assert_one_line_error(r, "longer than 255 bytes")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    "argv",
    [
        ("table", "sa-sets", "--seeds", "99999999999999999999"),
        ("table", "sa", "--extra-seeds", "99999999999999999999"),
        ("table", "sim-gap", "--seeds", "9223372036854775808"),
    ],
)
def test_a_list_value_past_int64_is_refused_before_work(cli: Runner, argv: tuple[str, ...]) -> None:
    """Found by the campaign (tests/hostile_campaign.py): a seed of 10^20 in a list flag was
    taken, and the table ran its minutes of work before anything could overflow."""
    assert_one_line_error(cli(*argv), argv[-2], "must be <=")
