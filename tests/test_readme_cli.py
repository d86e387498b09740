"""The README's Python example runs as written; the CLI prints the margins table."""

import pathlib
import re
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]


def test_readme_python_examples_run():
    text = (ROOT / "README.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, re.S)
    assert blocks
    for code in blocks:
        exec(compile(code, "README.md", "exec"), {})


def test_cli_margins_table():
    out = subprocess.run(
        [sys.executable, "-m", "resetlab", "margins"], capture_output=True, text=True, check=True
    ).stdout
    rows = [ln for ln in out.splitlines() if ln.startswith("| ") and not ln.startswith("| controller")]
    assert len(rows) == 8
    pid = rows[0].split("|")
    assert pid[1].strip() == "PID" and pid[2].strip() == "149.92" and pid[3].strip() == "30.00"
