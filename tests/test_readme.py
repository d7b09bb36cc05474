"""The README's Python example runs as written and prints what it says."""

from __future__ import annotations

import contextlib
import io
import math
import os
import re
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def python_example() -> str:
    """The README's one ```python block."""
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(encoding="utf-8"), flags=re.DOTALL)
    assert len(blocks) == 1, f"{README}: expected one python block, found {len(blocks)}"
    return blocks[0]


def test_the_readme_python_example_runs_and_prints_the_seed_table(tmp_path):
    code = python_example()
    claimed = re.search(r'run_twin\(.*#.*source "(\w+)"', code)
    assert claimed, "the example's comment no longer says which model run_twin picks"
    namespace: dict = {}
    out = io.StringIO()
    cwd = os.getcwd()
    os.chdir(tmp_path)  # the example writes drive.csv where it runs
    try:
        with contextlib.redirect_stdout(out):
            exec(compile(code, str(README), "exec"), namespace)
    finally:
        os.chdir(cwd)
    assert (tmp_path / "drive.csv").is_file()
    assert namespace["twin"].attrs["source"] == claimed.group(1)
    printed = out.getvalue()
    assert "ε = 0.3" in printed and "δ %" in printed
    row = namespace["analyse"](namespace["twin"], theory="rayleigh").seed_table().iloc[0]
    # the seed's Rayleigh GM wave at ε = 0.3 travels within about 1 % of the exact celerity (its Table 2)
    # and leaves a trailing wave of a few per cent (its Table 1): bounds of the physics, not of this code
    assert math.isfinite(row["δ %"]) and abs(row["δ %"]) < 2.0
    trailing = [v for k, v in row.items() if k.startswith("a'/A")][0]
    assert 0.0 <= trailing < 0.1
