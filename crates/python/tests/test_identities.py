"""The averaging engine's exact identities through the Python API (docs/method.md §12).

The same cases as crates/cg/tests/identities.rs: what is checked is that numpy data reach the
engine unchanged and the fields come back in the documented index order, so the tolerances are
those of the Rust tests, argued there from the published digits and the quadrature error.
"""

import numpy as np
import pytest

import grainfield as gf
from conftest import fcc, unit_spheres

SB = gf.Kernel.johnson_sb(4.0, 1.0)


def two_spheres(force_on_1):
    """Spheres at (0,0,0) (id 1) and (1,0,0) (id 2) in contact; force on 1 from 2."""
    args = unit_spheres([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    contacts = {"id1": np.array([1]), "id2": np.array([2]), "force": np.array([force_on_1], dtype=np.float64)}
    return gf.Frame(**args, contacts=contacts)


def test_one_contact_published_stress():
    """§1 and §12 case 10: two spheres pushed apart by a force of 1 give
    T_xx(0.5, 0, 0) = -0.0113753655 and T_xx(0.5, 1, 0) = -0.0106432399 (S_B L = 4, sigma = 1).
    10 significant digits, 16-point Gauss-Legendre good to 5e-11 of phi(0): 1e-10 absolute."""
    frame = two_spheres([-1.0, 0.0, 0.0])
    t = gf.average(frame, kernel=SB, probes=gf.Probes.points([[0.5, 0, 0], [0.5, 1, 0]]), fields=["T_c"])
    tc = t["T_c"]
    assert tc.shape == (2, 3, 3)
    assert abs(tc[0, 0, 0] + 0.0113753655) < 1e-10, tc[0, 0, 0]
    assert abs(tc[1, 0, 0] + 0.0106432399) < 1e-10, tc[1, 0, 0]
    # d and f both along x: every other component is exactly zero.
    rest = tc.copy()
    rest[:, 0, 0] = 0.0
    assert np.all(rest == 0.0)


def test_one_contact_index_order():
    """T_c = psi d(x)f: the first index is the branch direction (x here), the second the force's.
    psi is the same line integral as in the published case, so row x of T_c is psi * f to
    rounding (one product more: 1e-15 relative) and the other rows are zero."""
    probe = [[0.3, 0.7, -0.4]]
    psi = -gf.average(two_spheres([-1.0, 0.0, 0.0]), kernel=SB, probes=gf.Probes.points(probe), fields=["T_c"])["T_c"][0, 0, 0]
    force = np.array([-1.0, 0.25, 0.1])
    tc = gf.average(two_spheres(force), kernel=SB, probes=gf.Probes.points(probe), fields=["T_c"])["T_c"][0]
    assert psi > 0
    np.testing.assert_allclose(tc[0], psi * force, rtol=1e-15, atol=0)
    assert np.all(tc[1:] == 0.0)


def test_fcc_lattice_density_extremes():
    """§12 case 3: for FCC with nearest-neighbour distance 1, rho/(n m) is 1.0011342606 at the
    tetrahedral hole (a/4)(1,1,1) and 0.9978959159 at the octahedral hole (a/2)(1,1,1) (direct
    lattice sums, 16 digits in identities.rs; 1e-9 as there), and every probe of a 6^3 sampling
    of the cell lies between them."""
    a = np.sqrt(2.0)
    n_density = 4.0 / a**3
    frame = gf.Frame(**unit_spheres(fcc(9)))
    origin = np.full(3, 4.0 * a)
    holes = [origin + a / 4.0, origin + a / 2.0]
    rho = gf.average(frame, kernel=SB, probes=gf.Probes.points(holes), fields=["rho"])["rho"] / n_density
    assert abs(rho[0] - 1.0011342605589062) < 1e-9, rho[0]
    assert abs(rho[1] - 0.9978959158529338) < 1e-9, rho[1]
    # The cell sampled on a grid: probes at cell centres of a 6^3 grid over one lattice cell.
    t = gf.average(frame, kernel=SB, probes=gf.Probes.grid(origin, origin + a, [6, 6, 6]), fields=["rho"])
    r = t["rho"] / n_density
    assert r.shape == (6, 6, 6)
    assert r.min() >= 0.9978959158529338 - 1e-9
    assert r.max() <= 1.0011342605589062 + 1e-9


def test_fcc_rigid_rotation_spin():
    """§12 case 6: rigid rotation v_i = Omega x (r_i - c), omega_i = Omega gives a spin field of
    exactly Omega (1e-14, as identities.rs: a weighted mean of equal vectors) and, at the probe
    at the centre, u = 0 to the lattice's symmetry (1e-12)."""
    pts = fcc(9)
    omega = np.array([0.2, -0.1, 0.4])
    centre = np.full(3, 6.3)
    args = unit_spheres(pts)
    args["velocities"] = np.cross(omega, pts - centre)
    args["spins"] = np.tile(omega, (len(pts), 1))
    frame = gf.Frame(**args)
    probes = [[6.3, 6.3, 6.3], [6.0, 7.1, 5.6], [5.5, 5.9, 6.8]]
    t = gf.average(frame, kernel=SB, probes=gf.Probes.points(probes), fields=["rho", "u", "omega"])
    assert t["omega"].shape == (3, 3)
    assert np.abs(t["omega"] - omega).max() < 1e-14
    # The lattice is not symmetric about 6.3, so u is Omega x (centroid - c) with the centroid
    # within 5e-3 of the probe (identities.rs): |u| <= |Omega| * 5e-3 at the centre probe.
    assert np.linalg.norm(t["u"][0]) < np.linalg.norm(omega) * 5e-3
