"""average / average_config: shapes, coordinates, options as objects or TOML dicts, the CLI's
messages, progress, Ctrl-C."""

import os
import signal
import subprocess
import threading

import numpy as np
import pytest

import grainfield as gf
from conftest import EXAMPLE, fcc, unit_spheres

SB = gf.Kernel.johnson_sb(4.0, 1.0)


def lattice(n=5, time=0.0):
    return gf.Frame(**unit_spheres(fcc(n)), time=time)


def test_grid_shape_axes_and_tensor_components():
    t = gf.average(lattice(), kernel=SB, probes=gf.Probes.grid([1, 2, 3], [4, 5, 6], [3, 4, 5]), fields=["rho", "u", "T_kin"])
    assert t.shape == (3, 4, 5) and t.dims == ["x", "y", "z"]
    assert t["rho"].shape == (3, 4, 5) and t["u"].shape == (3, 4, 5, 3) and t["T_kin"].shape == (3, 4, 5, 3, 3)
    # Cell centres, as the engine put its probes.
    np.testing.assert_allclose(t.x, [1.5, 2.5, 3.5], rtol=0, atol=1e-15)
    np.testing.assert_allclose(t.z, 3 + (np.arange(5) + 0.5) * 0.6, rtol=0, atol=1e-15)
    assert set(t.coords) == {"x", "y", "z"}
    # Each grid point is the row whose coordinate columns are its x, y, z; T[..., a, b] = T_ab.
    x, y, z, rho, txy = (t.column(c) for c in ["x", "y", "z", "rho", "T_kin_xy"])
    for k in [0, 7, len(x) - 1]:
        i, j, l = np.searchsorted(t.x, x[k]), np.searchsorted(t.y, y[k]), np.searchsorted(t.z, z[k])
        assert t["rho"][i, j, l] == rho[k] and t["T_kin"][i, j, l, 0, 1] == txy[k]
    assert "rho" in t and "T_kin_xy" in t and "nope" not in t
    with pytest.raises(KeyError, match="no field or column 'nope'"):
        t["nope"]


def test_points_cylinders_sectors_and_time_axis():
    f0, f1 = lattice(time=0.0), lattice(time=1.0)
    t = gf.average([f0, f1], kernel=SB, probes=gf.Probes.points([[3, 3, 3], [4, 4, 4]]), fields=["rho"])
    assert t["rho"].shape == (2, 2)  # two times (the frames' own), two points
    assert np.array_equal(t.times, [0.0, 1.0])
    # A static configuration: the same field at both times, bit for bit.
    assert np.array_equal(t["rho"][0], t["rho"][1])
    c = gf.average(f0, kernel=SB, probes=gf.Probes.cylindrical(r=(0, 2, 5), z=(2, 4, 3), origin=(3.5, 3.5, 0)), fields=["rho", "u"])
    assert c["rho"].shape == (5, 3) and c["u"].shape == (5, 3, 3)
    assert c.components == ["r", "theta", "z"]
    np.testing.assert_allclose(c.r, [0, 0.5, 1, 1.5, 2])
    np.testing.assert_allclose(c.z, [2, 3, 4])
    s = gf.average(f0, kernel=SB, probes=gf.Probes.cylindrical(r=(1, 2, 2), z=(2, 4, 3), origin=(3.5, 3.5, 0), mode="sectors", n_theta=4), fields=["rho"])
    assert s["rho"].shape == (2, 3, 4) and s.dims == ["r", "z", "theta"]
    np.testing.assert_allclose(s.theta, np.arange(4) * np.pi / 2)


def test_options_as_toml_dicts_equal_objects():
    f = lattice()
    a = gf.average(f, kernel=SB, probes=gf.Probes.grid([1, 1, 1], [4, 4, 4], [2, 2, 2]), fields=["rho", "T"])
    b = gf.average(
        f,
        kernel={"space": {"type": "johnson-sb", "L": 4.0, "sigma": 1.0}, "time": {"type": "none"}},
        probes={"type": "grid", "min": [1, 1, 1], "max": [4.0, 4, 4], "n": np.array([2, 2, 2])},
        fields=["rho", "T"],
        averaging={"fluctuation": "at-probe"},
        boundary={"treatment": "zhu-yu"},
    )
    assert np.array_equal(a["T"], b["T"]) and np.array_equal(a["rho"], b["rho"])


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(kernel={"type": "gaussian", "w": -1.0}), "average(): kernel.space: Gaussian kernel: the width w must be finite and > 0, got w = -1"),
        (dict(fields=["rho", "density"]), "average(): output.fields: unknown field 'density'"),
        (dict(probes={"type": "grid", "min": [0, 0, 0], "max": [1, 1, 1]}), "average(): probes: missing field `n`"),
        (dict(averaging={"fluctuation": "at-wall"}), "average(): averaging.fluctuation: unknown variant `at-wall`"),
        (dict(boundary={"mirror": "naive"}), "average(): boundary.mirror: mirror images need the vessel's [[walls]]"),
        (dict(output={"units": "si"}), "average(): units: SI input or output needs [units] diameter"),
        (dict(times=[float("nan")]), "average(): probes.times: output times must be finite"),
    ],
)
def test_bad_options_get_the_config_messages(kwargs, message):
    args = dict(kernel=SB, probes=gf.Probes.grid([0, 0, 0], [1, 1, 1], [1, 1, 1]), fields=["rho"])
    args.update(kwargs)
    with pytest.raises(gf.ConfigError) as e:
        gf.average(lattice(), **args)
    assert message in str(e.value)


def test_kernel_objects_refuse_bad_parameters():
    with pytest.raises(gf.ConfigError, match=r"Kernel.johnson_sb\(L=4, sigma=0.5\): space Johnson S_B kernel: sigma = 0.5 is below"):
        gf.Kernel.johnson_sb(4.0, 0.5)
    with pytest.raises(gf.ConfigError, match="TimeKernel.uniform"):
        gf.TimeKernel.uniform(-1.0)


def test_missing_data_is_an_averaging_error():
    f = gf.Frame(**unit_spheres([[0, 0, 0], [1, 0, 0]]), contacts={"id1": [1], "id2": [2], "force": [[-1.0, 0, 0]]})
    with pytest.raises(gf.AveragingError, match="M_c"):
        gf.average(f, kernel=SB, probes=gf.Probes.points([[0.5, 0, 0]]), fields=["M_c"])


def test_frames_must_be_frames():
    with pytest.raises(gf.ArrayError, match="frames: expected grainfield.Frame items, got int"):
        gf.average(iter([1, 2]), kernel=SB, probes=gf.Probes.points([[0, 0, 0]]), fields=["rho"], times=[0.0])
    with pytest.raises(gf.ConfigError, match="average\\(\\): times: give the output times"):
        gf.average(iter([lattice()]), kernel=SB, probes=gf.Probes.points([[0, 0, 0]]), fields=["rho"])


def test_average_config_matches_the_cli(tmp_path, cli):
    """average_config runs the example config as `grainfield average` does: same values, and a
    broken config gets the CLI's own message."""
    t = gf.average_config(EXAMPLE / "average.toml", threads=2)
    out = tmp_path / "out"
    run = subprocess.run([cli, "-q", "average", str(EXAMPLE / "average.toml"), "--out", str(out)], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    lines = [l for l in (out / "fields.csv").read_text().splitlines() if not l.startswith("#")]
    columns = lines[0].split(",")
    assert t.columns == columns
    rows = np.array([[float(v) for v in l.split(",")] for l in lines[1:]])
    ours = np.stack([t.column(c) for c in columns], axis=1)
    assert np.array_equal(ours, rows, equal_nan=True)
    bad = tmp_path / "bad.toml"
    bad.write_text((EXAMPLE / "average.toml").read_text().replace("sigma = 1.0", "sigma = 0.1").replace('"particles_torque.dump"', f'"{EXAMPLE / "particles_torque.dump"}"'))
    run = subprocess.run([cli, "-q", "average", str(bad)], capture_output=True, text=True)
    assert run.returncode != 0
    with pytest.raises(gf.ConfigError) as e:
        gf.average_config(bad)
    assert run.stderr.splitlines()[0] == "error: " + str(e.value).splitlines()[0]


def test_progress_callback_reaches_the_total():
    seen = []
    f = lattice(7)
    t = gf.average(f, kernel=SB, probes=gf.Probes.grid([1, 1, 1], [8, 8, 8], [12, 12, 12]), fields=["rho", "T"], progress=lambda d, n: seen.append((d, n)))
    assert seen and seen[-1] == (12**3, 12**3)
    assert all(n == 12**3 for _, n in seen) and [d for d, _ in seen] == sorted(d for d, _ in seen)
    assert t["rho"].shape == (12, 12, 12)


def test_progress_callback_exception_stops_the_run():
    class Stop(Exception):
        pass

    def progress(done, total):
        raise Stop()

    with pytest.raises(Stop):
        gf.average(lattice(9), kernel=SB, probes=gf.Probes.grid([0, 0, 0], [12, 12, 12], [40, 40, 40]), fields=["rho", "T"], progress=progress)


def test_ctrl_c_raises_keyboard_interrupt():
    """SIGINT during a run (as Ctrl-C sends it) stops it with KeyboardInterrupt before its end:
    the progress never reaches the total (a run that finished and only then let Python see the
    signal would report the total first). The progress goes to a builtin (`dict.__setitem__`),
    which runs no Python code, so the signal is seen by the run's own check, not by a callback.
    The run is large enough (10^6 probes) to be still going 0.3 s after its start on any
    machine."""
    seen = {}
    timer = threading.Timer(0.3, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            gf.average(
                lattice(9),
                kernel=SB,
                probes=gf.Probes.grid([0, 0, 0], [12, 12, 12], [100, 100, 100]),
                fields=["rho", "T"],
                progress=seen.__setitem__,
            )
    finally:
        timer.cancel()
    total = 100**3
    assert all(t == total for t in seen.values())
    assert max(seen, default=0) < total


def test_to_dataframe_and_to_xarray():
    pd = pytest.importorskip("pandas")
    t = gf.average([lattice(time=0.0), lattice(time=1.0)], kernel=SB, probes=gf.Probes.grid([1, 1, 1], [4, 4, 4], [2, 3, 4]), fields=["rho", "u"])
    df = t.to_dataframe()
    assert list(df.columns) == t.columns and len(df) == 2 * 24
    xr = pytest.importorskip("xarray")
    ds = t.to_xarray()
    assert ds["rho"].dims == ("t", "x", "y", "z") and ds["u"].dims == ("t", "x", "y", "z", "i")
    assert np.array_equal(ds["u"].values, t["u"])


def two_species_cluster():
    """Four unit spheres in a touching square, species 1, 2, 1, 2, with contacts within and
    across the species (forces of no symmetry, so no term cancels by accident)."""
    args = unit_spheres([[0.0, 0, 0], [1.0, 0, 0], [0, 1.0, 0], [1.0, 1.0, 0]])
    contacts = {
        "id1": np.array([1, 1, 2, 3]),
        "id2": np.array([2, 3, 4, 4]),
        "force": np.array([[-0.7, 0.1, 0.05], [0.2, -0.9, 0.1], [0.05, -0.6, -0.2], [-0.8, 0.3, 0.0]]),
    }
    return gf.Frame(**args, contacts=contacts, types=np.array([1, 2, 1, 2]))


def test_partial_fields_by_species_sum_to_the_totals():
    # docs/method.md §13: rho and the contact stress of each species sum to the total (a
    # contact across the species counts half at each end, on its half branch), so the sums
    # agree to rounding: 1e-12 of the largest value.
    f = two_species_cluster()
    probes = gf.Probes.points([[0.5, 0.5, 0.0], [0.2, 0.9, 0.1], [1.1, 0.3, -0.2]])
    kernel = gf.Kernel.gaussian(0.5)
    total = gf.average(f, kernel=kernel, probes=probes, fields=["rho", "T_c"])
    parts = [gf.average(f, kernel=kernel, probes=probes, fields=["rho", "T_c"], averaging={"species": [s]}) for s in (1, 2)]
    for name in ["rho", "T_c"]:
        scale = np.abs(total[name]).max()
        assert scale > 0, name
        np.testing.assert_allclose(parts[0][name] + parts[1][name], total[name], rtol=0, atol=1e-12 * scale)
        # Each species alone is not the total: the split is real.
        assert np.abs(parts[0][name] - total[name]).max() > 1e-3 * scale, name
    with pytest.raises(gf.ConfigError, match="species"):
        gf.average(f, kernel=kernel, probes=probes, fields=["rho"], averaging={"species": []})
