"""Collision geometry of a URDF as pinocchio reads it: the oracle of tests/it/urdf_standard.rs.

usage: pinocchio_geometry.py ROBOT.urdf '{"joint": value, ...}'
Prints a JSON list, one entry per geometry object: its link, kind (Cylinder, Sphere, Box, ...),
size and its world pose (4 x 4, row-major) at the given joint values (others at neutral).
"""

import json
import sys

import pinocchio as pin

urdf, values = sys.argv[1], json.loads(sys.argv[2])
model = pin.buildModelFromUrdf(urdf)
geom = pin.buildGeomFromUrdf(model, urdf, pin.GeometryType.COLLISION)
q = pin.neutral(model)
for name, v in values.items():
    if model.existJointName(name):
        q[model.joints[model.getJointId(name)].idx_q] = v
data = model.createData()
gdata = pin.GeometryData(geom)
pin.forwardKinematics(model, data, q)
pin.updateGeometryPlacements(model, data, geom, gdata)
out = []
for i, g in enumerate(geom.geometryObjects):
    s = g.geometry
    d = {"link": model.frames[g.parentFrame].name, "kind": type(s).__name__, "pose": gdata.oMg[i].homogeneous.tolist()}
    for attr, key in [("radius", "radius"), ("halfLength", "half_length"), ("halfSide", "half_side")]:
        if hasattr(s, attr):
            v = getattr(s, attr)
            d[key] = v if isinstance(v, float) else [float(x) for x in v]
    out.append(d)
print(json.dumps(out))
