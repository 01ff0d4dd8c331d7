"""Every ```python block of README.md and docs/*.md runs, in page order, as a reader would paste it
(the command lines run in tests/test_docs_commands.py).

The blocks of one page share a namespace (later blocks build on earlier ones) and run in a
fresh working directory. A block that cannot run in the suite (minutes of compute, a cluster)
is preceded by ``<!-- skip-test: why -->``; use it sparingly, and shrink the example first.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PAGES = sorted([ROOT / "README.md", *(ROOT / "docs").glob("*.md")])
BLOCK = re.compile(r"^(?P<skip><!-- skip-test: [^>]+ -->\n)?```python\n(?P<code>.*?)^```$", re.MULTILINE | re.DOTALL)


def python_blocks(page: Path) -> list[tuple[int, str, bool]]:
    """(line, code, skipped) of every python block of a page."""
    text = page.read_text()
    return [(text.count("\n", 0, m.start("code")) + 1, m["code"], bool(m["skip"])) for m in BLOCK.finditer(text)]


def test_every_page_with_code_is_collected():
    assert "python-api.md" in {p.name for p in PAGES if python_blocks(p)}
    assert python_blocks(ROOT / "README.md"), "README's Python example must be tested"


@pytest.mark.parametrize("page", [p for p in PAGES if python_blocks(p)], ids=lambda p: p.name)
def test_python_blocks_run(page, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    monkeypatch.syspath_prepend(str(tmp_path))
    namespace: dict = {"__name__": f"docs_{page.stem}"}
    for line, code, skipped in python_blocks(page):
        if skipped:
            continue
        try:
            exec(compile(code, f"{page.name}:{line}", "exec"), namespace)  # running the examples is the test
        except Exception as exc:
            raise AssertionError(
                f"{page.relative_to(ROOT)}, block at line {line}: {type(exc).__name__}: {exc}"
            ) from exc
