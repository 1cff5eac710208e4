"""Digest of label files, for tests/it/label_identity.rs: per object its candidate count, successes
and an FNV-1a 64 hash of every candidate's outcome in canonical form (keys sorted, integers as
written, floats as the hex of their IEEE bits). A first IK solve that failed (ik_failed at
waypoint 0) counts by its reason only: since the reach bound, solves that cannot converge are
skipped and report the bound instead of the solver's residual.

Usage: python3 label_digest.py LABELS_DIR > digest.txt   (LABELS_DIR from `mpao label --format json`)
"""
import glob
import json
import struct
import sys


def canon(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return struct.pack(">d", v).hex()
    if isinstance(v, str):
        return v
    if isinstance(v, dict):
        return "{" + ",".join(k + ":" + canon(v[k]) for k in sorted(v)) + "}"
    if isinstance(v, list):
        return "[" + ",".join(canon(x) for x in v) + "]"
    if v is None:
        return "null"
    raise TypeError(v)


def outcome(c):
    f = c.get("failure")
    if f and f["reason"] == "ik_failed" and f["waypoint"] == 0:
        return "ik0"
    keys = ["success", "failure", "max_translation", "max_rotation", "joint_path_length", "states", "progress"]
    return canon({k: c[k] for k in keys if k in c})


def fnv(lines):
    h = 0xCBF29CE484222325
    for line in lines:
        for b in line.encode() + b"\n":
            h = ((h ^ b) * 0x100000001B3) & 0xFFFFFFFFFFFFFFFF
    return h


rows = []
for path in sorted(glob.glob(sys.argv[1] + "/**/*.labels.json", recursive=True)):
    d = json.load(open(path))
    cands = d["candidates"]
    rows.append((d["object"], len(cands), sum(1 for c in cands if c["success"]), fnv(outcome(c) for c in cands)))
for obj, n, ok, h in sorted(rows):
    print(f"{obj} {n} {ok} {h:016x}")
