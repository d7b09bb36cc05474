"""Every theory against the exact solitary wave for ε = 0.1 … 0.8: stroke, peak paddle speed, celerity.

For each registered theory and ε = 0.1, 0.2, …, 0.8 (d = 0.3 m, the seed's depth;
the dimensionless columns do not depend on it):

* ``stroke_over_d`` — S/d of Goring's method, S = volume/d (so S/d = volume/d²),
* ``peak_velocity_gm_over_sqrt_gd`` and ``peak_velocity_gm_m_s`` — the largest GM
  paddle speed (labwave.wavemaker.stroke_trajectory), c A/(d + A) at the crest,
* ``froude`` and ``celerity_deviation_pct`` — δ = 100 (c/c_exact − 1), the celerity
  of the theory against labwave's exact solver (labwave.theory.exact),
* ``valid`` — False where the theory refuses that ε (its speed outruns the fastest
  solitary wave, F > 1.294211), with the numbers still listed for comparison.

Writes docs/theory_table.csv and docs/theory_table.md (atomically) and prints the
Markdown tables. Takes a few seconds.

    python -m benchmarks.studies.theory_table
"""

import math

import numpy as np
import pandas as pd

from benchmarks._common import DOCS, parser, write_csv, write_text
from labwave.theory import THEORIES, get_theory
from labwave.wavemaker import stroke_trajectory

DEPTH = 0.3
EPSILONS = np.round(np.arange(0.1, 0.81, 0.1), 2)


def table() -> pd.DataFrame:
    rows = []
    for eps in EPSILONS:
        exact = get_theory("exact").from_epsilon(DEPTH, eps)
        for name in THEORIES:
            wave = get_theory(name).from_epsilon(DEPTH, eps)
            tr = stroke_trajectory(wave, "gm")
            rows.append({
                "theory": name, "epsilon": eps, "valid": wave.validity().ok,
                "stroke_over_d": wave.volume / DEPTH**2,
                "peak_velocity_gm_over_sqrt_gd": tr.peak_velocity / math.sqrt(wave.g * DEPTH),
                "peak_velocity_gm_m_s": tr.peak_velocity,
                "froude": wave.froude,
                "celerity_deviation_pct": 100.0 * (wave.celerity / exact.celerity - 1.0),
            })
    return pd.DataFrame(rows)


def markdown(df: pd.DataFrame) -> str:
    names = list(THEORIES)
    parts = [f"# Every theory against the exact solitary wave\n\n"
             f"Written by `benchmarks/studies/theory_table.py` (d = {DEPTH} m for the dimensional column; "
             f"GM = Goring's method). The exact wave is labwave's own solver "
             f"(`labwave.theory.exact`, checked against `tests/data/reference/exact_solitary_wave.csv` "
             f"to 1e-9). An asterisk marks an ε the theory refuses (it outruns the fastest solitary "
             f"wave, c/√(gd) > 1.294211): the number is shown for comparison only.\n"]
    for col, title, fmt in (
            ("stroke_over_d", "Stroke S/d (GM, S = volume/d)", "{:.4f}"),
            ("peak_velocity_gm_over_sqrt_gd", "Peak GM paddle velocity / √(gd)", "{:.4f}"),
            ("peak_velocity_gm_m_s", f"Peak GM paddle velocity [m/s] at d = {DEPTH} m", "{:.4f}"),
            ("celerity_deviation_pct", "Celerity deviation δ = 100 (c/c_exact − 1) [%]", "{:+.4f}")):
        parts.append(f"\n## {title}\n\n| ε | " + " | ".join(names) + " |\n|---|" + "---|" * len(names) + "\n")
        for eps in EPSILONS:
            cells = []
            for name in names:
                r = df[(df.theory == name) & (df.epsilon == eps)].iloc[0]
                cells.append(fmt.format(r[col]) + ("" if r.valid else "*"))
            parts.append(f"| {eps:.1f} | " + " | ".join(cells) + " |\n")
    return "".join(parts)


def main(argv=None) -> None:
    parser(__doc__).parse_args(argv)
    df = table()
    md = markdown(df)
    print(md)
    write_csv(df, DOCS / "theory_table.csv", float_format="%.8g")
    write_text(DOCS / "theory_table.md", md)


if __name__ == "__main__":
    main()
