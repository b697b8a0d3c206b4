"""Shared fixtures of the grainfield Python tests.

The suite runs on the installed package (``pip install ./crates/python``). The tests that
compare with the CLI need the ``grainfield`` executable: ``$GRAINFIELD_BIN`` (the Rust test
runner ``crates/cli/tests/python_package.rs`` sets it to the binary it built), else
``grainfield`` on PATH, else ``target/release/grainfield`` of this checkout. Without one they
skip, unless ``GRAINFIELD_REQUIRE_PYTHON`` is set (as in CI): then they fail.
"""

import os
import pathlib
import shutil

import numpy as np
import pytest

REPO = pathlib.Path(__file__).resolve().parents[3]
EXAMPLE = REPO / "examples" / "lammps-small-hopper"


@pytest.fixture(scope="session")
def cli():
    candidates = [os.environ.get("GRAINFIELD_BIN"), shutil.which("grainfield"), REPO / "target" / "release" / "grainfield"]
    for c in candidates:
        if c and pathlib.Path(c).is_file():
            return str(c)
    if os.environ.get("GRAINFIELD_REQUIRE_PYTHON"):
        pytest.fail("GRAINFIELD_REQUIRE_PYTHON is set but no grainfield executable was found (set GRAINFIELD_BIN)")
    pytest.skip("no grainfield executable (set GRAINFIELD_BIN or build with cargo build --release)")


def unit_spheres(points):
    """Frame arguments for unit spheres (d = m = 1) at rest at `points`."""
    n = len(points)
    return dict(
        positions=np.asarray(points, dtype=np.float64),
        velocities=np.zeros((n, 3)),
        radii=np.full(n, 0.5),
        masses=np.ones(n),
        ids=np.arange(1, n + 1),
    )


def fcc(n):
    """FCC lattice of n^3 cells, nearest-neighbour distance 1 (cube edge sqrt(2)), from the origin:
    the lattice of crates/cg/tests/common.rs."""
    a = np.sqrt(2.0)
    basis = np.array([[0, 0, 0], [0.5, 0.5, 0], [0.5, 0, 0.5], [0, 0.5, 0.5]])
    cells = np.array([[i, j, k] for i in range(n) for j in range(n) for k in range(n)], dtype=np.float64)
    return ((cells[:, None, :] + basis[None, :, :]) * a).reshape(-1, 3)
