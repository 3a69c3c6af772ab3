"""Write the SPlisHSPlasH 2D WCSPH dam-break scene (JSON) and its wall samples (.geo).

Fluid: FluidBlocks mode 0 sample at spacing 2r starting at min + 2r; with r = dx/2 and the box
x in [-dx/2, 1 + dx/2], y in [-dx/2, 2 + dx/2] this gives 100 x 200 particles at (i + 1/2) dx, the same
positions as plunge's. Walls: Akinci2012 boundary particles read from walls.geo, the same 2 992
lattice points as plunge's edge + 3 dummy layers (0.5, 1.5, 2.5, 3.5 dx behind x = 0, y = 0, x = 3).
"""
import json
import os
import sys

import numpy as np

here = os.path.dirname(os.path.abspath(__file__))
dx = 0.01
r = dx / 2
c0, rho0, gamma = 88.0, 1000.0, 7.0
nu = 1.5e-3
dt = float(sys.argv[1]) if len(sys.argv) > 1 else 0.2 * 1.414 * dx / c0   # 3.21e-5 s

L, H, nl = 3.0, 2.2, 4
ix = np.arange(-nl, int(round(L / dx)) + nl)
iy = np.arange(-nl, int(round(H / dx)))
X, Y = np.meshgrid((ix + 0.5) * dx, (iy + 0.5) * dx)
X, Y = X.ravel(), Y.ravel()
inside = (X > 0) & (X < L) & (Y > 0)
xw, yw = X[~inside], Y[~inside]
with open(os.path.join(here, 'walls.geo'), 'w') as f:
    f.write('PGEOMETRY V5\n')
    f.write('NPoints %d NPrims 1\n' % len(xw))
    f.write('NPointGroups 0 NPrimGroups 0\n')
    f.write('NPointAttrib 1 NVertexAttrib 0 NPrimAttrib 1 NAttrib 0\n')
    f.write('PointAttrib\nid 1 int 0\n')
    for i, (x, y) in enumerate(zip(xw, yw)):
        f.write('%.9g %.9g 0 1 (%d)\n' % (x, y, i))
    f.write('PrimitiveAttrib\ngenerator 1 index 1 papi\nPart %d %s [0]\n'
            % (len(xw), ' '.join(str(i) for i in range(len(xw)))))
    f.write('beginExtra\nendExtra\n')

scene = {
    "Configuration": {
        "pause": False,
        "sim2D": True,
        "particleRadius": r,
        "simulationMethod": 0,            # WCSPH
        "kernel": 1,                      # Wendland quintic C2 2D
        "gradKernel": 1,
        "boundaryHandlingMethod": 0,      # Akinci et al. 2012 (boundary particles)
        "gravitation": [0, -9.81, 0],
        "cflMethod": 0,                   # no CFL adaptation: fixed time step
        "timeStepSize": dt,
        "WCSPH": {
            "stiffness": rho0 * c0 * c0 / gamma,   # Tait B = rho0 c0^2 / gamma
            "exponent": gamma,
        },
        "enableZSort": True,
        "enablePartioExport": False,
        "enableVTKExport": False,
        "enableRigidBodyExport": False,
        "enableRigidBodyVTKExport": False,
        "enableStateExport": False,
        "numberOfStepsPerRenderUpdate": 1,
    },
    "Materials": [{
        "id": "Fluid",
        "density0": rho0,
        "viscosityMethod": 1,             # "Standard" (laminar, Morris-type)
        "Standard viscosity": {"viscosity": nu, "viscosityBoundary": nu},
        "vorticityMethod": 0,
        "surfaceTensionMethod": 0,
        "dragMethod": 0,
        "elasticityMethod": 0,
    }],
    "RigidBodies": [{
        "geometryFile": os.path.relpath(os.path.join(here, 'UnitBox.obj'), here),
        "particleFile": "walls.geo",
        "translation": [0, 0, 0],
        "rotationAxis": [1, 0, 0],
        "rotationAngle": 0,
        "scale": [1, 1, 1],
        "isDynamic": False,
        "isWall": False,
    }],
    "FluidBlocks": [{
        "denseMode": 0,
        "start": [-dx / 2, -dx / 2, -1],
        "end": [1 + dx / 2, 2 + dx / 2, 1],
        "translation": [0, 0, 0],
        "scale": [1, 1, 1],
    }],
}
with open(os.path.join(here, 'dam_break_2d_wcsph.json'), 'w') as f:
    json.dump(scene, f, indent=1)
print('walls', len(xw), 'dt', dt)
