"""simulate and convert: thin wrappers of the CLI's commands."""

import subprocess

import numpy as np
import pytest

import grainfield as gf
from conftest import EXAMPLE


def test_simulate_runs_the_cli_and_its_frames_read_back(tmp_path, cli):
    config = tmp_path / "sim.toml"
    run = subprocess.run([cli, "init", "simulate", "--preset", "small-hopper", "-o", str(config)], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    text = config.read_text()
    assert "end = 6.0" in text
    config.write_text(text.replace("end = 6.0", "end = 0.5", 1))
    out = gf.simulate(config, out=tmp_path / "run", executable=cli)
    assert (tmp_path / "run").samefile(out)
    rows = [l for l in (tmp_path / "run" / "discharge.csv").read_text().splitlines() if l and l[0].isdigit()]
    # Rows every output interval (0.25) from t = 0 to the end time 0.5.
    assert [float(r.split(",")[0]) for r in rows] == [0.0, 0.25, 0.5]


def test_simulate_errors(tmp_path, cli):
    with pytest.raises(gf.FormatError, match="no-such.toml: No such file"):
        gf.simulate(tmp_path / "no-such.toml", executable=cli)
    config = tmp_path / "sim.toml"
    subprocess.run([cli, "init", "simulate", "--preset", "small-hopper", "-o", str(config)], check=True, capture_output=True)
    with pytest.raises(gf.SimulationError, match="could not be started"):
        gf.simulate(config, out=tmp_path / "run", executable=tmp_path / "no-such-grainfield")


def test_convert_round_trip_through_csv(tmp_path):
    n = gf.convert(EXAMPLE / "particles_torque.dump", tmp_path / "run.csv", timestep=0.001)
    assert n == 2
    a = list(gf.read_frames(EXAMPLE / "particles_torque.dump", timestep=0.001))
    b = list(gf.read_frames(tmp_path / "run.particles.csv"))
    assert [f.step for f in a] == [f.step for f in b]
    assert np.array_equal(a[1].positions, b[1].positions)
    with pytest.raises(gf.ConfigError, match="convert\\(\\): contact_layout: unknown layout 'matrix'"):
        gf.convert(EXAMPLE / "particles_torque.dump", tmp_path / "x.csv", contact_layout="matrix")
