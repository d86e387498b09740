"""The Python examples of the README and docs/python-api.md run as written, the docs the README links exist, it
names every route, it stays within its size limit, and the CLI prints the margins table."""

import pathlib
import re
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
README_MAX_BYTES = 12_000


@pytest.mark.parametrize("doc", ["README.md", "docs/python-api.md"])
def test_python_examples_run(doc):
    blocks = re.findall(r"```python\n(.*?)```", (ROOT / doc).read_text(), re.S)
    assert blocks
    for code in blocks:
        exec(compile(code, doc, "exec"), {})


def test_readme_size_and_links():
    assert README.stat().st_size <= README_MAX_BYTES
    links = re.findall(r"\]\(([^)#]+?\.md)\)", README.read_text())
    assert {"docs/architecture.md", "docs/performance.md", "docs/python-api.md"} <= set(links)
    for link in links:
        assert (ROOT / link).is_file(), link


def test_readme_names_every_route():
    from resetlab.api import create_app

    text = README.read_text()
    paths = [p for p in create_app(static_dir=None).openapi()["paths"] if p.startswith("/api/")]
    assert "/api/analyze" in paths and "/api/simulate" in paths
    for path in [*paths, "/api/live"]:  # the WebSocket is not in /openapi.json
        assert path.split("{")[0] in text, path  # path parameters may be named differently in the README
    assert "/docs" in text and "/openapi.json" in text


def test_cli_margins_table():
    out = subprocess.run(
        [sys.executable, "-m", "resetlab", "margins"], capture_output=True, text=True, check=True
    ).stdout
    rows = [ln for ln in out.splitlines() if ln.startswith("| ") and not ln.startswith("| controller")]
    assert len(rows) == 8
    pid = rows[0].split("|")
    assert pid[1].strip() == "PID" and pid[2].strip() == "149.92" and pid[3].strip() == "30.00"


def test_cli_commands_in_readme(capsys):
    from resetlab.cli import main

    with pytest.raises(SystemExit):
        main(["--help"])
    out = capsys.readouterr().out
    text = README.read_text()
    for command in ("serve", "margins", "table"):
        assert command in out and f"`{command}" in text, command
