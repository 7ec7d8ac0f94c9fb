"""Packaging: the extras agree with what CI installs, and the README's
Python examples run as written."""

from __future__ import annotations

import pathlib
import re

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


def requirement_lines(path):
    lines = [l.split("#")[0].strip() for l in path.read_text().splitlines()]
    return {l for l in lines if l}


def test_dev_extra_is_requirements_dev_without_the_build_tool():
    tomllib = pytest.importorskip("tomllib")
    project = tomllib.loads((ROOT / "py" / "pyproject.toml").read_text())["project"]
    extras = project["optional-dependencies"]
    req = requirement_lines(ROOT / "py" / "requirements-dev.txt")
    core = set(project["dependencies"])
    assert set(extras["dev"]) == {r for r in req if not r.startswith("maturin")} - core
    # CI installs every extra it tests: the gym extra is in the dev one.
    assert set(extras["gym"]) <= set(extras["dev"])
    assert set(extras) >= {"gym", "ray", "dev"}


def python_blocks(section):
    """The ```python blocks of README.md's `## section` (up to the next `## `)."""
    text = (ROOT / "README.md").read_text()
    start = text.index(f"\n## {section}\n")
    end = text.find("\n## ", start + 1)
    body = text[start : end if end >= 0 else None]
    return re.findall(r"```python\n(.*?)```", body, flags=re.S)


@pytest.mark.parametrize("section", ["Python quick start", "Reinforcement learning (gmrnav.gym)"])
def test_readme_examples_run(section, tmp_path, monkeypatch, capsys):
    blocks = python_blocks(section)
    assert blocks, f"README.md's section {section!r} has no python example"
    monkeypatch.chdir(tmp_path)  # the examples write their files here
    scope = {"__name__": "__readme__"}
    for code in blocks:
        exec(compile(code, f"README.md ({section})", "exec"), scope)
