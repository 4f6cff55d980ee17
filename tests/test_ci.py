"""CI runs what the README says it runs: its test command and the checks it names."""

import re
from pathlib import Path

ROOT = Path(__file__).parent.parent


def _ci_lines():
    return [line.strip() for line in (ROOT / ".ci/run").read_text().splitlines()
            if line.strip() and not line.lstrip().startswith("#")]


def test_ci_runs_the_readme_test_command_and_the_checks_it_names():
    readme = (ROOT / "README.md").read_text()
    blocks = re.findall(r"```\n(.*?)\n```", readme, flags=re.S)
    install_and_test = next(b for b in blocks if "python -m pytest" in b)
    install, test = (part.strip() for part in install_and_test.split("&&"))
    lines = _ci_lines()
    assert test in lines  # exactly the README's test command
    extras = re.search(r'"\.\[(.*?)\]"', install).group(1)
    assert any(f'-e ".[{extras}]"' in line for line in lines)  # the same install
    checks = re.findall(r"`(ruff check [^`]+|lint-imports)`", readme)
    assert {"lint-imports"} < set(checks) and any(c.startswith("ruff") for c in checks)
    for check in checks:
        assert check in lines, check
    assert lines.index(test) < min(lines.index(c) for c in checks)  # tests first
