"""The ``labwave sweep`` command: a cross product from the command line, a TOML table, a bad table."""

from __future__ import annotations

import math

import pytest


def test_cli_cross_product_and_toml(tmp_path, capsys):
    import json

    from labwave.cli import main

    out = tmp_path / "cli"
    rc = main(["sweep", "--theory", "boussinesq", "rayleigh", "--epsilon", "0.2", "0.4", "--job", "drive",
               "--output", str(out), "--workers", "1", "--quiet", "--json"])
    assert rc == 0
    report = json.loads(capsys.readouterr().out)
    assert sorted(report["ran"]) == sorted(f"{t}_gm_d0.3_e{e}" for t in ("boussinesq", "rayleigh")
                                           for e in ("0.2", "0.4"))
    rows = {r["case"]: r for r in report["cases"]}
    a = 0.2 * 0.3
    assert rows["boussinesq_gm_d0.3_e0.2"]["stroke"] == pytest.approx(math.sqrt(16 * a * 0.3 / 3), rel=2e-3)
    # the same cases from a TOML table: all up to date; a bad case file is a one-line error (status 2)
    table = tmp_path / "cases.toml"
    table.write_text('job = "drive"\n[grid]\ntheory = ["boussinesq", "rayleigh"]\nepsilon = [0.2, 0.4]\n',
                     encoding="utf-8")
    assert main(["sweep", str(table), "--output", str(out), "--quiet", "--json"]) == 0
    again = json.loads(capsys.readouterr().out)
    assert again["ran"] == [] and len(again["skipped"]) == 4
    (tmp_path / "bad.toml").write_text('[grid]\ntheory = "airy"\n', encoding="utf-8")
    assert main(["sweep", str(tmp_path / "bad.toml"), "--output", str(out)]) == 2
    assert "valid theories" in capsys.readouterr().err
