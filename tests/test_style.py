"""Lint and format: ruff, configured in pyproject.toml, over the whole repository (CI runs it with the tests)."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def ruff(*args: str) -> subprocess.CompletedProcess:
    exe = shutil.which("ruff")
    cmd = [exe] if exe else [sys.executable, "-m", "ruff"]
    return subprocess.run([*cmd, *args], cwd=ROOT, capture_output=True, text=True, check=False)


@pytest.fixture(scope="module", autouse=True)
def _needs_the_sources():
    if not (ROOT / "pyproject.toml").is_file():
        pytest.skip("not a source checkout")


def test_ruff_lint_is_clean():
    proc = ruff("check", ".", "--output-format", "concise")
    assert proc.returncode == 0, proc.stdout + proc.stderr


def test_ruff_format_is_applied():
    proc = ruff("format", "--check", ".")
    assert proc.returncode == 0, proc.stdout + proc.stderr


def test_every_noqa_says_why():
    """An exception to the linter is justified where it stands: ``# noqa: F401 - why``, or a comment line above.

    (RUF100, enabled in pyproject.toml, fails the lint on a noqa that silences nothing.)
    """
    files = subprocess.run(["git", "ls-files", "*.py"], cwd=ROOT, capture_output=True, text=True).stdout.split()
    if not files:
        pytest.skip("not a git checkout")
    unexplained = []
    for name in files:
        if name == "tests/test_style.py":  # this test's own strings
            continue
        lines = (ROOT / name).read_text().splitlines()
        for i, line in enumerate(lines):
            if "# noqa" not in line or " - " in line.split("# noqa", 1)[1]:
                continue
            above = i - 1
            while above >= 0 and "# noqa" in lines[above]:  # a run of lines shares the comment above it
                above -= 1
            if above < 0 or not lines[above].strip().startswith("#"):
                unexplained.append(f"{name}:{i + 1}: {line.strip()}")
    assert not unexplained, "\n".join(unexplained)


def test_tests_that_start_processes_are_marked_slow():
    """``pytest -m 'not slow'`` is the quick loop: a test running a subprocess carries the mark."""
    import ast

    unmarked = []
    for path in sorted((ROOT / "tests").glob("test_*.py")):
        if path.name == "test_style.py":  # git and ruff, a second each
            continue
        for node in ast.parse(path.read_text()).body:
            if not (isinstance(node, ast.FunctionDef) and node.name.startswith("test")):
                continue
            body = ast.unparse(node)
            starts = any(k in body for k in ("subprocess.run", "subprocess.Popen", "Popen(", "evo("))
            if starts and not any("slow" in ast.unparse(d) for d in node.decorator_list):
                unmarked.append(f"{path.name}::{node.name}")
    assert not unmarked, unmarked
