"""The files of data_samples/ against the truths in data_samples/truth.json."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from labwave.analysis import analyse
from labwave.gauges.ingest import read_gauge_file

SAMPLES = Path(__file__).resolve().parents[2] / "data_samples"
TRUTH = json.loads((SAMPLES / "truth.json").read_text())


#: The analysis's scatter about the generator's truth on recordings like these (1 mm noise, 5 mm offset,
#: 0.5 % dropouts; other noise seeds), 1 σ per gauge, measured over 100 seeds × 4 gauges per scene by
#: ``python data_samples/measure_spread.py`` (figures in data_samples/README.md): a′/A absolute,
#: A relative, crest time [s], celerity relative. The errors are noise-driven (a′ scatters by
#: ≈ 0.3 mm at every ε, so a′/A's σ falls as A grows), not biases: the means are 3e-3 (ε = 0.1)
#: and ≤ 1.2e-3 in a′/A.
SPREAD = {0.1: dict(ratio=0.0088, amplitude=0.0076, arrival=0.0086, celerity=0.0010),
          0.3: dict(ratio=0.0040, amplitude=0.0033, arrival=0.0021, celerity=0.0003),
          0.6: dict(ratio=0.0022, amplitude=0.0020, arrival=0.0009, celerity=0.0001)}
#: the bounds the files must meet per gauge: 3.5 σ (one gauge in ~2000 beyond it were the errors
#: Gaussian; the largest of each scene's 400 errors is 3.7–4.5 σ), but never wider than the
#: recovery bounds (A 1 %, t 0.01 s, a′/A 0.01, c 0.5 %; A, t and a′/A twice that at ε = 0.1, where
#: the 1 mm noise is 3 % of A and a′ = 3 mm): for a′/A and A at ε = 0.1 and 0.3, and t at 0.1, the
#: must-show bound is the tighter and binds; elsewhere 3.5 σ does
CAP = {0.1: dict(ratio=0.02, amplitude=0.02, arrival=0.02, celerity=0.005),
       0.3: dict(ratio=0.01, amplitude=0.01, arrival=0.01, celerity=0.005),
       0.6: dict(ratio=0.01, amplitude=0.01, arrival=0.01, celerity=0.005)}


@pytest.mark.parametrize("name", sorted(TRUTH))
def test_sample_matches_its_truth(name):
    truth = TRUTH[name]
    ds = read_gauge_file(SAMPLES / name, "iitb_hr_wallingford")
    result = analyse(ds, theory=truth["theory"])
    g = result.gauges
    sigma, cap = SPREAD[truth["epsilon"]], CAP[truth["epsilon"]]
    bound = {key: min(3.5 * sigma[key], cap[key]) for key in sigma}
    np.testing.assert_allclose(g["amplitude_m"], truth["amplitude"], rtol=bound["amplitude"])
    np.testing.assert_allclose(g["arrival_s"], truth["arrival"], atol=bound["arrival"])
    np.testing.assert_allclose(g["trailing_ratio"], truth["trailing_ratio"], atol=bound["ratio"])
    assert (g["trailing_kind"] == "trough").all()
    # no bias: the mean of the four gauges' errors within 3.5 σ / √4
    ratio_err = g["trailing_ratio"].to_numpy() - np.asarray(truth["trailing_ratio"])
    amp_err = g["amplitude_m"].to_numpy() / np.asarray(truth["amplitude"]) - 1.0
    assert abs(ratio_err.mean()) < 3.5 * sigma["ratio"] / 2
    assert abs(amp_err.mean()) < 3.5 * sigma["amplitude"] / 2
    # over the seed's stretch, 10 d -> 80 d (on this flume also first -> last)
    assert result.runs[0]["celerity_stretch"] == "10d-80d"
    assert result.runs[0]["celerity_m_s"] == pytest.approx(truth["celerity"], rel=bound["celerity"])


def test_readme_lists_every_sample():
    readme = (SAMPLES / "README.md").read_text()
    for name, truth in TRUTH.items():
        assert f"`{name}`" in readme
        assert f"{truth['celerity']:.4f}" in readme
