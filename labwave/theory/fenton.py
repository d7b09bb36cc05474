"""Fenton's ninth-order solitary wave (seed eqs. 18–21, corrected).

The coefficients are Fenton's (1972) Table 1, shipped as package data
(``labwave/theory/data/fenton1972_table1.json``) and read on first use. The
seed misprints two of the series (see ``tests/data/reference/README.md``):

* Table 1 gives the series of c²/(gd), not of c/√(gd); we sum it and take
  the root (eq. 21 corrected).
* the decay is α = √(3ε/4) Σ αᵢ εⁱ (i = 0..8) entering as sech(α θ/d); in the
  seed's convention sech(β θ/2) this is β = 2α/d (eq. 20 corrected).
"""

from __future__ import annotations

import json
import math
from functools import lru_cache
from importlib import resources

import numpy as np

from labwave.theory.base import SolitaryWave, sech2


@lru_cache(maxsize=1)
def fenton_coefficients() -> dict:
    """Fenton's Table 1 as a dict with ``celerity_squared``, ``decay`` and ``eta_rows`` (lists)."""
    text = resources.files("labwave.theory").joinpath("data/fenton1972_table1.json").read_text()
    table = json.loads(text)
    return {
        "celerity_squared": list(table["celerity_squared_series"]["coeffs"]),
        "decay": list(table["decay_series"]["coeffs"]),
        "eta_rows": [list(row) for row in table["eta_series"]["rows"]],
    }


class Fenton(SolitaryWave):
    """Fenton's ninth-order series: η/d = Σᵢ εⁱ Σⱼ a_ij S^(2j), S = sech(α θ/d)."""

    name = "fenton"
    label = "Fenton"
    recommended_max_epsilon = 0.5  # "adequate up to ε ≈ 0.5" (Fenton 1972)

    @property
    def alpha(self) -> float:
        """Fenton's dimensionless decay α [-]."""
        e = self.epsilon
        series = fenton_coefficients()["decay"]
        return math.sqrt(0.75 * e) * sum(a * e**i for i, a in enumerate(series))

    @property
    def eta_coefficients(self) -> np.ndarray:
        """ηⱼ/d of eq. 18: coefficient of S^(2j), j = 1..9, summed over the orders of ε [-]."""
        e = self.epsilon
        out = np.zeros(9)
        for i, row in enumerate(fenton_coefficients()["eta_rows"], start=1):
            out[: len(row)] += e**i * np.asarray(row)
        return out

    def _celerity(self):
        e = self.epsilon
        c2 = sum(a * e**i for i, a in enumerate(fenton_coefficients()["celerity_squared"]))
        return math.sqrt(self.g * self.depth * c2)

    def _decay(self):
        return 2.0 * self.alpha / self.depth

    def _eta(self, theta):
        s2 = sech2(self.alpha * theta / self.depth)
        return self.depth * np.polynomial.polynomial.polyval(s2, np.concatenate(([0.0], self.eta_coefficients)))

    def _extra_warnings(self):
        crest = float(self._eta(np.asarray(0.0)))
        if abs(crest - self.amplitude) > 1e-4 * self.amplitude:
            return [f"Fenton's rounded coefficients put the crest at {crest / self.depth:.6f} d, "
                    f"not at ε = {self.epsilon:.4g}"]
        return []
