"""A stand-in for one ArtObjSim scene, made the way the MPAO release describes its files.

Writes into OUT:
- scene.glb: a y-up GLB in Habitat's frame (trimesh): a floor and three cabinets around the
  camera, each with a drawer front and a door front carrying bar handles;
- scenes_dict.npy / train_val_test_split.npy: numpy pickles as the release's (np.save of a dict);
- scale.json: a Scale task list, one task per image in which some front is seen whole: the true
  front faces and handles projected into that 1920 x 1920 image (vertices in a rotated order);
- truth.json: the fronts in Habitat's frame (corners, handle centre line, face normal);
- pickle.npy / pickle.json: a dict of mixed numpy and Python values and what it holds, to test
  the pickle reader value by value.

Cameras, independently of mpao: scipy's Rotation.from_euler("xyz", [180, yaw, pitch]) as the
release builds them, its quaternion (x, y, z, w) handed to Habitat, which reads w first; a
Habitat camera looks along -z with y up. Faces are projected with that camera (pinhole, 90 deg
horizontal field of view, principal point at the centre).
"""

import json
import sys

import numpy as np
import trimesh
from scipy.spatial.transform import Rotation

OUT = sys.argv[1]
SCENE = "abcScene01"
W = 1920
F = (W / 2) / np.tan(np.radians(90) / 2)
BASE = np.array([0.4, 1.05, -0.3])
BANDS = [("top", 1.0, -30.0), ("cent", 0.0, 0.0), ("bot", 0.0, 30.0)]


def sensor(yaw, pitch):
    """Habitat's sensor rotation: the release's quaternion read w first."""
    x, y, z, w = Rotation.from_euler("xyz", [180, yaw, pitch], degrees=True).as_quat()
    # Habitat takes (w, x, y, z) = the four numbers in the order given: (x, y, z, w).
    return Rotation.from_quat([y, z, w, x]).as_matrix()


def cameras():
    for band, dy, pitch in BANDS:
        for k in range(6):
            r = sensor(k * 60.0, pitch)
            yield f"{SCENE}_{band}_{k}.png", BASE + [0, dy, 0], r


def project(eye, r, p):
    c = r.T @ (np.asarray(p) - eye)  # Habitat camera frame: x right, y up, looking along -z
    if c[2] >= -1e-6:
        return None
    return [W / 2 + F * c[0] / -c[2], W / 2 - F * c[1] / -c[2]]


def box(centre, right, up, normal, size):
    """A box with axes right, up, normal (unit) and extents size."""
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = right, up, normal, centre
    return trimesh.creation.box(extents=size, transform=m)


meshes = [box([0.0, -0.01, 0.0], [1, 0, 0], [0, 0, -1], [0, 1, 0], [12, 12, 0.02])]  # floor
fronts = []
# Cabinets straight ahead of cent_0 (yaw 0), of cent_2 (yaw 120) and between cent_3 and cent_4.
for n, yaw in enumerate([0.0, 120.0, 210.0]):
    fwd = sensor(yaw, 0.0) @ [0, 0, -1.0]
    fwd = fwd / np.linalg.norm([fwd[0], fwd[2]])
    normal = -np.array([fwd[0], 0.0, fwd[2]])  # faces the camera
    right = np.cross([0, 1.0, 0], normal)
    right /= np.linalg.norm(right)
    up = np.array([0, 1.0, 0])
    dist = 1.6 + 0.1 * n
    foot = BASE * [1, 0, 1] - normal * dist  # under the front face's centre, on the floor
    body_depth, height, width = 0.5, 0.74, 0.44
    back = foot - normal * body_depth / 2
    # A carcass below the door's top, and around the drawer's opening a top and two sides (the
    # drawer's box slides out of that opening).
    meshes.append(box(back + up * 0.265, right, up, normal, [width, 0.53, body_depth]))
    meshes.append(box(back + up * (height - 0.01), right, up, normal, [width, 0.02, body_depth]))
    for side in (-1, 1):
        meshes.append(box(back + up * 0.625 + right * side * (width / 2 - 0.005), right, up, normal, [0.01, 0.19, body_depth]))
    # (name, bottom, top, handle: (along right or up, length))
    for name, lo, hi, bar in [("drawer", 0.54, 0.72, ("right", 0.30)), ("door", 0.04, 0.52, ("up", 0.22))]:
        t = 0.02
        c = foot + up * (lo + hi) / 2 + normal * t / 2
        meshes.append(box(c, right, up, normal, [width - 0.04, hi - lo, t]))
        face_c = c + normal * t / 2
        hw, hh = (width - 0.04) / 2, (hi - lo) / 2
        corners = [face_c - right * hw - up * hh, face_c + right * hw - up * hh,
                   face_c + right * hw + up * hh, face_c - right * hw + up * hh]
        axis = right if bar[0] == "right" else up
        at = face_c + (up * (hh - 0.05) if name == "drawer" else right * (hw - 0.06))
        standoff, thick = 0.035, 0.012
        hc = at + normal * standoff
        meshes.append(box(hc, right, up, normal, [*(([bar[1], thick] if bar[0] == "right" else [thick, bar[1]])), thick]))
        # The clicked line runs along the bar's front.
        front = hc + normal * thick / 2
        ends = [front - axis * bar[1] / 2, front + axis * bar[1] / 2]
        fronts.append({"name": f"cab{n}_{name}", "corners": [p.tolist() for p in corners],
                       "handle_centre": hc.tolist(), "handle_axis": axis.tolist(), "handle_length": bar[1],
                       "normal": normal.tolist(), "ends": [e.tolist() for e in ends]})

scene = trimesh.util.concatenate(meshes)
scene.export(f"{OUT}/scene.glb")

tasks = []
for image, eye, r in cameras():
    anns = []
    for i, f in enumerate(fronts):
        pts = [project(eye, r, p) for p in f["corners"] + f["ends"]]
        if any(p is None or not (20 < p[0] < W - 20 and 20 < p[1] < W - 20) for p in pts):
            continue
        # Seen from in front only.
        if np.dot(np.asarray(f["normal"]), eye - np.asarray(f["corners"][0])) <= 0:
            continue
        k = len(tasks) + i
        quad = pts[:4][k % 4:] + pts[:4][:k % 4]  # clicks in any order
        anns.append({"label": "compartment faces", "type": "polygon", "uuid": f"{f['name']}-face",
                     "vertices": [{"x": p[0], "y": p[1]} for p in quad], "attributes": {}})
        anns.append({"label": "Handle", "type": "line", "uuid": f"{f['name']}-handle",
                     "vertices": [{"x": p[0], "y": p[1]} for p in pts[4:][::(-1) ** k]], "attributes": {}})
    if anns:
        tasks.append({"task_id": f"t{len(tasks)}", "status": "completed", "metadata": {"filename": image},
                      "params": {}, "response": {"annotations": anns}})
json.dump(tasks, open(f"{OUT}/scale.json", "w"))
json.dump({"scene": SCENE, "fronts": fronts, "images": [t["metadata"]["filename"] for t in tasks]},
          open(f"{OUT}/truth.json", "w"))

np.save(f"{OUT}/scenes_dict.npy", {SCENE: {"base_position": BASE, "vertical_angles": [-30, 0, 30],
                                           "num_rotations": 6}}, allow_pickle=True)
np.save(f"{OUT}/train_val_test_split.npy", {"train": np.array(["otherA", "otherB"]), "val": ["otherC"],
                                            "test": np.array([SCENE])}, allow_pickle=True)

# The pickle reader, value by value: arrays of several dtypes (a dtype's first use is inline,
# later ones refer back), numpy scalars, Python numbers, lists, tuples, string arrays.
mixed = {
    "s1": {"base_position": np.array([1.25, -0.5, 3.0e-3]), "vertical_angles": np.array([-30.0, 0.0, 30.0]),
           "num_rotations": np.int64(6)},
    "s2": {"base_position": np.array([0.1, 0.2, 0.3], dtype=np.float32), "vertical_angles": (-30, 0, 30),
           "num_rotations": 6},
    "s3": {"base_position": [2.0, 1.5, -7.25], "vertical_angles": [np.float64(-30.0), 0.0, 30.0],
           "num_rotations": np.int32(4)},
    # float32 and int64 again: now the stream refers back to the dtypes met above.
    "s4": {"base_position": np.array([-0.7, 1.1, 2.3], dtype=np.float32), "vertical_angles": np.array([1.5, 2.5]),
           "num_rotations": np.int64(3)},
}
np.save(f"{OUT}/pickle.npy", mixed, allow_pickle=True)
json.dump({k: {"base_position": [float(x) for x in np.asarray(v["base_position"]).tolist()],
               "vertical_angles": [float(x) for x in v["vertical_angles"]],
               "num_rotations": int(v["num_rotations"])} for k, v in mixed.items()},
          open(f"{OUT}/pickle.json", "w"))
