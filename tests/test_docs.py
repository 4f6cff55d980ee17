"""Every Python snippet of the README and docs/ runs as written, on its own."""

import re
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).parent.parent
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]


def blocks(language):
    out = []
    for page in PAGES:
        text = page.read_text()
        for m in re.finditer(rf"^```{language}\n(.*?)^```", text, re.S | re.M):
            line = text[:m.start()].count("\n") + 1
            out.append(pytest.param(m.group(1), id=f"{page.name}:{line}"))
    return out


@pytest.mark.parametrize("code", blocks("python"))
def test_python_snippet_runs(code, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)  # a snippet that writes files writes them here
    exec(compile(code, "<snippet>", "exec"), {"__name__": "__snippet__"})


@pytest.mark.parametrize("text", blocks("toml"))
def test_toml_snippet_is_a_valid_configuration(text):
    from coursekeeper.apps.campaign import validate_campaign
    from coursekeeper.apps.config import validate

    data = tomllib.loads(text)
    if "campaign" in data or "grid" in data:
        validate_campaign(data)
    else:
        validate(data)


def test_there_are_snippets():
    assert len(blocks("python")) >= 4 and len(blocks("toml")) >= 1
