"""What ships: no test file and no argparse script inside a package that pyproject installs
(benchmarks and dev scripts live in the top-level ``benchmarks/``, the CLI is typer's)."""

from __future__ import annotations

import ast
import fnmatch
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def installed_roots(root: Path) -> list[Path]:
    """Top-level folders matched by ``[tool.setuptools.packages.find] include``."""
    conf = tomllib.loads((root / "pyproject.toml").read_text(encoding="utf-8"))
    include = conf["tool"]["setuptools"]["packages"]["find"]["include"]
    return sorted(
        d
        for d in root.iterdir()
        if (d / "__init__.py").is_file() and any(fnmatch.fnmatch(d.name, p) for p in include)
    )


def uses_argparse(path: Path) -> bool:
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import) and any(a.name == "argparse" for a in node.names):
            return True
        if isinstance(node, ast.ImportFrom) and node.module == "argparse":
            return True
    return False


def offenders(root: Path) -> list[str]:
    """Every test file, conftest or argparse module under an installed package folder (all
    of it: an editable install makes a sub-folder importable even without ``__init__.py``)."""
    bad = []
    for pkg in installed_roots(root):
        for f in sorted(pkg.rglob("*.py")):
            name = f.relative_to(root).as_posix()
            if fnmatch.fnmatch(f.name, "test_*.py") or f.name == "conftest.py":
                bad.append(f"{name}: a test file")
            elif uses_argparse(f):
                bad.append(f"{name}: an argparse script")
    return bad


def test_no_test_file_or_argparse_script_is_installed() -> None:
    names = [p.name for p in installed_roots(ROOT)]
    assert names == ["bench", "heuristics", "instances", "models", "sim"]
    assert offenders(ROOT) == []


def test_the_walk_finds_what_it_forbids(tmp_path: Path) -> None:
    (tmp_path / "pyproject.toml").write_text(
        '[tool.setuptools.packages.find]\ninclude = ["pkg*"]\n', encoding="utf-8"
    )
    (tmp_path / "pkg").mkdir()
    (tmp_path / "pkg" / "__init__.py").write_text("")
    (tmp_path / "pkg" / "ok.py").write_text("import json\n")
    (tmp_path / "pkg" / "timing").mkdir()  # no __init__.py: still inside the package folder
    (tmp_path / "pkg" / "timing" / "test_x.py").write_text("")
    (tmp_path / "pkg" / "timing" / "tool.py").write_text("from argparse import ArgumentParser\n")
    (tmp_path / "other").mkdir()  # not installed
    (tmp_path / "other" / "__init__.py").write_text("import argparse\n")
    assert offenders(tmp_path) == [
        "pkg/timing/test_x.py: a test file",
        "pkg/timing/tool.py: an argparse script",
    ]
