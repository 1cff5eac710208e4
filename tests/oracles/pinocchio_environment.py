"""An environment's own kinematics as pinocchio reads its URDF: the oracle of tests/it/import_urdf.rs.

usage: pinocchio_environment.py ENV.urdf OBJECTS.json
OBJECTS.json: a list of {"joint", "handle_link", "sign", "point": [x, y, z]} (the point fixed to
the handle link, in world coordinates with every joint at zero). Prints a JSON list, per object
the joint's range in the direction `sign` (its limit, as pinocchio reads it) and, at the ten
openings q_k = sign * range * k / 9 (every other joint at zero), the point and the handle
link's rotation relative to its pose at zero.
"""

import json
import sys

import numpy as np
import pinocchio as pin

urdf, objects = sys.argv[1], json.load(open(sys.argv[2]))
model = pin.buildModelFromUrdf(urdf)
data = model.createData()


def placement(q, frame):
    """The frame's world placement (a copy: data.oMf is overwritten by the next call)."""
    pin.forwardKinematics(model, data, q)
    pin.updateFramePlacements(model, data)
    return pin.SE3(data.oMf[frame])


out = []
for o in objects:
    frame = model.getFrameId(o["handle_link"])
    joint = model.joints[model.getJointId(o["joint"])]
    limit = model.upperPositionLimit if o["sign"] > 0 else -model.lowerPositionLimit
    rng = float(limit[joint.idx_q])
    q = pin.neutral(model)
    zero = placement(q, frame)
    local = zero.actInv(np.array(o["point"]))
    states = []
    for k in range(10):
        q = pin.neutral(model)
        q[joint.idx_q] = o["sign"] * rng * k / 9.0
        m = placement(q, frame)
        states.append({"point": m.act(local).tolist(), "rotation": (m.rotation @ zero.rotation.T).tolist()})
    out.append({"range": rng, "states": states})
print(json.dumps(out))
