"""Time SPlisHSPlasH's WCSPH on the 2D dam break scene written by make_scene.py.

Warm-up: runSimulation() with stopAt = WARM steps' worth of time (this also does the deferred
initialisation: boundary volumes, first z-sort). Then STOP_AT is raised and timeStepNoGUI() is
called STEPS times; only that loop is timed. No export is enabled.
"""
import os
import sys
import time

import ctypes
import glob

import numpy as np
import pysplishsplash as sph

_gomp = glob.glob(os.path.join(os.path.dirname(sph.__file__), 'pysplishsplash.libs', 'libgomp*.so*'))
omp_threads = ctypes.CDLL(_gomp[0]).omp_get_max_threads() if _gomp else -1

here = os.path.dirname(os.path.abspath(__file__))
steps = int(sys.argv[1]) if len(sys.argv) > 1 else 300
warm = int(sys.argv[2]) if len(sys.argv) > 2 else 5
scene = os.path.join(here, 'dam_break_2d_wcsph.json')
out = os.path.join(here, 'out')

dt = 0.2 * 1.414 * 0.01 / 88.0
base = sph.Exec.SimulatorBase()
base.init(['splash_bench', '--no-gui', '--no-initial-pause', '--no-cache', '--output-dir', out,
           '--stopAt', repr((warm - 0.5) * dt), scene], 'bench')
t_setup = time.perf_counter()
base.initSimulation()
base.readParameters()      # 2.19: the Configuration's kernel/WCSPH values are not in effect after initSimulation() alone
base.runSimulation()            # deferred init + warm-up steps
t_setup = time.perf_counter() - t_setup

sim = sph.Simulation.getCurrent()
tm = sph.TimeManager.getCurrent()
fm = sim.getFluidModel(0)
bm = sim.getBoundaryModel(0)
nf = fm.numActiveParticles()
nb = bm.numberOfParticles()
t_warm = tm.getTime()

base.setValueFloat(sph.Exec.SimulatorBase.STOP_AT, 1.0e9)
t0 = time.perf_counter()
for _ in range(steps):
    base.timeStepNoGUI()
t1 = time.perf_counter()
loop = t1 - t0

ts = sim.getTimeStep()
vel = np.array([fm.getVelocity(i) for i in range(nf)])
rho = np.array([fm.getDensity(i) for i in range(nf)])
pos = np.array([fm.getPosition(i) for i in range(nf)])
nn = np.array([sim.numberOfNeighbors(0, 0, i) + sim.numberOfNeighbors(0, 1, i) for i in range(nf)])
vb = fm.getViscosityBase()
xs = fm.getXSPH()
def params(o):
    out = []
    for i in range(o.numParameters()):
        t = str(o.getType(i))
        v = o.getValueFloat(i) if 'FLOAT' in t and 'VEC' not in t else (o.getValueInt(i) if ('ENUM' in t or 'INT' in t) and 'VEC' not in t else (o.getValueBool(i) if 'BOOL' in t else '?'))
        out.append('%s=%s' % (o.getName(i), v))
    return ' '.join(out)
print('# omp_max_threads=%d' % omp_threads)
print('# mass=%.6g volume=%.6g (dx^2 = 1e-4)' % (fm.getMass(0), fm.getVolume(0)))
print('# viscosity: ' + params(vb))
print('# xsph: ' + (params(xs) if xs is not None else 'none'))
print('# setup_seconds=%.2f fluid=%d wall=%d warm_steps_time=%.3e t_end=%.5e dt=%.4e '
      'kernel=%d gradKernel=%d method=%d boundary=%d cfl=%d sim2D=%s radius=%g support=%g '
      'stiffness=%.5g exponent=%g visc_method=%d real=%s zsort=%s' % (
          t_setup, nf, nb, t_warm, tm.getTime(), tm.getTimeStepSize(),
          sim.getKernel(), sim.getGradKernel(), sim.getSimulationMethod(),
          sim.getValueInt(sph.Simulation.BOUNDARY_HANDLING_METHOD),
          sim.getValueInt(sph.Simulation.CFL_METHOD), sim.is2DSimulation(),
          sim.getParticleRadius(), sim.getSupportRadius(),
          ts.getValueFloat(sph.TimeStepWCSPH.STIFFNESS), ts.getValueFloat(sph.TimeStepWCSPH.EXPONENT),
          fm.getViscosityMethod(), vel.dtype, sim.zSortEnabled()))
print('# max|v|=%.3f rho=[%.2f, %.2f] x=[%.3f, %.3f] y=[%.3f, %.3f] mean_neighbours=%.1f (fluid+wall, excl. self)'
      % (np.sqrt((vel ** 2).sum(1)).max(), rho.min(), rho.max(), pos[:, 0].min(), pos[:, 0].max(),
         pos[:, 1].min(), pos[:, 1].max(), nn.mean()))
n = nf + nb
print('RESULT particles=%d steps=%d loop_seconds=%.4f particle_steps_per_second=%.4e'
      % (n, steps, loop, n * steps / loop))
sys.stdout.flush()
os._exit(0)   # skip the timing summary printed by the C++ destructor
