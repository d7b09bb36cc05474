"""What importing labwave.gauges brings with it: not numba (the kernels are imported by the functions
that run them), and nothing of labwave.analysis (the import chain runs gauges -> analysis)."""

from __future__ import annotations

import ast
import json
import subprocess
import sys
from pathlib import Path

import labwave.gauges

GAUGES = Path(labwave.gauges.__file__).parent


def test_import_does_not_import_numba_or_the_analysis():
    code = ("import sys, json, labwave.gauges, labwave.gauges.ingest; "
            "print(json.dumps(['numba' in sys.modules, sorted(m for m in sys.modules "
            "if m.startswith('labwave.analysis')), 'labwave.gauges._kernels' in sys.modules]))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    numba, analysis, kernels = json.loads(out.stdout)
    assert not numba and not kernels
    assert analysis == []


def test_no_module_of_gauges_imports_the_analysis():
    """Not even late, inside a function."""
    for path in sorted(GAUGES.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.ImportFrom):
                names = [node.module or ""]
            elif isinstance(node, ast.Import):
                names = [alias.name for alias in node.names]
            else:
                continue
            assert not any(n.startswith("labwave.analysis") for n in names), f"{path}: {names}"


def test_the_kernels_are_imported_by_the_functions_that_run_them(tmp_path, small_text):
    path = tmp_path / "run.txt"
    path.write_text(small_text)
    code = ("import sys, warnings, labwave.gauges as g; warnings.simplefilter('ignore'); "
            f"g.read_gauge_file({str(path)!r}); print('labwave.gauges._kernels' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "True"
