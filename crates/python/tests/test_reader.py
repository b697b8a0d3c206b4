"""read_frames: the formats registry from Python, lazily, with the config's [input] keys."""

import numpy as np
import pytest

import grainfield as gf
from conftest import EXAMPLE

INPUT = dict(
    contacts=str(EXAMPLE / "contacts.dump"),
    timestep=0.001,
    contact_layout="lammps-pair-local",
    contact_columns={"id1": "c_pp[1]", "id2": "c_pp[2]"},
)


def reader():
    return gf.read_frames(EXAMPLE / "particles_torque.dump", **INPUT)


def test_lammps_dumps_lazily_with_len_times_and_lookup():
    r = reader()
    assert r.format == "lammps"
    assert len(r) == 2
    assert r.times == pytest.approx([5.0, 5.1], abs=1e-12)
    frames = list(r)
    assert [f.step for f in frames] == [5000, 5100]
    assert len(frames[0]) == 100 and len(frames[0].contacts["id1"]) == 189
    assert r[1].step == 5100 and r[-1].step == 5100 and r.at(5.1).step == 5100
    # A reader can be iterated again: each pass opens the files anew.
    assert [f.step for f in r] == [5000, 5100]
    with pytest.raises(IndexError):
        r[2]
    with pytest.raises(KeyError, match="no frame at time 7"):
        r.at(7.0)


def test_binary_frames_by_index(tmp_path):
    out = tmp_path / "run.gfb"
    n = gf.convert(EXAMPLE / "particles_torque.dump", out, timestep=0.001)
    assert n == 2
    r = gf.read_frames(out)
    assert r.format == "binary" and len(r) == 2
    a, b = r[1], list(gf.read_frames(EXAMPLE / "particles_torque.dump", timestep=0.001))[1]
    assert np.array_equal(a.positions, b.positions) and a.time == b.time


@pytest.mark.parametrize(
    "kwargs, error, message",
    [
        (dict(timestep="a"), gf.ConfigError, 'read_frames(): timestep: invalid type: string "a", expected f64'),
        (dict(timestep=-1.0), gf.ConfigError, "read_frames(): input.timestep: expected a positive number, found -1"),
        (dict(timestpe=0.001), gf.ConfigError, "read_frames(): timestpe: unknown field `timestpe`"),
        (dict(format="pdb"), gf.ConfigError, "read_frames(): format: unknown"),
    ],
)
def test_bad_input_keys_get_the_config_messages(kwargs, error, message):
    with pytest.raises(error) as e:
        fmt = kwargs.pop("format", None)
        gf.read_frames(EXAMPLE / "particles_torque.dump", format=fmt, **kwargs)
    assert message in str(e.value)


def test_missing_file_is_a_format_error_naming_it():
    with pytest.raises(gf.FormatError, match="no-such.dump"):
        list(gf.read_frames("no-such.dump", timestep=0.001))
