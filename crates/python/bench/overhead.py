"""The Python path's overhead against the CLI on one frame of the lattice benchmark.

The scene is that of crates/cg/benches/average_lattice.rs for one frame (20 x 20 x 25
simple-cubic spheres, spacing 0.99, 28 600 nearest-neighbour contacts, Gaussian w = 0.5, a
40^3 grid, fields rho, u, T), drawn with numpy's generator (same distributions, other values),
written as LAMMPS dumps with 10 significant digits. Paired runs, alternating, each a fresh
process:

- cli:    `grainfield -q average lattice.toml` (reads the dumps, averages, writes fields.csv);
- python: `python -c "grainfield.average_config('lattice.toml')"` (reads, averages, returns
          the table; interpreter start and `import grainfield, numpy` included).

Each process also reports its own averaging time (the CLI's `-vv` stage timings: "open
frames" + "averaging"; Python: the `average_config` call), so the comparison is made both
end to end and on the averaging alone. Usage:

    python crates/python/bench/overhead.py --grainfield target/release/grainfield --pairs 7
"""

import argparse
import os
import pathlib
import re
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

N = (20, 20, 25)
SPACING = 0.99


def write_scene(folder):
    rng = np.random.default_rng(12345)
    idx = np.array([[i, j, k] for k in range(N[2]) for j in range(N[1]) for i in range(N[0])])
    pos = idx * SPACING + rng.uniform(-0.002, 0.002, idx.shape)
    n = len(pos)
    vel, spin = rng.normal(0, 0.1, (n, 3)), rng.normal(0, 0.1, (n, 3))
    flat = lambda i, j, k: (k * N[1] + j) * N[0] + i
    pairs = []
    for (i, j, k) in idx:
        for d in [(1, 0, 0), (0, 1, 0), (0, 0, 1)]:
            a, b, c = i + d[0], j + d[1], k + d[2]
            if a < N[0] and b < N[1] and c < N[2]:
                pairs.append((flat(i, j, k), flat(a, b, c)))
    pairs = np.array(pairs)
    dvec = pos[pairs[:, 1]] - pos[pairs[:, 0]]
    dist = np.linalg.norm(dvec, axis=1)
    unit = dvec / dist[:, None]
    f = -100.0 * (1.0 - dist)[:, None] * unit
    tang = rng.normal(0, 0.05, f.shape)
    tang -= (tang * unit).sum(axis=1)[:, None] * unit
    f += tang
    t1, t2 = rng.normal(0, 0.01, f.shape), rng.normal(0, 0.01, f.shape)
    head = lambda what, count: (
        f"ITEM: TIMESTEP\n0\nITEM: NUMBER OF {what}\n{count}\nITEM: BOX BOUNDS ff ff ff\n"
        + "-1 20\n-1 20\n-1 25\n"
    )
    atoms = np.column_stack([np.arange(1, n + 1), np.ones(n), pos, vel, spin, np.full(n, 0.5), np.ones(n)])
    with open(folder / "particles.dump", "w") as fh:
        fh.write(head("ATOMS", n) + "ITEM: ATOMS id type x y z vx vy vz omegax omegay omegaz radius mass\n")
        np.savetxt(fh, atoms, fmt=["%d", "%d"] + ["%.10g"] * 11)
    entries = np.column_stack([pairs + 1, f, t1, t2])
    with open(folder / "contacts.dump", "w") as fh:
        fh.write(head("ENTRIES", len(pairs)) + "ITEM: ENTRIES id1 id2 fx fy fz t1x t1y t1z t2x t2y t2z\n")
        np.savetxt(fh, entries, fmt=["%d", "%d"] + ["%.10g"] * 9)
    hi = [(N[0] - 1) * SPACING, (N[1] - 1) * SPACING, (N[2] - 1) * SPACING]
    (folder / "lattice.toml").write_text(
        f"""version = 1
[input]
particles = "particles.dump"
contacts = "contacts.dump"
timestep = 0.001
[kernel]
space = {{ type = "gaussian", w = 0.5 }}
[probes]
type = "grid"
min = [0.0, 0.0, 0.0]
max = [{hi[0]}, {hi[1]}, {hi[2]}]
n = [40, 40, 40]
times = [0.0]
[output]
dir = "out"
fields = ["rho", "u", "T"]
"""
    )
    return len(pairs)


PY = """
import time, sys
t0 = time.perf_counter()
import grainfield
t1 = time.perf_counter()
table = grainfield.average_config(sys.argv[1])
t2 = time.perf_counter()
assert table["rho"].shape == (40, 40, 40)
print(f"averaging {t2 - t1:.6f} import {t1 - t0:.6f}")
"""


def stage_seconds(stderr, name):
    # -vv prints "<stage> took 1.234 s" style lines; sum the ones naming the stage.
    total = 0.0
    for line in stderr.splitlines():
        if name in line:
            m = re.search(r"([0-9.]+)\s*(ms|s)\b", line.split(name, 1)[1])
            if m:
                total += float(m.group(1)) / (1000.0 if m.group(2) == "ms" else 1.0)
    return total


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--grainfield", default="target/release/grainfield")
    ap.add_argument("--pairs", type=int, default=7)
    args = ap.parse_args()
    folder = pathlib.Path(tempfile.mkdtemp(prefix="gf-overhead-"))
    contacts = write_scene(folder)
    config = folder / "lattice.toml"
    print(f"scene: {np.prod(N)} particles, {contacts} contacts, in {folder}; load before: {os.getloadavg()}")
    cli, py, cli_avg, py_avg = [], [], [], []
    for k in range(args.pairs):
        for which in (["cli", "python"] if k % 2 == 0 else ["python", "cli"]):
            t = time.perf_counter()
            if which == "cli":
                r = subprocess.run([args.grainfield, "-vv", "average", str(config)], capture_output=True, text=True)
                cli.append(time.perf_counter() - t)
                assert r.returncode == 0, r.stderr
                cli_avg.append(stage_seconds(r.stderr, "open frames") + stage_seconds(r.stderr, "averaging (the run"))
            else:
                r = subprocess.run([sys.executable, "-c", PY, str(config)], capture_output=True, text=True)
                py.append(time.perf_counter() - t)
                assert r.returncode == 0, r.stderr
                py_avg.append(float(r.stdout.split()[1]))
        print(f"pair {k}: cli {cli[-1]:.3f} s (averaging {cli_avg[-1]:.3f}), python {py[-1]:.3f} s (averaging {py_avg[-1]:.3f})")
    ratio = [p / c for p, c in zip(py, cli)]
    ratio_avg = [p / c for p, c in zip(py_avg, cli_avg)] if all(cli_avg) else []
    med = statistics.median
    print(f"end to end: cli median {med(cli):.3f} s, python median {med(py):.3f} s; python/cli per pair: median {med(ratio):.4f}, min {min(ratio):.4f}, max {max(ratio):.4f}")
    if ratio_avg:
        print(f"averaging alone: python/cli per pair: median {med(ratio_avg):.4f}, min {min(ratio_avg):.4f}, max {max(ratio_avg):.4f}")
    print(f"load after: {os.getloadavg()}")


if __name__ == "__main__":
    main()
