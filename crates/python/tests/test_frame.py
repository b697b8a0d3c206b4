"""grainfield.Frame: numpy arrays in, numpy views out, and every bad argument refused by name."""

import gc

import numpy as np
import pytest

import grainfield as gf
from conftest import unit_spheres


def small_frame(**extra):
    args = unit_spheres([[0.0, 0, 0], [1.0, 0, 0], [0, 1.0, 0]])
    args.update(extra)
    return gf.Frame(**args)


def test_arrays_read_back_as_views_of_the_frame():
    positions = np.array([[0.0, 0, 0], [1.0, 0, 0], [0, 1.0, 0]])
    f = small_frame(positions=positions, time=2.5, step=7)
    p = f.positions
    # A view: no data of its own, its base is the frame, and two reads share the memory.
    assert not p.flags.owndata
    assert p.base is f
    assert np.shares_memory(p, f.positions)
    assert p.dtype == np.float64 and p.shape == (3, 3) and p.flags.c_contiguous
    assert np.array_equal(p, positions)
    # Read-only: the frame never changes after construction.
    assert not p.flags.writeable
    with pytest.raises(ValueError):
        p[0, 0] = 1.0
    for name in ["velocities", "spins", "radii", "masses", "inertia", "ids"]:
        a = getattr(f, name)
        assert a.base is f and not a.flags.owndata and np.shares_memory(a, getattr(f, name)), name
    assert (f.time, f.step, len(f)) == (2.5, 7, 3)
    # The input array is the caller's: the frame copied it once, into the engine's layout.
    assert not np.shares_memory(p, positions)


def test_view_keeps_the_frame_alive():
    p = small_frame().positions
    gc.collect()
    assert np.array_equal(p[1], [1.0, 0, 0])


def test_defaults_and_contacts_round_trip():
    f = small_frame(
        contacts={"id1": np.array([1, 1]), "id2": np.array([2, 3]), "force": np.array([[1.0, 0, 0], [0, 1.0, 0]])},
        types=np.array([1, 2, 1]),
        box=([-1, -1, -1], [2, 2, 2], [True, False, False]),
    )
    assert np.array_equal(f.spins, np.zeros((3, 3)))
    # I = 2/5 m R^2 as the readers compute it.
    assert np.array_equal(f.inertia, 0.4 * 1.0 * 0.5 * 0.5 * np.ones(3))
    c = f.contacts
    assert np.array_equal(c["id1"], [1, 1]) and np.array_equal(c["id2"], [2, 3])
    assert c["force"].base is f
    assert set(c) == {"id1", "id2", "force"}
    assert np.array_equal(f.types, [1, 2, 1])
    assert f.box == ([-1.0, -1.0, -1.0], [2.0, 2.0, 2.0], [True, False, False])


def test_integer_and_float32_inputs_are_converted():
    f = small_frame(positions=np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], dtype=np.int32), radii=np.full(3, 0.5, dtype=np.float32))
    assert f.positions.dtype == np.float64 and f.positions[1, 0] == 1.0
    assert f.radii[0] == 0.5


@pytest.mark.parametrize(
    "change, message",
    [
        (dict(positions=np.zeros((3, 2))), "positions: expected shape (n, 3), got (3, 2)"),
        (dict(positions=np.zeros(9)), "positions: expected shape (n, 3), got (9,)"),
        (dict(velocities=np.zeros((2, 3))), "velocities: expected shape (3, 3), got (2, 3)"),
        (dict(radii=np.ones(4)), "radii: expected shape (3,), got (4,)"),
        (dict(masses=np.ones((3, 1))), "masses: expected shape (3,), got (3, 1)"),
        (dict(positions=np.zeros((3, 3), dtype=complex)), "positions: expected real numbers (float64), got dtype complex128"),
        (dict(positions=[["a", "b", "c"]] * 3), "positions: expected real numbers (float64), got dtype <U1"),
        (dict(radii=np.array([True, True, True])), "radii: expected real numbers (float64), got dtype bool"),
        (dict(ids=np.array([1.0, 2.0, 3.0])), "ids: expected integers, got dtype float64"),
        (dict(ids=np.array([1, -2, 3])), "ids: value 1 is -2, expected >= 0"),
        (dict(ids=np.array([1, 2, 1])), "ids: id 1 appears twice (values 0 and 2)"),
        (dict(radii=np.array([0.5, 0.0, 0.5])), "radii: value 1 is 0, expected positive and finite"),
        (dict(masses=np.array([1.0, np.nan, 1.0])), "masses: value 1 is NaN, expected positive and finite"),
        (dict(positions=np.array([[0.0, 0, 0], [np.inf, 0, 0], [0, 1, 0]])), "positions: row 1 is not finite"),
        (dict(contacts={"id1": [1], "id2": [2]}), "contacts: missing 'force'"),
        (dict(contacts={"id1": [1], "id2": [9], "force": [[1.0, 0, 0]]}), 'contacts["id2"]: value 0: no particle has id 9'),
        (dict(contacts={"id1": [1], "id2": [2], "force": [[1.0, 0]]}), 'contacts["force"]: expected shape (1, 3), got (1, 2)'),
        (dict(contacts={"id1": [1], "id2": [2], "force": [[1.0, 0, 0]], "torque": [[0, 0, 0]]}), "contacts: unknown key 'torque'"),
        (dict(contacts=[1, 2]), "contacts: expected a dict of arrays"),
        (dict(box=([0, 0, 0], [1, 0, 1])), "box: need lo < hi on every axis"),
        (dict(time=float("nan")), "time: NaN is not finite"),
    ],
)
def test_bad_arguments_are_refused_by_name(change, message):
    with pytest.raises(gf.ArrayError) as e:
        small_frame(**change)
    assert message in str(e.value)
    assert isinstance(e.value, gf.Error)
