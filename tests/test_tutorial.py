"""docs/tutorial.md is true: its Python blocks run, in order, in a fresh directory."""

import re
from pathlib import Path

import pytest

TUTORIAL = Path(__file__).resolve().parent.parent / "docs" / "tutorial.md"


def _blocks() -> list[str]:
    return re.findall(r"```python\n(.*?)```", TUTORIAL.read_text(), re.S)


def test_the_tutorial_has_code():
    assert len(_blocks()) >= 5


@pytest.mark.slow
def test_the_tutorial_runs(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    for i, block in enumerate(_blocks()):
        code = compile(block, f"docs/tutorial.md block {i + 1}", "exec")
        exec(code, namespace)  # noqa: S102 - our own documentation, not model data
    assert (tmp_path / "out" / "controller.json").exists()
    assert (tmp_path / "pad_then_dock.png").stat().st_size > 10_000
