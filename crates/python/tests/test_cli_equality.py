"""A frame built from numpy arrays gives exactly the CLI's fields.csv for the same data.

The data are made here, written as LAMMPS dumps with repr() (shortest round-trip text, so the
CLI's reader gets the same doubles), averaged by `grainfield average` and by
`grainfield.average` on a Frame made from the original arrays; every value of fields.csv
(written with `{:e}`, round-trip exact) must equal the Python table's, bit for bit.
"""

import subprocess

import numpy as np
import pytest

import grainfield as gf

FIELDS = ["rho", "phi", "u", "omega", "T", "T_kin", "T_c", "M", "K"]


def packing(seed=7):
    """A jittered 5x5x4 simple-cubic packing of spheres (d = 1, masses within 10 %: the
    material density is then given explicitly), with a contact for every pair closer than 1.02
    and random forces and torques."""
    rng = np.random.default_rng(seed)
    grid = np.array([[i, j, k] for k in range(4) for j in range(5) for i in range(5)], dtype=np.float64)
    pos = grid * 0.99 + rng.uniform(-0.01, 0.01, grid.shape)
    n = len(pos)
    d = np.linalg.norm(pos[:, None, :] - pos[None, :, :], axis=-1)
    i, j = np.nonzero(np.triu(d < 1.02, k=1))
    m = len(i)
    return dict(
        positions=pos,
        velocities=rng.normal(0, 0.1, (n, 3)),
        spins=rng.normal(0, 0.1, (n, 3)),
        radii=np.full(n, 0.5),
        masses=rng.uniform(0.9, 1.1, n),
        ids=np.arange(1, n + 1) * 3,  # ids that are not indices
        contacts=dict(
            id1=(i + 1) * 3,
            id2=(j + 1) * 3,
            force=rng.normal(0, 1, (m, 3)),
            point=0.5 * (pos[i] + pos[j]),
            torque_i=rng.normal(0, 0.01, (m, 3)),
            torque_j=rng.normal(0, 0.01, (m, 3)),
        ),
    )


def write_dumps(folder, data, lo, hi):
    head = lambda what, count: (
        f"ITEM: TIMESTEP\n0\nITEM: NUMBER OF {what}\n{count}\nITEM: BOX BOUNDS ff ff ff\n"
        + "".join(f"{repr(float(a))} {repr(float(b))}\n" for a, b in zip(lo, hi))
    )
    rows = []
    for k in range(len(data["positions"])):
        vals = [data["ids"][k], 1, *data["positions"][k], *data["velocities"][k], *data["spins"][k], data["radii"][k], data["masses"][k]]
        rows.append(" ".join(repr(v.item() if hasattr(v, "item") else v) for v in vals))
    (folder / "particles.dump").write_text(
        head("ATOMS", len(rows)) + "ITEM: ATOMS id type x y z vx vy vz omegax omegay omegaz radius mass\n" + "\n".join(rows) + "\n"
    )
    c = data["contacts"]
    rows = []
    for k in range(len(c["id1"])):
        vals = [c["id1"][k], c["id2"][k], *c["force"][k], *c["point"][k], *c["torque_i"][k], *c["torque_j"][k]]
        rows.append(" ".join(repr(v.item()) for v in vals))
    (folder / "contacts.dump").write_text(
        head("ENTRIES", len(rows))
        + "ITEM: ENTRIES id1 id2 fx fy fz cx cy cz t1x t1y t1z t2x t2y t2z\n"
        + "\n".join(rows)
        + "\n"
    )


CONFIG = """version = 1
[input]
format = "lammps"
particles = "particles.dump"
contacts = "contacts.dump"
timestep = 0.001
[kernel]
space = {{ type = "johnson-sb", L = 2.0, sigma = 1.0 }}
[probes]
type = "{kind}"
{probes}
times = [0.0]
[averaging]
particle_density = 1.9098593
[output]
dir = "out"
fields = {fields}
"""


def read_fields_csv(path):
    lines = [l for l in path.read_text().splitlines() if not l.startswith("#")]
    columns = lines[0].split(",")
    rows = np.array([[float(v) for v in l.split(",")] for l in lines[1:]])
    return columns, rows


@pytest.mark.parametrize(
    "kind, probes, py_probes",
    [
        ("grid", "min = [0.5, 0.5, 0.5]\nmax = [3.5, 3.5, 2.5]\nn = [3, 4, 2]", gf.Probes.grid([0.5, 0.5, 0.5], [3.5, 3.5, 2.5], [3, 4, 2])),
        (
            "cylindrical",
            "origin = [2.0, 2.0, 0.0]\nr = [0.0, 1.5, 4]\nz = [0.5, 2.5, 3]",
            gf.Probes.cylindrical(r=(0.0, 1.5, 4), z=(0.5, 2.5, 3), origin=(2.0, 2.0, 0.0)),
        ),
    ],
)
def test_numpy_frame_equals_cli_fields_csv(tmp_path, cli, kind, probes, py_probes):
    data = packing()
    lo, hi = data["positions"].min(axis=0) - 1.0, data["positions"].max(axis=0) + 1.0
    write_dumps(tmp_path, data, lo, hi)
    fields = "[" + ", ".join(f'"{f}"' for f in FIELDS) + "]"
    (tmp_path / "average.toml").write_text(CONFIG.format(kind=kind, probes=probes, fields=fields))
    run = subprocess.run([cli, "-q", "average", str(tmp_path / "average.toml")], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    columns, rows = read_fields_csv(tmp_path / "out" / "fields.csv")

    frame = gf.Frame(**data, time=0.0, box=(lo, hi))
    table = gf.average(frame, kernel=gf.Kernel.johnson_sb(2.0, 1.0), probes=py_probes, fields=FIELDS, times=[0.0], averaging={"particle_density": 1.9098593})
    assert table.columns == columns
    ours = np.stack([table.column(c) for c in columns], axis=1)
    assert ours.shape == rows.shape
    same = (ours.view(np.uint64) == rows.view(np.uint64)) | (np.isnan(ours) & np.isnan(rows))
    bad = np.argwhere(~same)
    assert bad.size == 0, (
        f"{len(bad)} values differ, first: row {bad[0][0]} column {columns[bad[0][1]]}: "
        f"{ours[tuple(bad[0])]!r} vs CLI {rows[tuple(bad[0])]!r}"
    )
    # The grid-shaped arrays hold the same values, rearranged.
    assert np.array_equal(np.sort(table["rho"].ravel()), np.sort(rows[:, columns.index("rho")]))
