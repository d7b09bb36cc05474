"""The theory table (``labwave theory``) against closed forms, and the bundled exact-wave reference table."""

import math
from importlib import resources

import pandas as pd
import pytest

from labwave.constants import GRAVITY
from labwave.errors import ConfigError
from labwave.theory import THEORIES
from labwave.theory.table import theory_row, theory_table

D, EPS = 0.3, 0.3
A = EPS * D


def test_boussinesq_and_rayleigh_rows_are_their_closed_forms():
    """Both: c = √(g(d + A)); η = A sech²(βθ/2) with β = √(3A/d³) (Boussinesq), (1/d)√(3A/(d + A))
    (Rayleigh), so the volume is ∫ η dθ = 4A/β; neither defines an energy."""
    rows = {r["theory"]: r for r in theory_table(D, EPS)}
    assert list(rows) == list(THEORIES)
    c = math.sqrt(GRAVITY * (D + A))
    for name, beta in (("boussinesq", math.sqrt(3 * A / D ** 3)), ("rayleigh", math.sqrt(3 * A / (D + A)) / D)):
        row = rows[name]
        assert row["celerity_m_s"] == pytest.approx(c, rel=1e-12)
        assert row["froude"] == pytest.approx(math.sqrt(1 + EPS), rel=1e-12)
        assert row["decay_per_m"] == pytest.approx(beta, rel=1e-12)
        assert row["volume_m2"] == pytest.approx(4 * A / beta, rel=1e-9)
        assert row["valid"] is True and "energy_j_per_m" not in row
        assert (row["depth_m"], row["epsilon"]) == (D, EPS)


def test_a_wave_a_theory_cannot_give_is_a_row_with_its_error():
    """ε = 0.83 is past the exact solver's range (the highest wave, ε ≈ 0.833): the table still lists
    every theory; asked for alone, the theory raises."""
    rows = {r["theory"]: r for r in theory_table(D, 0.83)}
    assert list(rows) == list(THEORIES)
    assert "outside the solver's range" in rows["exact"]["error"] and "celerity_m_s" not in rows["exact"]
    assert rows["rayleigh"]["froude"] == pytest.approx(math.sqrt(1.83), rel=1e-12)
    with pytest.raises(ConfigError, match="outside the solver's range"):
        theory_row("exact", D, 0.83)


def test_refused_wave_has_a_note():
    """Boussinesq's celerity √(1 + ε) passes the fastest solitary wave (1.294211) at ε = 0.675."""
    row = theory_row("Boussinesq", D, 0.7)
    assert row["theory"] == "boussinesq" and row["valid"] is False and "faster than any" in row["note"]


@pytest.mark.parametrize("depth, epsilon, match", [(0.0, 0.3, "depth 0.0 m"), (float("nan"), 0.3, "depth nan"),
                                                   (0.3, -0.1, "epsilon -0.1"), (0.3, float("inf"), "epsilon inf")])
def test_depth_and_epsilon_must_be_positive_numbers(depth, epsilon, match):
    with pytest.raises(ConfigError, match=match):
        theory_table(depth, epsilon)


def test_names_choose_and_order_the_rows():
    assert [r["theory"] for r in theory_table(D, EPS, names=["RAYLEIGH", "boussinesq"])] == ["rayleigh",
                                                                                             "boussinesq"]
    with pytest.raises(ConfigError, match="nope"):
        theory_table(D, EPS, names=["nope"])


def test_bundled_exact_table_satisfies_its_own_identity():
    """The shipped copy (the default --reference of ``labwave figures``): F² = 1 + 3 PE/M on every row
    (ρ = g = d = 1), the fastest wave last (F = 1.294211 at ε ≈ 0.796)."""
    path = resources.files("labwave.theory").joinpath("data/exact_solitary_wave.csv")
    with path.open("r", encoding="utf-8") as fh:
        table = pd.read_csv(fh, comment="#")
    assert list(table.columns) == ["epsilon", "froude", "mass", "kinetic_energy", "potential_energy"]
    assert len(table) == 6
    for r in table.itertuples():
        assert r.froude ** 2 == pytest.approx(1 + 3 * r.potential_energy / r.mass, rel=1e-9)
    assert table.froude.iloc[-1] == pytest.approx(1.294211, abs=1e-6)
    assert (path.parent / "README.md").is_file()
