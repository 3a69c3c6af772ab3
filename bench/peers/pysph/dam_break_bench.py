"""Benchmark 2D dam break for PySPH, configured like plunge's cases/bench/dam_break.toml.

Water column 1 m x 2 m at dx = 0.01 m (100 x 200 = 20 000 particles at cell centres) in a
3 m x 2.2 m open tank; walls are the same lattice continued behind the wall lines: 4 layers at
0.5, 1.5, 2.5, 3.5 dx behind x = 0, y = 0 and x = 3 (2 992 particles, the same positions as
plunge's edge + 3 dummy layers). WCSPHScheme (Tait gamma 7, continuity density, artificial
viscosity alpha, DBC-like walls whose density evolves by continuity), Wendland C2
(PySPH's WendlandQuintic, support 2h), h = hdx dx, PEC integrator (one force evaluation per
step), adaptive dt with CFL.

The time loop is timed by solver callbacks: from just before the first step to just after the
last (setup, code generation/compilation and the initial acceleration evaluation excluded).
"""
import sys
import time

import numpy as np

from pysph.base.kernels import WendlandQuintic
from pysph.base.utils import get_particle_array
from pysph.solver.application import Application
from pysph.sph.equation import Equation
from pysph.sph.scheme import WCSPHScheme
from pysph.sph.basic_equations import XSPHCorrection
from pysph.sph.integrator import PECIntegrator

RHO0 = 1000.0
G = 9.81
GAMMA = 7.0


class PositionRate(Equation):
    """dx/dt = u (XSPH switched off, without a neighbour loop)."""

    def initialize(self, d_idx, d_ax, d_ay, d_az):
        d_ax[d_idx] = 0.0
        d_ay[d_idx] = 0.0
        d_az[d_idx] = 0.0

    def post_loop(self, d_idx, d_ax, d_ay, d_az, d_u, d_v, d_w):
        d_ax[d_idx] = d_u[d_idx]
        d_ay[d_idx] = d_v[d_idx]
        d_az[d_idx] = d_w[d_idx]


class BenchDamBreak(Application):
    def add_user_options(self, group):
        group.add_argument('--dx', type=float, default=0.01, dest='dx')
        group.add_argument('--hdx', type=float, default=1.414, dest='hdx')
        group.add_argument('--c0', type=float, default=88.0, dest='c0')
        group.add_argument('--av-alpha', type=float, default=0.01, dest='av_alpha')
        group.add_argument('--bench-cfl', type=float, default=0.2, dest='bench_cfl')
        group.add_argument('--xsph', action='store_true', default=False, dest='xsph',
                           help='keep the scheme\'s XSPH (eps = 0.5); default: off')
        group.add_argument('--steps', type=int, default=300, dest='steps')

    def consume_user_options(self):
        o = self.options
        self.dx = o.dx
        self.hdx = o.hdx
        self.h = o.hdx * o.dx
        self.c0 = o.c0

    def create_scheme(self):
        # placeholders; configured in configure_scheme from the options
        return WCSPHScheme(
            ['fluid'], ['boundary'], dim=2, rho0=RHO0, c0=88.0, h0=0.01414,
            hdx=1.414, gamma=GAMMA, gy=-G, alpha=0.01, beta=0.0,
            hg_correction=True, update_h=False, delta_sph=False,
            summation_density=False, tensile_correction=False,
        )

    def configure_scheme(self):
        o = self.options
        self.scheme.configure(h0=self.h, hdx=self.hdx, c0=self.c0,
                              alpha=o.av_alpha, beta=0.0)
        self.scheme.configure_solver(
            kernel=WendlandQuintic(dim=2), integrator_cls=PECIntegrator,
            adaptive_timestep=True, cfl=o.bench_cfl, n_damp=0, fixed_h=True,
            dt=0.2 * self.h / self.c0, tf=1e9, max_steps=o.steps,
            pfreq=10**9,
        )

    def create_equations(self):
        eqns = self.scheme.get_equations()
        if not self.options.xsph:
            for g in eqns:
                g.equations = [
                    PositionRate(dest=e.dest, sources=None)
                    if isinstance(e, XSPHCorrection) else e
                    for e in g.equations
                ]
        return eqns

    def create_particles(self):
        dx = self.dx
        m = RHO0 * dx * dx
        nx, ny = int(round(1.0 / dx)), int(round(2.0 / dx))
        xf, yf = np.meshgrid((np.arange(nx) + 0.5) * dx, (np.arange(ny) + 0.5) * dx)
        xf, yf = xf.ravel(), yf.ravel()
        # wall lattice: cell centres of [-4dx, 3+4dx] x [-4dx, 2.2] outside [0, 3] x [0, 2.2]
        L, H, nl = 3.0, 2.2, 4
        ix = np.arange(-nl, int(round(L / dx)) + nl)
        iy = np.arange(-nl, int(round(H / dx)))
        X, Y = np.meshgrid((ix + 0.5) * dx, (iy + 0.5) * dx)
        X, Y = X.ravel(), Y.ravel()
        inside = (X > 0) & (X < L) & (Y > 0)
        xw, yw = X[~inside], Y[~inside]
        fluid = get_particle_array(name='fluid', x=xf, y=yf, h=self.h, m=m, rho=RHO0)
        boundary = get_particle_array(name='boundary', x=xw, y=yw, h=self.h, m=m, rho=RHO0)
        self.scheme.setup_properties([fluid, boundary])
        self.n_fluid, self.n_wall = len(xf), len(xw)
        return [fluid, boundary]


def main():
    app = BenchDamBreak()
    t_setup = time.perf_counter()
    app.setup(sys.argv[1:])
    t_setup = time.perf_counter() - t_setup
    solver = app.solver
    marks = {}

    def pre(s):
        if 't0' not in marks:
            marks['t0'] = time.perf_counter()

    def post(s):
        marks['t1'] = time.perf_counter()
        marks['n'] = marks.get('n', 0) + 1

    solver.add_pre_step_callback(pre)
    solver.add_post_step_callback(post)
    solver.solve(show_progress=False)
    steps = marks['n']
    loop = marks['t1'] - marks['t0']
    n = app.n_fluid + app.n_wall
    from compyle.config import get_config
    from pysph.base.omp_threads import get_number_of_threads
    omp = '%s(threads=%d)' % (get_config().use_openmp, get_number_of_threads())
    fl = solver.particles[0]
    print('# setup_seconds=%.2f fluid=%d wall=%d t_end=%.5f dt_last=%.3e openmp=%s '
          'cfl=%s nnps=%s max|v|=%.3f rho_range=[%.2f, %.2f]' % (
              t_setup, app.n_fluid, app.n_wall, solver.t, solver.dt, omp, solver.cfl, type(app.nnps).__name__,
              float(np.sqrt(fl.u**2 + fl.v**2).max()), fl.rho.min(), fl.rho.max()))
    print('RESULT particles=%d steps=%d loop_seconds=%.4f particle_steps_per_second=%.4e'
          % (n, steps, loop, n * steps / loop))


if __name__ == '__main__':
    main()
