"""One interface for the twin's models: each registered model is called as run_<name>(scene, resolution, ...)
with the same common options, the registry calls that function itself, and a diagnostic two models report
has one name and one meaning."""

from __future__ import annotations

import dataclasses
import inspect

import numpy as np
import pytest

from labwave.errors import ConfigError
from labwave.twin.models import MODELS
from labwave.twin.potential import run_potential
from labwave.twin.scene import make_scene
from labwave.twin.sgn import run_sgn


def _runner(name):
    if name == "sph":
        from labwave.twin.sph.solver import run_sph

        return run_sph
    return {"sgn": run_sgn, "potential": run_potential}[name]


@pytest.fixture(scope="module")
def short_scene(flume):
    return make_scene(flume, "rayleigh", "gm", 0.3, 0.3, gauges=[("x10d", 3.0), ("x20d", 6.0)], tolerance=0.05)


@pytest.mark.parametrize("name", sorted(MODELS))
def test_every_model_is_called_the_same_way(name):
    """run_<name>(scene, resolution=None, *, progress=True, checkpoint_path=None, resume=False, ...), the
    resolution's unit (the registry's) named in the docstring."""
    if name == "sph":
        pytest.importorskip("numba")
    runner = _runner(name)
    params = inspect.signature(runner).parameters
    assert list(params)[:2] == ["scene", "resolution"] and params["resolution"].default is None
    for option, default in {"progress": True, "checkpoint_path": None, "resume": False}.items():
        assert params[option].kind is inspect.Parameter.KEYWORD_ONLY and params[option].default is default
    assert MODELS[name].resolution_unit in inspect.getdoc(runner).lower()


@pytest.mark.parametrize("name,resolution", [("sgn", 3.0), ("potential", 2.0)])
def test_the_registry_runs_the_model_function_as_it_is(short_scene, name, resolution):
    direct = _runner(name)(short_scene, resolution, progress=False)
    registered = MODELS[name].run(short_scene, resolution, progress=False)
    assert np.array_equal(direct["eta"].values, registered["eta"].values, equal_nan=True)
    assert registered.attrs[{"sgn": "cells_per_depth", "potential": "points_per_depth"}[name]] == resolution


@pytest.mark.parametrize("name,resolution", [("sgn", 3.0), ("potential", 2.0)])
def test_fast_models_accept_and_ignore_checkpoints(short_scene, tmp_path, name, resolution):
    """They keep no checkpoint: asked to resume, they run from the start, which is the resumed run's result."""
    path = tmp_path / "run.checkpoint.npz"
    plain = _runner(name)(short_scene, resolution, progress=False)
    resumed = _runner(name)(short_scene, resolution, progress=False, checkpoint_path=path, resume=True)
    assert np.array_equal(plain["eta"].values, resumed["eta"].values, equal_nan=True)
    assert not path.exists() and not list(tmp_path.iterdir())


@pytest.mark.parametrize("name,resolution", [("sgn", 4.0), ("potential", 3.0)])
def test_volume_error_counts_the_leak_over_the_still_tank(short_scene, name, resolution):
    """volume_error = (water at the end − water at the start − leaked volume) / d (L − X_p(0)) in both
    models: with a 5 mm gap the leaked volume is far above the volume error, so a model that left it out
    (or counted it with the wrong sign) would show it."""
    gap = dataclasses.replace(short_scene, gap=0.005)
    ds = _runner(name)(gap, resolution, progress=False, leak=True)
    still = gap.depth * (ds.attrs["domain_length"] - float(ds["paddle_x"][0]))
    leaked = abs(ds.attrs["leaked_volume"]) / still
    assert leaked > 1e-4
    assert abs(ds.attrs["volume_error"]) < 1e-3 * leaked
    assert "displaced_volume_error" not in ds.attrs


def test_sph_refuses_its_resolution_given_twice(short_scene):
    pytest.importorskip("numba")
    from labwave.twin.sph.solver import run_sph

    with pytest.raises(ConfigError, match="given twice"):
        run_sph(short_scene, 8, ny=10, progress=False)
