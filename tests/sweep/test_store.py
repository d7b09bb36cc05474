"""The output folder of a sweep (labwave.sweep.store): content hashes, stale results run again."""

from __future__ import annotations

import pytest
import xarray as xr

from labwave import __version__
from labwave.sweep import Case, case_hash, run_sweep


def test_case_hash_follows_case_settings_profile_and_version(tmp_path, monkeypatch, iitb_profile):
    settings = {"flume": "iitb_hr_wallingford", "tolerance": 0.01, "job": "twin"}
    base = case_hash(Case(), settings)
    assert base == case_hash(Case(), dict(settings))
    assert base != case_hash(Case(epsilon=0.31), settings)
    assert base != case_hash(Case(), {**settings, "tolerance": 0.02})
    edited = tmp_path / "edited.toml"
    edited.write_text(iitb_profile.read_text(encoding="utf-8").replace('max_velocity = "1.0 m/s"',
                                                                   'max_velocity = "1.2 m/s"'), encoding="utf-8")
    assert base != case_hash(Case(), {**settings, "flume": str(edited)})
    import labwave.sweep.store as store
    monkeypatch.setattr(store, "__version__", __version__ + ".post1")
    assert base != case_hash(Case(), settings)



def test_stale_result_is_run_again(tmp_path):
    cases = [Case("rayleigh", "gm", 0.3, 0.3)]
    out = tmp_path / "stale"
    run_sweep(cases, out, job="drive", workers=1, progress=False)
    path = out / f"{cases[0].name}.nc"
    with xr.open_dataset(path) as ds:
        ds = ds.load()
    ds.attrs["case_hash"] = "0" * 64  # as if written by another labwave version
    ds.to_netcdf(path)
    with pytest.warns(UserWarning, match="do not match their case"):
        again = run_sweep(cases, out, job="drive", workers=1, progress=False)
    assert again.ran == [cases[0].name]
    with xr.open_dataset(path) as ds:
        assert ds.attrs["case_hash"] == case_hash(cases[0], {"flume": "iitb_hr_wallingford", "tolerance": 0.01,
                                                             "job": "drive", "losses": "walls", "leak": None})
