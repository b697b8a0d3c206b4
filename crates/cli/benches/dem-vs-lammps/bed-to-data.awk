# A one-frame LAMMPS dump of grainfield's (columns id type x y z vx vy vz omegax omegay
# omegaz radius mass, as `grainfield simulate` writes them) as a LAMMPS data file for
# atom_style sphere (Atoms: id type diameter density x y z), in the box of settled-bed.in.
# The velocities are left out: the bed is at rest (|v| ~ 1e-8), and the Debian LAMMPS
# (29 Sep 2021) crashes reading a Velocities section of this size.
# Usage: awk -f bed-to-data.awk particles.80000.dump > bed.data
BEGIN { CONVFMT = "%.17g"; OFMT = "%.17g"; pi = 3.141592653589793 }
/^ITEM: ATOMS/ { rows = 1; next }
rows {
    n++
    d = 2 * $12
    atoms[n] = $1 " 1 " d " " (6 * $13 / (pi * d * d * d)) " " $3 " " $4 " " $5
}
END {
    print "settled bed (grainfield)\n"
    print n " atoms\n1 atom types\n"
    print "-16 16 xlo xhi\n-16 16 ylo yhi\n-1 40 zlo zhi\n"
    print "Atoms # sphere\n"
    for (i = 1; i <= n; i++) print atoms[i]
}
