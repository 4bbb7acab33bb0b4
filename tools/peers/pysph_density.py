#!/usr/bin/python3
"""PySPH against masslab: summation density throughput and a whole SPH advection run (masslab issue 10, item 5).

Optional for users, never run by CI. Needs Debian's python3-pysph (apt-get install -y python3-pysph) and runs
with /usr/bin/python3; the masslab numbers come from ./build/masslab (build it first). The first PySPH call
compiles its Cython code (cached under ~/.pysph), which is never timed.

What is compared (both on the same machine, same thread count, default 2, OMP_NUM_THREADS for PySPH):

1. Summation density including the neighbour search, pairs/s.
   Particles: N^3 lattice (default N = 64) at the cell centres of the unit periodic box, uniform density 1
   (m = dx^3), cubic spline kernel (support 2h), h = 1.2 dx: the particle set of cases/lattice_sph_3d.toml.
   PySPH: DomainManager periodic in x, y, z (ghost particles), LinkedListNNPS (cache on), one Group with
   basic_equations.SummationDensity; timed: update_domain + nnps.update + the density evaluation (fastest of the
   repeats after one untimed warm-up that compiles and faults in the memory).
   masslab: `masslab bench cases/lattice_sph_3d.toml --solver sph --throughput --threads T`
   (compare/sph_bench.cpp: cell-list build + fused summation sweep, fastest of the repeats).
   Pairs: pairs i != j with 0 < r < 2h, counted here by a PySPH equation in an untimed pass; masslab counts the
   same pairs. pairs/s = pairs / (search + density seconds).

2. A whole SPH advection run, particle-steps/s = particles x steps / wall seconds of the time loop.
   masslab: `masslab run cases/lattice_sph_3d.toml --solver sph` (u = (1, 0.5, 0.25), t_end 0.25, cubic,
   h/dx 1.2, summation density, rk4, CFL 0.4); its wall_s (summary.json) times the time loop and the summation
   density at t_end; the density at t = 0 is part of its set-up, not timed.
   PySPH: the same particles, velocity, step count and dt = t_end / steps (the steps masslab took), a classical
   RK4 integrator written as a PySPH Integrator + IntegratorStep (4 stages on dx/dt = u; PySPH ships no RK4),
   compiled by PySPH. Density evaluations per step: 0 in both (summation density is a function of the positions
   and dx/dt = u does not depend on it; masslab evaluates it at output times only), so the PySPH step calls no
   compute_accelerations; the density at t = 0 is computed before the clock starts and the one at t_end (with
   update_domain + nnps.update) inside it, as in masslab. PySPH wraps the periodic positions at that final
   update_domain (masslab wraps once per step): this spares PySPH work, never adds any. Each code's fastest of
   --repeats whole runs counts.
   The script checks that both final densities are uniform (lattice floor) and that the particles moved by
   u t_end.

OpenMP: both codes use the system libgomp with OMP_NUM_THREADS = --threads; --wait-policy sets OMP_WAIT_POLICY
for both (on a machine loaded by other work, libgomp's spinning waits cost PySPH's many short parallel loops a
scheduler time slice each: at n = 16 under load 8, 0.2 s per RK4 step with the default, 0.0002 s with passive).

Printed: the PySPH and masslab numbers and the ratios masslab / PySPH. Usage:
   /usr/bin/python3 tools/peers/pysph_density.py [--n 64] [--threads 2] [--repeats 3] [--masslab build/masslab]
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time


def parse_args():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--n", type=int, default=64, help="particles per axis (masslab's case is 64)")
    p.add_argument("--threads", type=int, default=2, help="threads for both (OpenMP)")
    p.add_argument("--repeats", type=int, default=3,
                   help="timed repeats of the density and of the whole run, for each code; the fastest counts")
    p.add_argument("--masslab", default="build/masslab", help="the masslab binary")
    p.add_argument("--case", default="cases/lattice_sph_3d.toml", help="masslab case (its [sph] settings)")
    p.add_argument("--skip-masslab", action="store_true", help="PySPH numbers only")
    p.add_argument("--wait-policy", choices=("inherit", "passive", "active"), default="inherit",
                   help="OMP_WAIT_POLICY for both codes (on a loaded machine, spinning threads cost PySPH's short "
                        "parallel loops a time slice each: passive measures the codes, not the scheduler)")
    return p.parse_args()


ARGS = parse_args()
os.environ["OMP_NUM_THREADS"] = str(ARGS.threads)  # before PySPH loads libgomp; masslab inherits both
if ARGS.wait_policy != "inherit":
    os.environ["OMP_WAIT_POLICY"] = ARGS.wait_policy

import numpy as np  # noqa: E402
from compyle.config import get_config  # noqa: E402
from pysph.base.kernels import CubicSpline  # noqa: E402
from pysph.base.nnps import DomainManager, LinkedListNNPS  # noqa: E402
from pysph.base.utils import get_particle_array  # noqa: E402
from pysph.sph.acceleration_eval import AccelerationEval  # noqa: E402
from pysph.sph.basic_equations import SummationDensity  # noqa: E402
from pysph.sph.equation import Equation, Group  # noqa: E402
from pysph.sph.integrator import Integrator  # noqa: E402
from pysph.sph.integrator_step import IntegratorStep  # noqa: E402
from pysph.sph.sph_compiler import SPHCompiler  # noqa: E402

H_OVER_DX = 1.2
VELOCITY = (1.0, 0.5, 0.25)  # cases/lattice_sph_3d.toml
T_END = 0.25
CFL = 0.4


class CountPairs(Equation):
    """Pairs i != j with 0 < r_ij < 2 h (the cubic spline's support): the pairs a summation evaluates."""

    def initialize(self, d_idx, d_npairs):
        d_npairs[d_idx] = 0.0

    def loop(self, d_idx, d_npairs, RIJ, HIJ):
        if RIJ > 1e-12 * HIJ and RIJ < 2.0 * HIJ:
            d_npairs[d_idx] += 1.0


class RK4Step(IntegratorStep):
    """Classical RK4 on dx/dt = u with u stored per particle (uniform here): k1..k4 = u at the stage positions."""

    def initialize(self, d_idx, d_x, d_y, d_z, d_x0, d_y0, d_z0):
        d_x0[d_idx] = d_x[d_idx]
        d_y0[d_idx] = d_y[d_idx]
        d_z0[d_idx] = d_z[d_idx]

    def stage1(self, d_idx, d_x, d_y, d_z, d_x0, d_y0, d_z0, d_u, d_v, d_w, d_kx, d_ky, d_kz, dt):
        d_kx[d_idx] = d_u[d_idx]
        d_ky[d_idx] = d_v[d_idx]
        d_kz[d_idx] = d_w[d_idx]
        d_x[d_idx] = d_x0[d_idx] + 0.5 * dt * d_u[d_idx]
        d_y[d_idx] = d_y0[d_idx] + 0.5 * dt * d_v[d_idx]
        d_z[d_idx] = d_z0[d_idx] + 0.5 * dt * d_w[d_idx]

    def stage2(self, d_idx, d_x, d_y, d_z, d_x0, d_y0, d_z0, d_u, d_v, d_w, d_kx, d_ky, d_kz, dt):
        d_kx[d_idx] += 2.0 * d_u[d_idx]
        d_ky[d_idx] += 2.0 * d_v[d_idx]
        d_kz[d_idx] += 2.0 * d_w[d_idx]
        d_x[d_idx] = d_x0[d_idx] + 0.5 * dt * d_u[d_idx]
        d_y[d_idx] = d_y0[d_idx] + 0.5 * dt * d_v[d_idx]
        d_z[d_idx] = d_z0[d_idx] + 0.5 * dt * d_w[d_idx]

    def stage3(self, d_idx, d_x, d_y, d_z, d_x0, d_y0, d_z0, d_u, d_v, d_w, d_kx, d_ky, d_kz, dt):
        d_kx[d_idx] += 2.0 * d_u[d_idx]
        d_ky[d_idx] += 2.0 * d_v[d_idx]
        d_kz[d_idx] += 2.0 * d_w[d_idx]
        d_x[d_idx] = d_x0[d_idx] + dt * d_u[d_idx]
        d_y[d_idx] = d_y0[d_idx] + dt * d_v[d_idx]
        d_z[d_idx] = d_z0[d_idx] + dt * d_w[d_idx]

    def stage4(self, d_idx, d_x, d_y, d_z, d_x0, d_y0, d_z0, d_u, d_v, d_w, d_kx, d_ky, d_kz, dt):
        d_kx[d_idx] += d_u[d_idx]
        d_ky[d_idx] += d_v[d_idx]
        d_kz[d_idx] += d_w[d_idx]
        d_x[d_idx] = d_x0[d_idx] + dt * d_kx[d_idx] / 6.0
        d_y[d_idx] = d_y0[d_idx] + dt * d_ky[d_idx] / 6.0
        d_z[d_idx] = d_z0[d_idx] + dt * d_kz[d_idx] / 6.0


class RK4Integrator(Integrator):
    """Four stages per step, no density evaluation inside the step (dx/dt = u does not depend on rho)."""

    def one_timestep(self, t, dt):
        self.initialize()
        self.stage1()
        self.do_post_stage(0.5 * dt, 1)
        self.stage2()
        self.do_post_stage(0.5 * dt, 2)
        self.stage3()
        self.do_post_stage(dt, 3)
        self.stage4()
        self.do_post_stage(dt, 4)


def lattice(n):
    dx = 1.0 / n
    c = (np.arange(n) + 0.5) * dx
    z, y, x = np.meshgrid(c, c, c, indexing="ij")  # x fastest
    h = H_OVER_DX * dx
    pa = get_particle_array(name="fluid", x=x.ravel(), y=y.ravel(), z=z.ravel(), m=np.full(n**3, dx**3),
                            h=np.full(n**3, h), rho=np.ones(n**3))
    for name in ("npairs", "x0", "y0", "z0", "kx", "ky", "kz"):
        pa.add_property(name)
    pa.u[:], pa.v[:], pa.w[:] = VELOCITY
    return pa, dx


def periodic_box():
    return DomainManager(xmin=0.0, xmax=1.0, ymin=0.0, ymax=1.0, zmin=0.0, zmax=1.0, periodic_in_x=True,
                         periodic_in_y=True, periodic_in_z=True)


def make_eval(pa, equations, integrator=None):
    """AccelerationEval + SPHCompiler + LinkedListNNPS, as pysph.solver.Solver.setup builds them."""
    kernel = CubicSpline(dim=3)
    a_eval = AccelerationEval([pa], equations, kernel)
    SPHCompiler(a_eval, integrator).compile()
    nnps = LinkedListNNPS(dim=3, particles=[pa], radius_scale=kernel.radius_scale, domain=periodic_box(),
                          cache=True)
    a_eval.set_nnps(nnps)
    if integrator is not None:
        integrator.set_nnps(nnps)
        integrator.set_fixed_h(True)
    return a_eval, nnps


def pysph_density(n, repeats):
    pa, _ = lattice(n)
    a_eval, nnps = make_eval(pa, [Group(equations=[SummationDensity(dest="fluid", sources=["fluid"])])])
    best = None
    for r in range(repeats + 1):  # r = 0: warm-up, not counted
        t0 = time.perf_counter()
        nnps.update_domain()
        nnps.update()
        t1 = time.perf_counter()
        a_eval.compute(0.0, 0.1)
        t2 = time.perf_counter()
        if r > 0 and (best is None or t2 - t0 < best[0] + best[1]):
            best = (t1 - t0, t2 - t1)
    real = pa.get_number_of_particles(real=True)
    rho = pa.rho[:real].copy()
    count_pa, _ = lattice(n)
    c_eval, c_nnps = make_eval(count_pa, [Group(equations=[CountPairs(dest="fluid", sources=["fluid"])])])
    c_nnps.update_domain()
    c_nnps.update()
    c_eval.compute(0.0, 0.1)
    pairs = int(round(count_pa.npairs[:count_pa.get_number_of_particles(real=True)].sum()))
    return {"particles": real, "pairs": pairs, "search_s": best[0], "density_s": best[1],
            "pairs_per_s": pairs / (best[0] + best[1]), "rho_min": float(rho.min()), "rho_max": float(rho.max())}


def pysph_run(n, steps):
    pa, dx = lattice(n)
    integrator = RK4Integrator(fluid=RK4Step())
    a_eval, nnps = make_eval(pa, [Group(equations=[SummationDensity(dest="fluid", sources=["fluid"])])],
                             integrator)
    dt = T_END / steps
    nnps.update_domain()
    nnps.update()
    a_eval.compute(0.0, dt)  # density at t = 0: set-up, not timed (as in masslab)
    x_start = pa.x[:n**3].copy()
    t = 0.0
    t0 = time.perf_counter()
    for _ in range(steps):
        integrator.step(t, dt)
        t += dt
    integrator.update_domain()
    integrator.compute_accelerations()  # nnps.update + summation density at t_end
    wall = time.perf_counter() - t0
    real = pa.get_number_of_particles(real=True)
    moved = np.mod(x_start + VELOCITY[0] * T_END, 1.0)
    # particles keep their order (no ghost is real); distance on the torus
    shift = np.abs(pa.x[:real] - moved)
    shift = np.minimum(shift, 1.0 - shift)
    return {"particles": real, "steps": steps, "dt": dt, "wall_s": wall, "particle_steps_per_s": real * steps / wall,
            "rho_min": float(pa.rho[:real].min()), "rho_max": float(pa.rho[:real].max()),
            "max_position_error": float(shift.max())}


def masslab(args, extra):
    out = tempfile.mkdtemp(prefix="masslab_peers_")
    cmd = [args.masslab] + extra + ["--out", out]
    env = dict(os.environ, OMP_NUM_THREADS=str(args.threads))
    text = subprocess.run(cmd, check=True, capture_output=True, text=True, env=env).stdout
    with open(os.path.join(out, "summary.json")) as f:
        return json.load(f), text, out


def main():
    a = ARGS
    n = a.n
    print(f"machine: {os.cpu_count()} CPUs; load {os.getloadavg()[0]:.2f} {os.getloadavg()[1]:.2f} "
          f"{os.getloadavg()[2]:.2f}; threads {a.threads}; OMP_WAIT_POLICY "
          f"{os.environ.get('OMP_WAIT_POLICY', '(unset)')}")
    get_config().use_openmp = a.threads > 1
    ml_run = None
    steps = None
    if not a.skip_masslab:
        sets = [f"--set", f"sph.particles=[{n},{n},{n}]"]
        bench, _, _ = masslab(a, ["bench", a.case, "--solver", "sph", "--throughput", "--threads", str(a.threads),
                                  "--repeats", str(a.repeats)] + sets)
        ml_bench = bench["throughput"]
        for _ in range(a.repeats):  # the fastest whole run counts, as for PySPH's
            run, _, _ = masslab(a, ["run", a.case, "--solver", "sph"] + sets)
            if ml_run is None or run["solvers"]["sph"]["wall_s"] < ml_run["wall_s"]:
                ml_run = run["solvers"]["sph"]
        steps = ml_run["steps"]
        mb = ml_bench
        print(f"masslab density: {mb['particles']} particles, {mb['pairs']} pairs, cell list {mb['cell_build_s']:.4f} s"
              f" + density {mb['density_s']:.4f} s: {mb['pair_interactions_per_s']:.3e} pairs/s ({mb['threads']} threads)")
        mr = ml_run
        mps = mr["samples"] * mr["steps"] / mr["wall_s"]
        print(f"masslab run: {mr['settings']}; {mr['samples']} particles x {mr['steps']} steps in {mr['wall_s']:.4f} s:"
              f" {mps:.3e} particle-steps/s (relative L1 {mr['rel_L1']:.2e})")
    if steps is None:
        speed = float(np.linalg.norm(VELOCITY))
        steps = int(np.ceil(T_END / (CFL * (1.0 / n) / speed)))
    d = pysph_density(n, a.repeats)
    print(f"PySPH density: {d['particles']} particles, {d['pairs']} pairs, update_domain + nnps.update "
          f"{d['search_s']:.4f} s + density {d['density_s']:.4f} s: {d['pairs_per_s']:.3e} pairs/s "
          f"(rho in [{d['rho_min']:.6f}, {d['rho_max']:.6f}])")
    r = min((pysph_run(n, steps) for _ in range(a.repeats)), key=lambda run: run["wall_s"])
    print(f"PySPH run: RK4, {r['particles']} particles x {r['steps']} steps (dt {r['dt']:.5g}) in {r['wall_s']:.4f} s: "
          f"{r['particle_steps_per_s']:.3e} particle-steps/s (rho in [{r['rho_min']:.6f}, {r['rho_max']:.6f}], "
          f"max |x - x_exact| {r['max_position_error']:.1e})")
    if ml_run is not None:
        if mb["pairs"] != d["pairs"]:
            print(f"warning: pair counts differ (masslab {mb['pairs']}, PySPH {d['pairs']})")
        print(f"ratio masslab / PySPH: density {mb['pair_interactions_per_s'] / d['pairs_per_s']:.1f}x, "
              f"whole run {mps / r['particle_steps_per_s']:.1f}x")
    print(f"load after: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    sys.exit(main())
