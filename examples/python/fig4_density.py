"""Fig. 4 of Zhu & Yu (2002), packing fraction across the hopper at z = 4 and 8, from Python.

Averages the frames of the quick reproduction run through the Python package, with the run's
own averaging configs (the paper's two-point profiles and the azimuthal ones), checks that the
values are those of the CLI's fields.csv beside them, and plots the profiles with matplotlib:

    cargo run --release -- reproduce zhu-yu-2002 --quick      # writes reproduce-zhu-yu-2002-quick/
    pip install ./crates/python matplotlib
    python examples/python/fig4_density.py reproduce-zhu-yu-2002-quick

Writes fig4-density-python.png into the run's folder.
"""

import pathlib
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

import grainfield as gf


def cli_column(folder, name):
    """A column of the CLI's fields.csv (`#` comment lines, a header, rows)."""
    lines = [l for l in (folder / "fields.csv").read_text().splitlines() if not l.startswith("#")]
    k = lines[0].split(",").index(name)
    return np.array([float(l.split(",")[k]) for l in lines[1:]])


def main(run):
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for mode, style in [("paper", "o-"), ("azimuthal", "--")]:
        config = run / f"profiles-{mode}.toml"
        table = gf.average_config(config, progress=lambda done, total: None)
        same = np.array_equal(table.column("phi"), cli_column(run / f"profiles-{mode}", "phi"))
        print(f"{config.name}: phi {'equals' if same else 'DIFFERS FROM'} the CLI's fields.csv")
        phi = table["phi"]  # (n_r, n_z): radii along the first axis, heights along the second
        for k, z in enumerate(table.z):
            ax.plot(table.r, phi[:, k], style, color=f"C{k}", label=f"z = {z:g} ({mode})")
    ax.set_xlabel("r / d")
    ax.set_ylabel("packing fraction φ")
    ax.set_title("Fig. 4: packing fraction (quick hopper, grainfield from Python)")
    ax.legend()
    out = run / "fig4-density-python.png"
    fig.savefig(out, dpi=120, bbox_inches="tight")
    print(f"wrote {out}")


if __name__ == "__main__":
    main(pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else "reproduce-zhu-yu-2002-quick"))
