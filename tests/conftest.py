"""Shared test fixtures.

Tests build cases from a few small base cases (Python dicts, written once as TOML)
and change them through ``overrides`` (dotted keys, as ``fvdem run --set``), never by
string surgery on TOML text::

    def test_something(make_case):
        case = make_case("box", {"time.end": 0.02, "particles.region": [...]})
        sim = fvdem.Simulation(case, write=False)

``make_case(base, overrides, name=..., files=...)`` returns the loaded
:class:`fvdem.Case`; ``case_dir(base, overrides, ...)`` only writes the directory (for
CLI tests) and returns its path, with the overrides written into case.toml.
"""

from __future__ import annotations

import copy
import os

import pytest
import tomli_w

import fvdem

#: the thread settings this session started with: a module that sets them at import (a
#: benchmark or study script imported by a test) must not change them for later tests, or
#: numba's config (re-read from the environment at each compilation) says one thread where
#: the pool has more, and tests that need two threads skip
_THREAD_ENV = {k: os.environ.get(k) for k in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS",
                                              "MKL_NUM_THREADS", "NUMBA_NUM_THREADS")}


def _restore_thread_env():
    for k, v in _THREAD_ENV.items():
        if v is None:
            os.environ.pop(k, None)
        else:
            os.environ[k] = v


def pytest_collection_finish(session):
    _restore_thread_env()


@pytest.fixture(autouse=True)
def _thread_env_kept():
    yield
    _restore_thread_env()


# --------------------------------------------------------------------------- base cases
BASES: dict[str, dict] = {
    # a closed box of 60 frictionless grains falling onto the floor, no gas
    "box": {
        "case": {"title": "test box", "seed": 3},
        "domain": {"size": [0.05, 0.05], "gravity": [0.0, -9.81]},
        "particles": {"diameter": 0.004, "density": 2700.0,
                      "region": [{"fill": "random", "box": [0.0, 0.0, 0.05, 0.05],
                                  "count": 60, "velocity": [0.0, -0.3]}]},
        "contact": {"stiffness": 6400.0, "restitution": 0.7},
        "time": {"end": 0.05},
        "output": {"interval": 0.005, "checkpoint_interval": 0.01},
    },
    # the box with Hertz-Mindlin contacts (soft: t_c ~ 0.2 ms at 1 m/s), friction 0.3
    "hertz-box": {
        "case": {"title": "test box, hertz", "seed": 3},
        "domain": {"size": [0.05, 0.05], "gravity": [0.0, -9.81]},
        "particles": {"diameter": 0.004, "density": 2700.0,
                      "region": [{"fill": "random", "box": [0.0, 0.0, 0.05, 0.05],
                                  "count": 60, "velocity": [0.0, -0.3]}]},
        "contact": {"model": "hertz", "youngs_modulus": 1e8, "poisson_ratio": 0.3,
                    "restitution": 0.7, "friction": 0.3},
        "time": {"end": 0.05},
        "output": {"interval": 0.005, "checkpoint_interval": 0.01},
    },
    # a fixed square-lattice bed in a 22 x 44 d box with gas flowing upwards
    "bed": {
        "case": {"title": "fixed bed", "seed": 1},
        "domain": {"size": [0.088, 0.176], "depth": 0.004, "gravity": [0.0, 0.0]},
        "particles": {"diameter": 0.004, "density": 2700.0,
                      "region": [{"fill": "square", "box": [0.0, 0.044, 0.088, 0.132],
                                  "pitch": 0.0044, "fixed": True}]},
        "contact": {"stiffness": 6400.0, "damping": 0.009},
        "fluid": {"model": "simple", "cells": [10, 20],
                  "boundaries": {"bottom": {"velocity": [0.0, 0.01]},
                                 "top": {"pressure": 0.0}}},
        "time": {"end": 1.0, "dt": 1e-4, "fluid_every": 10},
    },
    # 30 grains falling in a closed 8 x 16 d box of gas, with both gas models' sections
    # (fvdem compare runs it under each; a few hundred steps)
    "twogas": {
        "case": {"title": "two gas models", "seed": 2},
        "domain": {"size": [0.032, 0.064], "gravity": [0.0, -9.81]},
        "particles": {"diameter": 0.004, "density": 2700.0,
                      "region": [{"fill": "random", "box": [0.0, 0.032, 0.032, 0.064],
                                  "count": 30}]},
        "contact": {"stiffness": 64.0, "restitution": 0.5},
        "fluid": {"model": "simple", "cells": [4, 8],
                  "darcy": {"background_pressure": 101325.0}, "simple": {"density": 1.205},
                  "boundaries": {"top": {"pressure": 0.0}}},
        "time": {"end": 0.02, "fluid_every": 10},
        "output": {"interval": 0.005, "checkpoint_interval": 0.01},
    },
    # a fixed square bed (4 mm grains, pitch 4.4 mm, 8 x 20, periodic sides) with one
    # 0.2 mm free grain in every pore; gas cells of two pitches (aligned with the lattice)
    "pores": {
        "case": {"title": "grains settling through a fixed bed", "seed": 1},
        "domain": {"size": [0.0352, 0.088], "depth": 0.004, "gravity": [0.0, -9.81],
                   "boundaries": {"left": "periodic", "right": "periodic"}},
        "particles": {"diameter": 0.004, "density": 2700.0,
                      "region": [{"fill": "square", "box": [0.0, 0.0, 0.0352, 0.088],
                                  "pitch": 0.0044, "fixed": True},
                                 {"fill": "square", "box": [0.0041, 0.0041, 0.0352, 0.0839],
                                  "pitch": 0.0044, "diameter": 0.0002}]},
        "contact": {"stiffness": 0.1, "damping": 0.0},
        "fluid": {"model": "simple", "cells": [4, 10], "void_mapping": "none",
                  "darcy": {"viscosity": 1.8e-4, "background_pressure": 1e9},
                  "simple": {"viscosity": 1.8e-4}},
        "time": {"end": 0.02, "dt": 5e-5, "fluid_every": 1},
    },
    # the Darcy falling layer (cases/darcy-falling-layer) at 20 x 20 grain diameters,
    # in the seed's units (lengths l0, times tau): ~100 grains on 10 x 10 cells
    "darcy-layer": {
        "case": {"title": "small darcy falling layer", "seed": 11, "units": "darcy"},
        "domain": {"size": [40.0, 40.0], "gravity": [0.0, -1.0]},
        "particles": {"diameter": [1.8, 2.2], "density": 2700.0,
                      "region": [{"fill": "hex", "box": [0.0, 22.0, 40.0, 34.0],
                                  "pitch": 2.21}]},
        "contact": {"stiffness": 500.0, "restitution": 0.5, "damping_mode": "normal"},
        "fluid": {"model": "darcy", "cells": [10, 10], "void_mapping": "none",
                  "darcy": {"pe": 2e-4, "fr": 1.0, "rho_min": 0.25, "scheme": "implicit",
                            "substeps": 200}},
        "time": {"end": 2.0, "fluid_every": 10},
        "output": {"interval": 0.5},
    },
    # a full-width (x-periodic) touching square layer of 21 x 4 grains of d = 2 l0 falling
    # in a closed 8 x 120 l0 column of gas, the seed's Darcy units
    # (tests/studies/test_falling_layer.py)
    "darcy-layer-1d": {
        "case": {"title": "1-D Darcy falling layer", "seed": 1, "units": "darcy"},
        "domain": {"size": [8.0, 120.0], "gravity": [0.0, -1.0],
                   "boundaries": {"left": "periodic", "right": "periodic", "bottom": "wall",
                                  "top": "wall"}},
        "particles": {"diameter": 2.0, "density": 2700.0,
                      "region": [{"fill": "square", "box": [0.0, 70.0, 8.0, 112.0],
                                  "pitch": 2.0}]},
        "contact": {"stiffness": 500.0, "restitution": 0.5, "damping_mode": "normal"},
        "fluid": {"model": "darcy", "cells": [2, 30], "void_mapping": "none",
                  "darcy": {"pe": 2e-4, "fr": 1.0, "rho_min": 0.25},
                  "boundaries": {"left": "periodic", "right": "periodic", "bottom": "closed",
                                 "top": "closed"}},
        "time": {"end": 10.0, "fluid_every": 10},
        "output": {"interval": 0.5},
    },
    # the same layer in SI with the seed's SIMPLE grains (d = 4 mm): 21 x 8 grains filling
    # the width of a closed 32 mm x 240 mm column of air (spring walls: the inviscid gas
    # slips along them, so the flow is 1-D as with periodic sides, which SIMPLE lacks)
    "simple-layer-1d": {
        "case": {"title": "1-D SIMPLE falling layer", "seed": 1},
        "domain": {"size": [0.032, 0.24], "gravity": [0.0, -9.81],
                   "boundaries": {"left": "wall", "right": "wall", "bottom": "wall",
                                  "top": "wall"}},
        "particles": {"diameter": 0.004, "density": 2700.0,
                      "region": [{"fill": "square", "box": [0.0, 0.14, 0.032, 0.224],
                                  "pitch": 0.004}]},
        "contact": {"stiffness": 6400.0, "damping": 0.009},
        "fluid": {"model": "simple", "cells": [4, 30], "void_mapping": "slab",
                  "simple": {"density": 1.205, "viscosity": 1.8e-5},
                  "boundaries": {"left": "closed", "right": "closed", "bottom": "closed",
                                 "top": "closed"}},
        "time": {"end": 0.1, "fluid_every": 20},
        "output": {"interval": 0.01},
    },
    # cases/dispersion at a third of its height (seed Darcy units, 24 x 20 grain diameters):
    # three fixed hexagonal clusters, 60 mobile grains lifted by gas, reinserted at the
    # bottom, stopped when one grain has reached the top twice; the same pressure gradient
    "dispersion": {
        "case": {"title": "small dispersion", "seed": 2, "units": "darcy"},
        "domain": {"size": [48.0, 40.0], "depth": 2.0, "gravity": [0.0, -1.0],
                   "boundaries": {"left": "wall", "right": "wall", "bottom": "wall",
                                  "top": "reinsert"}},
        "particles": {"diameter": 2.0, "density": 2700.0,
                      "region": [{"fill": "hex", "box": box, "fixed": True} for box in
                                 ([4.0, 8.0, 16.0, 17.0], [22.0, 18.0, 34.0, 27.0],
                                  [36.0, 6.0, 46.0, 13.0])]
                      + [{"fill": "random", "box": [0.0, 0.0, 48.0, 40.0], "count": 60}]},
        "contact": {"stiffness": 1000.0, "restitution": 0.5, "damping_mode": "normal"},
        "fluid": {"model": "darcy", "cells": [12, 10], "void_mapping": "slab",
                  "darcy": {"pe": 2e-4, "fr": 1.0, "rho_min": 0.25, "scheme": "implicit"},
                  "simple": {"density": 1.205, "viscosity": 1.8e-5, "ramp_time": 2.9216e-3},
                  "boundaries": {"bottom": {"pressure": 0.008 / 3}, "top": {"pressure": 0.0},
                                 "left": "closed", "right": "closed"}},
        "time": {"end": 200.0, "dt": "auto", "fluid_every": 10,
                 "stop": [{"kind": "reinsertions", "count": 2}]},
        "output": {"interval": 2.0},
        # SIMPLE: the flow the pressure difference drives through the clusters (U0)
        "compare": {"simple": {"set": {"fluid.boundaries.bottom": {"velocity": [0.0, 5.4278]}}}},
    },
}


def _merge_dotted(raw: dict, overrides: dict) -> dict:
    raw = copy.deepcopy(raw)
    for key, value in (overrides or {}).items():
        d = raw
        parts = key.split(".")
        for p in parts[:-1]:
            d = d.setdefault(p, {})
        d[parts[-1]] = value
    return raw


@pytest.fixture
def case_dir(tmp_path):
    """Write a case directory from a base case and dotted overrides; return its path."""
    def make(base="box", overrides=None, name=None, files=None):
        d = tmp_path / (name or base)
        d.mkdir(parents=True, exist_ok=False)
        raw = _merge_dotted(BASES[base] if isinstance(base, str) else base, overrides)
        (d / "case.toml").write_text(tomli_w.dumps(raw))
        for fname, text in (files or {}).items():
            (d / fname).write_text(text)
        return d
    return make


@pytest.fixture
def make_case(case_dir):
    """Load a case built from a base case and dotted overrides (see module docstring)."""
    def make(base="box", overrides=None, name=None, files=None, load_overrides=None):
        d = case_dir(base, None, name=name, files=files)
        return fvdem.load_case(d, {**(overrides or {}), **(load_overrides or {})})
    return make


# a fixed bed with 20 free grains falling on it, for the output, read-back and plot tests
BED_FREE = {"fill": "random", "box": [0.0, 0.14, 0.088, 0.176], "count": 20,
            "velocity": [0.0, -0.2]}
BED_RUN = {"time.end": 0.01, "output.interval": 0.005, "domain.gravity": [0.0, -9.81],
           "time.dt": "auto", "time.steps_per_contact": 20, "time.fluid_every": 20,
           "particles.region": [{"fill": "square", "box": [0.0, 0.044, 0.088, 0.132],
                                 "pitch": 0.0044, "fixed": True}, BED_FREE]}


def written_bed_run(tmp_path_factory, name):
    """Run :data:`BED_RUN` (a short SIMPLE run of the "bed" base) with its outputs
    written, in a fresh directory; returns the finished Simulation."""
    d = tmp_path_factory.mktemp(name) / "bed"
    d.mkdir()
    (d / "case.toml").write_text(tomli_w.dumps(_merge_dotted(BASES["bed"], BED_RUN)))
    sim = fvdem.Simulation(fvdem.load_case(d))
    sim.run()
    return sim
