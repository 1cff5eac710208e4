"""mpao from Python: labels, plans, views, scorers, searches and Rerun recordings of
"Predicting Motion Plans for Articulating Everyday Objects" (MPAO), computed by the same Rust
library as the ``mpao`` command line.

    import mpao
    ds = mpao.Dataset("assets/dataset")
    scene_name, mesh, obj_file = ds.objects("test")[0]
    scene, obj = mpao.Scene(mesh), mpao.Object(obj_file)
    labels = mpao.label(scene, obj)                  # pyarrow.Table, the Parquet file's columns
    best = mpao.search(scene, obj, scorer="prior:prior.json")

Decode settings are the command line's flags as keyword arguments (``decoder="paper"``,
``obstacles="depth"``, ``heights=[0.5, 1.0]``, ``goal_tol_m=0.02``, …: a flag ``--x-y`` is
``x_y=``; lists are comma-joined; ``True`` gives a bare flag), checked by the same code, so a
bad value raises :class:`MpaoError` with the command line's message. A :class:`Robot` passed
as ``robot=`` gives the robot flags (``urdf``, ``srdf``, ``package_path``, ``base_link``,
``collision_model``).

Long calls release the GIL, so threads may run several at once.
"""

from __future__ import annotations

import json as _json
import os as _os
import warnings as _warnings
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple, Union

import numpy as _np
import pyarrow as _pa
import pyarrow.parquet as _pq

from . import _mpao
from ._mpao import Dataset, MpaoError, Object, Scene

__all__ = [
    "Dataset",
    "MpaoError",
    "Object",
    "Robot",
    "Scene",
    "SearchResult",
    "StateChecker",
    "candidates",
    "check_trajectory",
    "generate",
    "label",
    "load",
    "plan",
    "record",
    "render",
    "score",
    "search",
    "__version__",
]

__version__ = _mpao.version()


def __dir__() -> List[str]:
    # The public API, not the modules and typing names this file imports.
    return sorted(__all__)

PathLike = Union[str, "_os.PathLike[str]"]
Scorer = Union[str, Sequence[float], _np.ndarray, Callable[..., Any]]


def _flag_args(options: Dict[str, Any]) -> List[str]:
    """Keyword arguments as the command line's flags (``max_tries=5`` -> ``--max-tries 5``)."""
    argv: List[str] = []
    for key, value in options.items():
        if value is None or value is False:
            continue
        flag = "--" + key.replace("_", "-")
        # `--flag=value`, so that a value starting with "-" is the flag's value, not another flag.
        if value is True:
            argv.append(flag)
        elif key == "package_path" and isinstance(value, (list, tuple)):
            argv += [f"{flag}={_os.fspath(v)}" for v in value]  # a repeatable flag
        elif isinstance(value, (list, tuple, _np.ndarray)):
            argv.append(f"{flag}=" + ",".join(repr(float(v)) if isinstance(v, float) else str(v) for v in value))
        elif isinstance(value, _os.PathLike):
            argv.append(f"{flag}={_os.fspath(value)}")
        else:
            argv.append(f"{flag}={value}")
    return argv


def _flags(robot: Optional["Robot"], options: Dict[str, Any]) -> List[str]:
    return (robot.flags if robot is not None else []) + _flag_args(options)


class Robot:
    """A robot: the embedded Franka Panda on its column (no arguments) or a URDF.

    ``Robot(urdf="panda.urdf", package_path=["/opt/ros"], srdf=None, base_link=None,
    collision_model=None)``; pass it to any call as ``robot=``.
    """

    def __init__(self, urdf: Optional[PathLike] = None, **options: Any) -> None:
        self.flags: List[str] = _flag_args(dict(urdf=urdf, **options))
        self._robot = _mpao.Robot(self.flags)

    @property
    def name(self) -> str:
        return self._robot.name

    @property
    def joint_names(self) -> List[str]:
        return self._robot.joint_names

    @property
    def dof(self) -> int:
        return len(self._robot.joint_names)

    @property
    def limits(self) -> Tuple[_np.ndarray, _np.ndarray]:
        """Lower and upper joint limits (rad or m)."""
        return _np.array(self._robot.lower), _np.array(self._robot.upper)

    @property
    def base_link(self) -> str:
        return self._robot.base_link

    @property
    def tip_link(self) -> str:
        return self._robot.tip_link

    def fk(self, q: Sequence[float]) -> _np.ndarray:
        """The tip's pose in the base frame at joints ``q`` (4 × 4)."""
        return _np.array(self._robot.fk([float(v) for v in q]))

    def __repr__(self) -> str:
        return f"mpao.Robot({self.name!r}, {self.dof} joints, {self.base_link} -> {self.tip_link})"


def load(scene: PathLike, obj: PathLike, up: str = "z") -> Tuple[Scene, Object]:
    """A scene mesh and an object file, loaded."""
    return Scene(scene, up), Object(obj)


def generate(out: PathLike, scenes: int = 4, seed: int = 0, variety: str = "classic") -> Dataset:
    """A procedural dataset written to ``out`` (as ``mpao generate``; the embedded dataset is
    ``scenes=9, seed=7``); ``variety`` is ``"classic"``, ``"varied"``, ``"shifted"`` or ``"wide"`` (as
    ``--variety``)."""
    return _mpao.generate(out, scenes, seed, variety)


def label(scene: Scene, obj: Object, robot: Optional[Robot] = None, threads: Optional[int] = None,
          **decode: Any) -> _pa.Table:
    """Labels of every candidate of Θ (7040 with the defaults), as the table ``mpao label``
    writes to Parquet: one row per candidate, the same columns and file metadata. ``grasps=K``
    labels Θ once per grasp of the handle (``--grasps``, docs/grasps.md), with a ``grasp`` column."""
    data = _mpao.label(scene, obj, _flags(robot, decode), threads)
    return _pq.read_table(_pa.BufferReader(data))


_PLAN_ARRAYS = ("base_pose", "waypoints", "waypoint_q", "theta0", "target_q", "target_s")


def _plan_arrays(p: Dict[str, Any]) -> Dict[str, Any]:
    """An ``mpao.plan`` document with its matrices and joint lists as numpy arrays; the
    interpolated states' fields stacked (``states["q"]`` is (n, dof), …)."""
    for k in _PLAN_ARRAYS:
        if p.get(k) is not None:
            p[k] = _np.array(p[k], dtype=float)
    steps = p.get("steps") or []
    states: Dict[str, _np.ndarray] = {}
    for key in (steps[0].keys() if steps else []):
        values = [s.get(key) for s in steps]
        if all(isinstance(v, (int, float, bool, list)) for v in values):
            try:
                states[key] = _np.array(values)
            except ValueError:
                pass
    p["states"] = states
    return p


def plan(scene: Scene, obj: Object, candidate: int, robot: Optional[Robot] = None, **decode: Any) -> Dict[str, Any]:
    """One candidate decoded in full (``mpao plan``): base pose, waypoints, joints at the
    waypoints and along the interpolation, deviations and contacts. The ``mpao.plan`` document
    as a dict, matrices and joints as numpy arrays, the steps also stacked in ``states``."""
    return _plan_arrays(_json.loads(_mpao.plan(scene, obj, int(candidate), _flags(robot, decode))))


def check_trajectory(scene: Scene, obj: Object, q: Sequence[Sequence[float]], base_pose: Any,
                     column_height: float, robot: Optional[Robot] = None, **decode: Any) -> Dict[str, Any]:
    """Checks a joint trajectory — a planner's, a network's — with the method's criteria, as
    ``mpao check-trajectory`` does: ``q`` the configurations (n × dof), ``base_pose`` the robot's
    base in the world (4 × 4), ``column_height`` one of the grid's heights. Returns the
    ``mpao.trajectory_check`` report (``success``, ``reason``, ``goal``, ``deviation``,
    ``collisions``, ``outside_limits``, ``steps``; the steps' fields stacked in ``states``)."""
    doc = {"format": "mpao.trajectory", "version": 1, "object": obj.id,
           "base_pose": _np.asarray(base_pose, dtype=float).tolist(), "column_height": float(column_height),
           "q": _np.asarray(q, dtype=float).tolist()}
    r = _json.loads(_mpao.check_trajectory(scene, obj, _json.dumps(doc), _flags(robot, decode)))
    return _plan_arrays(r)


class StateChecker:
    """The method's per-state checks of one object for the robot at column height index
    ``height`` standing at ``base_pose`` (4 × 4, world): what a planner outside mpao (OMPL,
    ``baselines/constrained_planner.py``) calls for each state it samples. Built once per
    object and placement; each call is one forward kinematics and one collision query."""

    def __init__(self, scene: Scene, obj: Object, height: int, base_pose: Any, robot: Optional[Robot] = None,
                 **decode: Any) -> None:
        base = _np.asarray(base_pose, dtype=float).tolist()
        self._c = _mpao.StateChecker(scene, obj, int(height), base, _flags(robot, decode))

    def tip(self, q: Sequence[float]) -> _np.ndarray:
        """The tip's pose in the world at joints ``q`` (4 × 4)."""
        return _np.array(self._c.tip([float(v) for v in q]))

    def path(self, s: float) -> _np.ndarray:
        """The grasp pose on the handle's path at opening fraction ``s`` in [0, 1] (4 × 4)."""
        return _np.array(self._c.path(float(s)))

    def tracking(self, q: Sequence[float]) -> Tuple[float, float, float]:
        """``(s, translation, rotation)``: the path point nearest the tip at ``q`` and the tip's
        deviation from it (m, rad), as the method measures a state."""
        return self._c.tracking([float(v) for v in q])

    def constraint(self, x: Sequence[float]) -> Tuple[_np.ndarray, _np.ndarray]:
        """At ``x = (q, s)``: ``F`` (6: tip position minus the path point's at opening ``s``,
        then the rotation vector from the path's orientation to the tip's) and its Jacobian
        (6 × (dof + 1)) — the constraint "the hand holds the handle" of a constrained planner."""
        f, j = self._c.constraint([float(v) for v in x])
        return _np.array(f), _np.array(j)

    def free(self, q: Sequence[float], s: Optional[float] = None) -> bool:
        """Within the joint limits and touching nothing — itself, the scene, the part at opening
        ``s`` (default: that of the path point nearest the tip)."""
        return self._c.free([float(v) for v in q], None if s is None else float(s))


def render(scene: Scene, obj: Object, view: int = 0, seed: int = 0, size: int = _mpao.DEFAULT_SIZE) -> Dict[str, Any]:
    """View ``view`` of the object in its scene, as ``mpao render`` draws it: ``rgb`` (H × W × 3
    uint8, the marker drawn), ``depth`` (H × W float32, metres along the camera's z, 0 = no
    surface), ``K`` (3 × 3 intrinsics), ``camera_to_world`` (4 × 4; camera x right, y down, z
    forward) and ``view`` (the view's ``mpao.views`` entry)."""
    rgb, depth, entry = _mpao.render(scene, obj, int(view), int(seed), int(size))
    e = _json.loads(entry)
    h, w = e["height"], e["width"]
    return {
        "rgb": _np.frombuffer(rgb, dtype=_np.uint8).reshape(h, w, 3),
        "depth": _np.frombuffer(depth, dtype="<f4").reshape(h, w),
        "K": _np.array([[e["fx"], 0.0, e["cx"]], [0.0, e["fy"], e["cy"]], [0.0, 0.0, 1.0]]),
        "camera_to_world": _np.array(e["camera_to_world"], dtype=float),
        "marker_px": None if e["marker_px"] is None else _np.array(e["marker_px"]),
        "view": e,
    }


def candidates(obj: Object, robot: Optional[Robot] = None, **decode: Any) -> Dict[str, _np.ndarray]:
    """The candidates of Θ in index order, as columns: ``index``, ``height`` (index),
    ``arm`` (configuration index), ``row``, ``col``, ``column_height`` (m), ``base_x``,
    ``base_y`` (m, world) and ``base_yaw`` (rad)."""
    rows = _mpao.candidates(obj, _flags(robot, decode))
    names = ("index", "height", "arm", "row", "col", "column_height", "base_x", "base_y", "base_yaw")
    cols = list(zip(*rows)) if rows else [()] * len(names)
    return {n: _np.array(c, dtype=int if i < 5 else float) for i, (n, c) in enumerate(zip(names, cols))}


def score(scene: Scene, obj: Object, scorer: str, labels: Optional[PathLike] = None,
          robot: Optional[Robot] = None, **decode: Any) -> _np.ndarray:
    """A scorer's scores of the candidates in index order (``mpao score``): ``random[:SEED]``,
    ``prior:FILE``, ``labels`` (with ``labels=`` the object's labels file), ``onnx[:MODEL]``,
    ``blend[:PRIOR[,W[,MODEL]]]`` (the learned scorer anchored to a prior)."""
    return _np.array(_mpao.score(scene, obj, scorer, _flags(robot, decode), None if labels is None else _os.fspath(labels)))


def _given_scores(scene: Scene, obj: Object, scorer: Any, robot: Optional[Robot], decode: Dict[str, Any]) -> List[float]:
    """Scores from an array, or from a callable given ``(scene, obj, candidates)``."""
    if callable(scorer):
        scorer = scorer(scene, obj, candidates(obj, robot=robot, **_grid_only(decode)))
    arr = _np.asarray(scorer, dtype=float)
    if arr.ndim != 1:
        raise MpaoError(f"a scorer's scores must be one number per candidate, got shape {arr.shape}")
    return arr.tolist()


def _grid_only(decode: Dict[str, Any]) -> Dict[str, Any]:
    budget = ("max_tries", "ik_attempts")
    return {k: v for k, v in decode.items() if k not in budget}


class SearchResult(dict):
    """What :func:`search` returns: a dict (``success``, ``found_at``, ``tries_to_success``,
    ``tries``, ``seconds``, ``scores``, ``plan``). Its old key ``found`` — the position of the
    plan in ``tries``, 0 when the first try succeeded, so not a flag — still reads as
    ``found_at`` with a :class:`DeprecationWarning`."""

    def _moved(self, key: Any) -> Any:
        if key == "found" and not super().__contains__("found"):
            _warnings.warn('search(...)["found"] is deprecated: it is the position of the plan in "tries", '
                           'now "found_at"; "success" says whether one was found', DeprecationWarning, stacklevel=3)
            return "found_at"
        return key

    def __getitem__(self, key: Any) -> Any:
        return super().__getitem__(self._moved(key))

    def get(self, key: Any, default: Any = None) -> Any:
        return super().get(self._moved(key), default)


def search(scene: Scene, obj: Object, scorer: Scorer, labels: Optional[PathLike] = None,
           robot: Optional[Robot] = None, **decode: Any) -> Dict[str, Any]:
    """Decodes candidates in the scorer's order until the first feasible plan (``mpao search``).

    ``scorer``: a name as on the command line (``random:3``, ``prior:FILE``, ``labels``,
    ``ik-init[:SEED]``, ``onnx``, ``blend``), an array of one score per candidate (highest tried first),
    or a callable ``f(scene, obj, candidates) -> scores`` (``candidates`` as
    :func:`candidates` returns them). ``max_tries=`` and ``ik_attempts=`` bound it; ``grasps=K``
    tries each candidate with K grasps of the handle (``--grasps``, docs/grasps.md).

    Returns a :class:`SearchResult`: ``success`` (whether a feasible plan was found),
    ``found_at`` (its position in ``tries``, or None), ``tries_to_success``, ``tries`` (index,
    height, arm, score, success, reason, progress of each), ``seconds``, ``scores`` and ``plan``
    (the plan found, else the try that got furthest, as :func:`plan` returns it).
    """
    flags = _flags(robot, decode)
    lab = None if labels is None else _os.fspath(labels)
    if isinstance(scorer, str):
        out = _mpao.search(scene, obj, flags, scorer=scorer, labels=lab)
    else:
        name = getattr(scorer, "__name__", "python") if callable(scorer) else "array"
        scores = _given_scores(scene, obj, scorer, robot, decode)
        out = _mpao.search(scene, obj, flags, scores=scores, name=f"python:{name}", labels=lab)
    r = SearchResult(_json.loads(out))
    if r.get("plan") is not None:
        r["plan"] = _plan_arrays(r["plan"])
    if r.get("scores") is not None:
        r["scores"] = _np.array(r["scores"], dtype=float)
    return r


def record(scene: Scene, obj: Object, out: PathLike, candidate: Optional[int] = None,
           tiles: Optional[Tuple[int, int]] = None, scorer: Optional[str] = None,
           view: Optional[PathLike] = None, view_index: int = 0, annotation: Optional[PathLike] = None,
           robot: Optional[Robot] = None, **decode: Any) -> Dict[str, Any]:
    """Writes the recording ``mpao inspect -o OUT`` writes (a Rerun ``.rrd``): scene, object,
    quality checks, heat maps of all candidates, the animated plan (``candidate``, else the
    best), a scorer's heat maps and search, another ``view`` and a 2D ``annotation``.
    Returns what it showed (candidate, reason, steps, feasible candidates, bytes written)."""
    t = None if tiles is None else f"{int(tiles[0])},{int(tiles[1])}"
    r = _mpao.record(scene, obj, _os.fspath(out), _flags(robot, decode), candidate=candidate, tiles=t,
                     scorer=scorer, view=None if view is None else _os.fspath(view), view_index=int(view_index),
                     annotation=None if annotation is None else _os.fspath(annotation))
    return _json.loads(r)
