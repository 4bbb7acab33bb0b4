#!/usr/bin/python3
"""Exact cell averages of cases/gaussian_3d and the relative L1 error of an OpenFOAM field (openfoam_gaussian_3d.sh).

rho0(x) = exp(-|x - c|^2 / (2 w^2)), c = (0.5, 0.5, 0.5), w = 0.1, in the unit periodic cube; u = (1, 1, 1).
The exact solution is rho0(wrap(x - u t)) (masslab's backward characteristic, no periodic images), so at t = 1
it is rho0 again. The profile is a product of 1D Gaussians, so a cell average is the product of three closed-form
1D averages: (1/dx) int_a^b exp(-(x - c)^2 / (2 w^2)) dx = w sqrt(pi/2) (erf((b - c)/(w sqrt 2)) -
erf((a - c)/(w sqrt 2))) / dx (exact; masslab uses 4-point Gauss-Legendre per axis, within 1e-9 of it here).
Cells are numbered as blockMesh numbers one hex block: x fastest, then y, then z.

  gaussian_3d_field.py init N T_FILE          writes (T_FILE - : stdout) the internalField of 0/T (exact averages at t = 0)
  gaussian_3d_field.py error N T_FILE [t]     relative L1 = sum |T - exact| / sum |exact| of a written field
"""
import math
import re
import sys

CENTER, WIDTH = 0.5, 0.1


def averages_1d(n, t):
    """Cell averages over [i dx, (i+1) dx] of the 1D Gaussian translated by t (periodic, t = 0 or 1 here)."""
    dx = 1.0 / n
    s = WIDTH * math.sqrt(2.0)
    out = []
    for i in range(n):
        a, b = i * dx - t, (i + 1) * dx - t
        a -= math.floor(a)  # wrap (t integer keeps cells whole; general t would split a cell at the seam)
        b = a + dx
        out.append(WIDTH * math.sqrt(math.pi / 2) * (math.erf((b - CENTER) / s) - math.erf((a - CENTER) / s)) / dx)
    return out


def exact(n, t=0.0):
    g = averages_1d(n, t)
    return [g[i] * g[j] * g[k] for k in range(n) for j in range(n) for i in range(n)]


def read_internal_field(path, n):
    text = open(path).read()
    m = re.search(r"internalField\s+nonuniform\s+List<scalar>\s*(\d+)\s*\((.*?)\)\s*;", text, re.S)
    if not m:
        sys.exit(f"{path}: no nonuniform internalField")
    values = [float(v) for v in m.group(2).split()]
    if len(values) != n**3 or int(m.group(1)) != n**3:
        sys.exit(f"{path}: {len(values)} values, expected {n**3}")
    return values


def main():
    if len(sys.argv) < 4 or sys.argv[1] not in ("init", "error"):
        sys.exit(__doc__)
    mode, n, path = sys.argv[1], int(sys.argv[2]), sys.argv[3]
    if mode == "init":
        values = exact(n)
        f = sys.stdout if path == "-" else open(path, "w")
        f.write(f"internalField nonuniform List<scalar>\n{len(values)}\n(\n")
        f.write("\n".join(f"{v:.17g}" for v in values))
        f.write("\n);\n")
        f.flush()
        return
    t = float(sys.argv[4]) if len(sys.argv) > 4 else 1.0
    rho = read_internal_field(path, n)
    ex = exact(n, t)
    l1 = sum(abs(a - b) for a, b in zip(rho, ex))
    print(f"{l1 / sum(abs(b) for b in ex):.6e} {min(rho):.6e} {max(rho):.6e}")


if __name__ == "__main__":
    main()
