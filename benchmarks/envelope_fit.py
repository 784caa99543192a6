"""Capsule envelope of the real AUBO-i5, fitted to AUBO's own collision meshes.

One command regenerates everything::

    python benchmarks/envelope_fit.py --mesh-repo /work/.mirror/AuboRobot+aubo_robot/repo

With ``--mesh-repo`` (a git directory of https://github.com/AuboRobot/aubo_robot) the
convex hulls are re-extracted from the binary STL collision meshes at :data:`COMMIT`
(read with ``git show``, no work tree needed), placed in this project's modified-DH frames
and written to ``aubo_env/assets/aubo_i5_hulls.json``; without it the committed hulls file
is read.  Either way the capsules are refitted and written to
``aubo_env/assets/aubo_i5_envelope.json``, and the table to
``benchmarks/results/envelope_fit.md``.

Frames.  AUBO's URDF chains its links with its own joint origins; the joint-angle map
between the URDF and Table 1 (``q_urdf = s q + c`` per joint) is found by search
(:func:`find_joint_mapping`) and the constant transform from each URDF link frame to DH
frame k follows.  The two models differ in one length: the URDF puts the shoulder joint
0.122 m above the base frame, Table 1 0.0985 m.  The planner keeps Table 1; each moving
link is placed by its own joint, and the base mesh keeps its place relative to the
shoulder axis (it is lowered by 0.0235 m in frame 0).

Fit.  Per link, the capsule of least volume holding every hull vertex (so the whole hull:
a capsule is convex): for a trial axis line the radius and the segment follow in closed
form (:func:`_line_capsule`), and Nelder-Mead searches the line.  Two capsules, the hull
cut by a plane and each part fitted alone, replace one where :func:`choose_capsules`
says so.  Lengths are metres throughout unless a name says ``_mm``.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import subprocess
from pathlib import Path

import numpy as np
from common import RESULTS, markdown_table
from scipy.optimize import linprog, minimize
from scipy.spatial import ConvexHull

from aubo_env.files import atomic_write_text
from aubo_env.robot import DH_D, JOINT_OFFSETS, frame_transforms

ROOT = Path(__file__).resolve().parents[1]
HULLS_PATH = ROOT / "aubo_env" / "assets" / "aubo_i5_hulls.json"
ENVELOPE_PATH = ROOT / "aubo_env" / "assets" / "aubo_i5_envelope.json"
TABLE_PATH = RESULTS / "envelope_fit.md"

REPOSITORY = "https://github.com/AuboRobot/aubo_robot"
COMMIT = "6709931195cab90d388b34f10c00611982db3dcf"
MESH_DIR = "aubo_description/meshes/aubo_i5/collision"
URDF_PATH = "aubo_description/urdf/aubo_i5.urdf"

#: Link k of the arm (rigid in DH frame k): our name and the URDF link (and mesh) name.
LINKS = (("base", "base_link"), ("shoulder", "shoulder_Link"), ("upper arm", "upperArm_Link"),
         ("forearm", "foreArm_Link"), ("wrist 1", "wrist1_Link"), ("wrist 2", "wrist2_Link"),
         ("wrist 3 / flange", "wrist3_Link"))

#: AUBO's URDF joint chain (aubo_description/urdf/aubo_i5.urdf at COMMIT), shoulder_joint
#: to wrist3_joint: origin xyz (m) and rpy (rad) as printed there; every axis is (0, 0, 1).
URDF_JOINTS = (
    ((0.0, 0.0, 0.122), (0.0, 0.0, 3.1416)),
    ((0.0, 0.1215, 0.0), (-1.5708, -1.5708, 0.0)),
    ((0.408, 0.0, 0.0), (-3.1416, -5.1632e-18, -5.459e-16)),
    ((0.376, 0.0, 0.0), (3.1416, -1.8323e-15, 1.5708)),
    ((0.0, 0.1025, 0.0), (-1.5708, -1.8709e-15, -1.6653e-16)),
    ((0.0, -0.094, 0.0), (1.5708, 0.0, 1.7907e-15)),
)
#: The base mesh is lowered by this much in frame 0 so that it keeps its place relative to
#: the shoulder axis: Table 1's d1 minus the URDF's shoulder height (m).
BASE_SHIFT_Z = float(DH_D[0]) - URDF_JOINTS[0][0][2]

UNIFORM_RADIUS = 0.05  #: today's model: 5 cm capsules along the frame-origin polyline (m)
SAFETY = 1e-6  #: added to every radius after rounding (m)
DECIMALS = 6  #: hull vertices and capsule ends are stored rounded to 1e-6 m
#: Two capsules replace one when they cut the volume by more than this fraction ...
TWO_VOLUME_CUT = 0.25
#: ... or when one capsule over-covers the hull by more than this (m) and two cut that
#: largest gap by at least TWO_GAP_GAIN (m).
TWO_GAP_LIMIT, TWO_GAP_GAIN = 0.025, 0.010
#: A capsule is held coaxial with its frame's z axis (links 0 and 6) if that adds at most
#: this much radius (m) to the free fit: then joint 1 turns nothing of the base's and joint 6
#: nothing of the flange's envelope.
COAXIAL_RADIUS_COST = 0.005
COAXIAL_LINKS = (0, 6)
GAP_SPACING = 0.003  #: capsule-surface sample spacing for the largest gap (m)
#: Poses for the self-overlap table (deg): upright, the paper's start and goal, and two more.
POSES_DEG = {"q = 0": (0, 0, 0, 0, 0, 0), "paper start": (45, -90, -15, 50, 60, 15),
             "paper goal": (90, -90, 0, 60, 70, 20), "elbow 90": (0, -30, 90, 30, 90, 0),
             "reach low": (0, -60, -60, 90, 90, 0)}


# --------------------------------------------------------------------------- meshes, URDF


def git_blob(repo: Path, path: str, commit: str = COMMIT) -> bytes:
    """The bytes of ``path`` at ``commit`` in the git directory ``repo`` (a bare mirror works)."""
    return subprocess.run(["git", "-C", str(repo), "show", f"{commit}:{path}"], capture_output=True,
                          check=True).stdout


def read_binary_stl(data: bytes) -> tuple[np.ndarray, int]:
    """Distinct vertices (n, 3) (file units, metres here) and triangle count of a binary STL."""
    count = int(np.frombuffer(data[80:84], "<u4")[0])
    if len(data) != 84 + 50 * count:
        raise ValueError(f"not a binary STL: {len(data)} bytes for {count} triangles")
    record = np.dtype([("normal", "<f4", 3), ("v", "<f4", (3, 3)), ("attr", "<u2")])
    triangles = np.frombuffer(data[84:], dtype=record)["v"].astype(float)
    return np.unique(triangles.reshape(-1, 3), axis=0), count


def _rot(axis: int, angle: float) -> np.ndarray:
    """Rotation matrix (3, 3) by ``angle`` (rad) about coordinate axis 0, 1 or 2."""
    c, s = math.cos(angle), math.sin(angle)
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    r = np.eye(3)
    r[i, i], r[i, j], r[j, i], r[j, j] = c, -s, s, c
    return r


def _homogeneous(rotation: np.ndarray | None = None, translation=(0.0, 0.0, 0.0)) -> np.ndarray:
    """4x4 transform from a rotation (3, 3; identity if None) and a translation (m)."""
    t = np.eye(4)
    if rotation is not None:
        t[:3, :3] = rotation
    t[:3, 3] = translation
    return t


def snap_angle(angle: float) -> float:
    """``angle`` (rad) replaced by the nearest multiple of pi/2 when within 1e-3 rad of it:
    the URDF prints pi as 3.1416 and pi/2 as 1.5708 (7.3e-6 and 3.7e-6 rad off)."""
    k = round(angle / (0.5 * math.pi))
    return k * 0.5 * math.pi if abs(angle - k * 0.5 * math.pi) < 1e-3 else angle


def urdf_link_poses(q_urdf: np.ndarray, exact: bool = True) -> np.ndarray:
    """Poses (7, 4, 4) of the URDF links base_link .. wrist3_Link in the URDF's world for
    URDF joint angles ``q_urdf`` (6,) (rad): joint origin xyz, rpy = RotZ(y) RotY(p) RotX(r),
    then RotZ(q).  ``exact`` snaps the rounded right angles (:func:`snap_angle`)."""
    poses = [np.eye(4)]
    for (xyz, rpy), q in zip(URDF_JOINTS, q_urdf, strict=True):
        r, p, y = (snap_angle(a) if exact else a for a in rpy)
        origin = _homogeneous(_rot(2, y) @ _rot(1, p) @ _rot(0, r), xyz)
        poses.append(poses[-1] @ origin @ _homogeneous(_rot(2, q)))
    return np.array(poses)


def urdf_in_dh_world(q_urdf: np.ndarray, exact: bool = True) -> np.ndarray:
    """URDF link poses (7, 4, 4) in our world: the URDF's world lowered by
    :data:`BASE_SHIFT_Z`, so that both models' shoulder joints coincide."""
    return _homogeneous(None, (0.0, 0.0, BASE_SHIFT_Z)) @ urdf_link_poses(q_urdf, exact)


def _link_transforms(signs, offsets, poses: np.ndarray) -> np.ndarray:
    """inv(DH frame k) @ URDF link k for each of ``poses`` (P, 6) rad and the joint map so far
    (the first len(signs) joints; the others at zero): shape (P, len(signs) + 1, 4, 4)."""
    n = len(signs)
    out = []
    for q in poses:
        q_urdf = np.zeros(6)
        q_urdf[:n] = np.asarray(signs) * q[:n] + np.asarray(offsets)
        dh, urdf = frame_transforms(q)[: n + 1], urdf_in_dh_world(q_urdf)[: n + 1]
        out.append(np.linalg.inv(dh) @ urdf)
    return np.array(out)


def find_joint_mapping(seed: int = 0, poses: int = 60) -> dict:
    """The joint-angle map ``q_urdf = sign * q + offset`` and the constant transforms
    (7, 4, 4) from each URDF link frame to DH frame k.

    Joint by joint, a (sign, offset) candidate (offset a multiple of 90 deg) must keep link
    k's transform constant over random poses, and keep link k+1's constant for some sign of
    the next joint: then both models' joint axes agree.  Of the candidates that do, the one
    whose next URDF link origin lies nearest DH frame k+1's (along the axis) is taken, offset
    0 first; the others are reported (``ties``: offset in deg and that distance in m).
    """
    rng = np.random.default_rng(seed)
    q = rng.uniform(-np.pi, np.pi, (poses, 6))
    candidates = [(s, c) for c in np.deg2rad([0.0, 90.0, 180.0, 270.0]) for s in (1, -1)]
    signs, offsets, ties = [], [], {}

    def constant(ss, cc, link):
        """Link ``link``'s transform if constant over the poses, else None."""
        x = _link_transforms(ss, cc, q)[:, link]
        return x[0] if np.abs(x - x[0]).max() <= 1e-9 else None

    for j in range(6):
        good = []
        for s, c in candidates:
            if constant(signs + [s], offsets + [c], j + 1) is None:
                continue
            shift = 0.0
            if j < 5:
                nexts = [constant(signs + [s, s2], offsets + [c, 0.0], j + 2) for s2 in (1, -1)]
                nexts = [x for x in nexts if x is not None]
                if not nexts:
                    continue
                shift = min(float(np.linalg.norm(x[:3, 3])) for x in nexts)
            good.append((shift, s, c))
        if not good:
            raise RuntimeError(f"no joint map found for joint {j + 1}")
        good.sort(key=lambda g: g[0])  # stable: offset 0 first among equals
        signs.append(good[0][1])
        offsets.append(good[0][2])
        ties[j + 1] = [[s, round(math.degrees(c)), round(shift, 6)] for shift, s, c in good]
    transforms = _link_transforms(signs, offsets, q)
    residual = float(np.abs(transforms - transforms[0]).max())
    return {"signs": signs, "offsets": offsets, "ties": ties, "transforms": np.round(transforms[0], 12),
            "residual": residual}


def mapping_discrepancy(mapping: dict, seed: int = 1, poses: int = 500) -> dict:
    """Largest disagreement (m) between the two models' joint axes at random poses: the
    direction (sin of the angle) and the distance of our frame origin from the URDF's
    axis line, with the URDF's right angles snapped and as printed; and the origins'
    distance along the axes (the transforms absorb it)."""
    rng = np.random.default_rng(seed)
    out = {"axis_direction": 0.0, "axis_offset": 0.0, "axis_direction_printed": 0.0,
           "axis_offset_printed": 0.0, "origin_along_axis": 0.0}
    signs, offsets = np.asarray(mapping["signs"]), np.asarray(mapping["offsets"])
    for q in rng.uniform(-np.pi, np.pi, (poses, 6)):
        dh = frame_transforms(q)
        for exact, tag in ((True, ""), (False, "_printed")):
            urdf = urdf_in_dh_world(signs * q + offsets, exact)
            for k in range(1, 7):
                z_dh, z_u = dh[k, :3, 2], urdf[k, :3, 2]
                d = dh[k, :3, 3] - urdf[k, :3, 3]
                off = d - (d @ z_u) * z_u
                out["axis_direction" + tag] = max(out["axis_direction" + tag],
                                                  float(np.linalg.norm(np.cross(z_dh, z_u))))
                out["axis_offset" + tag] = max(out["axis_offset" + tag], float(np.linalg.norm(off)))
                if exact:
                    out["origin_along_axis"] = max(out["origin_along_axis"], abs(float(d @ z_u)))
    return out


def rounded_hull(points: np.ndarray) -> np.ndarray:
    """The convex hull vertices of ``points`` (n, 3; m) rounded to 1e-6 m, less any that the
    rounding leaves inside the hull of the others: each stored point is a hull vertex, and
    every original point lies within 0.87e-6 m of the stored hull."""
    vertices = points[ConvexHull(points).vertices]
    while True:
        vertices = np.round(vertices, DECIMALS) + 0.0  # + 0.0: no -0.0
        keep = ConvexHull(vertices).vertices
        if len(keep) == len(vertices):
            return vertices[np.lexsort(vertices.T[::-1])]
        vertices = vertices[keep]


def extract_hulls(repo: Path) -> dict:
    """The hulls file's content: per link the convex hull vertices of its collision mesh in
    DH frame k (m, rounded to 1e-6), with the mesh statistics and the source block."""
    mapping = find_joint_mapping()
    discrepancy = mapping_discrepancy(mapping)
    if discrepancy["axis_direction"] > 1e-9 or discrepancy["axis_offset"] > 1e-9:
        raise RuntimeError(f"the joint map does not hold: {discrepancy}")
    package = git_blob(repo, "aubo_description/package.xml").decode()
    version = re.search(r"<version>([^<]+)</version>", package).group(1)
    links = []
    for k, (name, urdf_name) in enumerate(LINKS):
        path = f"{MESH_DIR}/{urdf_name}.STL"
        vertices, triangles = read_binary_stl(git_blob(repo, path))
        x = mapping["transforms"][k]
        placed = vertices @ x[:3, :3].T + x[:3, 3]
        hull_vertices = rounded_hull(placed)
        links.append({"index": k, "name": name, "urdf_link": urdf_name, "mesh": path,
                      "mesh_triangles": triangles, "mesh_vertices": len(vertices),
                      "hull_volume_m3": round(float(ConvexHull(hull_vertices).volume), 9),
                      "urdf_link_to_dh_frame": x.tolist(), "vertices": hull_vertices.tolist()})
    mapping_text = (
        "Vertices are in this project's modified-DH frame k (aubo_env.robot.frame_transforms), link k "
        "rigid in frame k.  Joint map q_urdf = q (signs {signs}, offsets {offsets} deg), found by "
        "comparing the URDF's joint chain with frame_transforms at random poses; with it {same}.  The URDF "
        "puts the "
        "shoulder joint 0.122 m above base_link, Table 1 0.0985 m (d1): kinematics stay Table 1, every "
        "moving link is placed by its own joint, and the base mesh keeps its place relative to the "
        "shoulder axis, i.e. it is lowered by 0.0235 m in frame 0.  The URDF's rounded right angles "
        "(3.1416, 1.5708) are read as pi and pi/2."
    ).format(signs=mapping["signs"], offsets=[round(math.degrees(c)) for c in mapping["offsets"]],
             same="URDF link k's frame is DH frame k for k = 1..6 (urdf_link_to_dh_frame is the identity)"
             if np.allclose(mapping["transforms"][1:], np.eye(4), atol=1e-12)
             else "each link's urdf_link_to_dh_frame places its mesh")
    source = {
        "repository": REPOSITORY, "commit": COMMIT, "commit_date": "2022-08-25",
        "package": "aubo_description", "version": version, "urdf": URDF_PATH,
        "meshes": [link["mesh"] for link in links],
        "left_out": f"{MESH_DIR}/pedestal.STL: a mounting pedestal, not part of the arm",
        "license": "BSD (package.xml <license>BSD</license>; the repository's LICENSE file is the "
                   "3-clause BSD text and names no copyright holder; the meshes are AUBO Robotics' "
                   "(repository owner AuboRobot))",
        "frames": mapping_text,
        "derived": "convex hull vertices only (scipy.spatial.ConvexHull of the distinct STL vertices), "
                   "rounded to 1e-6 m (points the rounding left inside the hull dropped); regenerate with "
                   "benchmarks/envelope_fit.py --mesh-repo",
    }
    return {"units": "m", "source": source, "joint_map": {"signs": mapping["signs"],
            "offsets_deg": [round(math.degrees(c)) for c in mapping["offsets"]]},
            "mapping_check": {"ties_deg": mapping["ties"], "residual": mapping["residual"],
                              **{k: float(f"{v:.3g}") for k, v in discrepancy.items()}},
            "links": links}


# --------------------------------------------------------------------------- capsule geometry


def point_segment_distance(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distances (n,) of ``points`` (n, 3) to the segment a-b (m)."""
    ab = b - a
    length2 = float(ab @ ab)
    t = np.zeros(len(points)) if length2 == 0.0 else np.clip((points - a) @ ab / length2, 0.0, 1.0)
    return np.linalg.norm(points - a - t[:, None] * ab, axis=1)


def segment_segment_distance(p1: np.ndarray, q1: np.ndarray, p2: np.ndarray, q2: np.ndarray) -> float:
    """Distance between segments p1-q1 and p2-q2 (m), degenerate ones included (Ericson 5.1.9)."""
    d1, d2, r = q1 - p1, q2 - p2, p1 - p2
    a, e, f = d1 @ d1, d2 @ d2, d2 @ r
    if a <= 1e-18 and e <= 1e-18:
        return float(np.linalg.norm(r))
    if a <= 1e-18:
        s, t = 0.0, min(max(f / e, 0.0), 1.0)
    else:
        c = d1 @ r
        if e <= 1e-18:
            s, t = min(max(-c / a, 0.0), 1.0), 0.0
        else:
            b = d1 @ d2
            denom = a * e - b * b
            s = min(max((b * f - c * e) / denom, 0.0), 1.0) if denom > 1e-18 else 0.0
            t = (b * s + f) / e
            if t < 0.0:
                s, t = min(max(-c / a, 0.0), 1.0), 0.0
            elif t > 1.0:
                s, t = min(max((b - c) / a, 0.0), 1.0), 1.0
    return float(np.linalg.norm(p1 + s * d1 - p2 - t * d2))


def capsule_volume(a, b, radius: float) -> float:
    """Volume (m^3) of the capsule of ``radius`` about the segment a-b."""
    length = float(np.linalg.norm(np.subtract(b, a)))
    return math.pi * radius**2 * length + 4.0 / 3.0 * math.pi * radius**3


def _line_capsule(points: np.ndarray, p: np.ndarray, u: np.ndarray) -> tuple[float, float, float, float]:
    """Least-volume capsule about the line through ``p`` along unit ``u`` holding ``points``:
    (volume m^3, radius m, t0, t1), the segment being p + t u for t in [t0, t1].

    For a radius r >= the largest distance from the line, a point at axial t and distance
    rho is held iff the segment meets [t - h, t + h], h = sqrt(r^2 - rho^2): the shortest
    segment runs from min(t + h) to max(t - h) (a ball if that is empty).  The volume is
    then a function of r alone, minimised on two nested grids.
    """
    d = points - p
    t = d @ u
    rho2 = np.maximum(np.einsum("ij,ij->i", d, d) - t * t, 0.0)
    low, high = math.sqrt(rho2.max()), math.sqrt(rho2.max()) + (t.max() - t.min())

    def volumes(r):
        h = np.sqrt(np.maximum(r[:, None] ** 2 - rho2[None, :], 0.0))
        t0, t1 = (t + h).min(axis=1), (t - h).max(axis=1)
        return np.pi * r**2 * np.maximum(t1 - t0, 0.0) + 4.0 / 3.0 * np.pi * r**3, t0, t1

    r = low + (high - low) * np.linspace(0.0, 1.0, 25) ** 2
    for _ in range(2):
        v, t0, t1 = volumes(r)
        i = int(np.argmin(v))
        lo, hi = r[max(i - 1, 0)], r[min(i + 1, len(r) - 1)]
        r = np.linspace(lo, hi, 17)
    v, t0, t1 = volumes(r)
    i = int(np.argmin(v))
    return float(v[i]), float(r[i]), float(t0[i]), float(t1[i])


def _capsule_from_line(points, p, u) -> dict:
    """The capsule of :func:`_line_capsule` as ends ``a``, ``b`` and ``radius`` (m)."""
    _, radius, t0, t1 = _line_capsule(points, p, u)
    if t1 < t0:  # a ball: any centre in [t1, t0] holds every point
        t0 = t1 = 0.5 * (t0 + t1)
    return {"a": p + t0 * u, "b": p + t1 * u, "radius": radius}


def fit_capsule(points: np.ndarray, coaxial: bool = False) -> dict:
    """Least-volume capsule (ends ``a``, ``b``, ``radius``; m) holding ``points`` (n, 3).

    ``coaxial``: the axis is held on the frame's z axis.  Otherwise Nelder-Mead searches the
    line (a point and a direction) from each principal axis of the points, restarted from
    its own result, and the best is kept."""
    if coaxial:
        return _round_capsule(_capsule_from_line(points, np.zeros(3), np.array([0.0, 0.0, 1.0])), points)
    centre = points.mean(axis=0)
    _, _, axes = np.linalg.svd(points - centre, full_matrices=False)

    def objective(x):
        norm = np.linalg.norm(x[3:])
        return _line_capsule(points, x[:3], x[3:] / norm)[0] if norm > 1e-9 else np.inf

    best = None
    for axis in axes:
        x = np.concatenate([centre, axis])
        for _ in range(3):
            steps = np.array([0.01, 0.01, 0.01, 0.1, 0.1, 0.1])  # m for the point, unitless for the direction
            simplex = np.vstack([x, x + np.diag(steps)])
            res = minimize(objective, x, method="Nelder-Mead",
                           options={"initial_simplex": simplex, "xatol": 1e-7, "fatol": 1e-12,
                                    "maxiter": 3000, "maxfev": 6000})
            x = res.x
        if best is None or res.fun < best.fun:
            best = res
    u = best.x[3:] / np.linalg.norm(best.x[3:])
    return _round_capsule(_capsule_from_line(points, best.x[:3], u), points)


def _round_capsule(capsule: dict, points: np.ndarray) -> dict:
    """Ends rounded to 1e-6 m, radius recomputed on the rounded ends, plus :data:`SAFETY`,
    rounded up to 1e-6 m: the rounded capsule still holds every point (and each true mesh
    vertex, within 0.87e-6 m of its rounded copy)."""
    a, b = np.round(capsule["a"], DECIMALS) + 0.0, np.round(capsule["b"], DECIMALS) + 0.0
    reach = float(point_segment_distance(points, a, b).max())
    radius = math.ceil((reach + SAFETY) * 10**DECIMALS - 1e-6) / 10**DECIMALS
    return {"a": a, "b": b, "radius": radius}


def contains(capsules: list[dict], points: np.ndarray) -> np.ndarray:
    """Whether each of ``points`` (n, 3) lies in the union of ``capsules`` (bool, n)."""
    inside = np.zeros(len(points), dtype=bool)
    for c in capsules:
        inside |= point_segment_distance(points, np.asarray(c["a"]), np.asarray(c["b"])) <= c["radius"]
    return inside


def hull_edges(hull: ConvexHull) -> np.ndarray:
    """The distinct edges (e, 2) of a hull's triangles, as vertex-index pairs."""
    tri = hull.simplices
    edges = np.sort(np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]]), axis=1)
    return np.unique(edges, axis=0)


def clip_hull(points: np.ndarray, normal: np.ndarray, offset: float) -> tuple[np.ndarray, np.ndarray]:
    """The vertices of the convex hull of ``points`` cut by the plane normal . x = offset:
    (below, above), each the hull vertices on that side plus where hull edges cross the plane.
    Each part is the hull of its vertices, so capsules holding both parts hold the hull."""
    hull = ConvexHull(points)
    side = points @ normal - offset
    e = hull_edges(hull)
    cross = (side[e[:, 0]] < 0) != (side[e[:, 1]] < 0)
    i, j = e[cross, 0], e[cross, 1]
    w = side[i] / (side[i] - side[j])
    cut = points[i] + w[:, None] * (points[j] - points[i])
    below = np.concatenate([points[side <= 0], cut])
    above = np.concatenate([points[side >= 0], cut])
    return below, above


# --------------------------------------------------------------------------- fit quality


def capsule_surface(capsule: dict, spacing: float = GAP_SPACING) -> np.ndarray:
    """Points (n, 3) on the capsule's surface about ``spacing`` (m) apart."""
    a, b, r = np.asarray(capsule["a"]), np.asarray(capsule["b"]), capsule["radius"]
    axis = b - a
    length = float(np.linalg.norm(axis))
    u = axis / length if length > 0 else np.array([0.0, 0.0, 1.0])
    e1 = np.cross(u, [1.0, 0.0, 0.0] if abs(u[0]) < 0.9 else [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(u, e1)
    n_around = max(int(math.ceil(2 * math.pi * r / spacing)), 8)
    phi = np.linspace(0, 2 * math.pi, n_around, endpoint=False)
    ring = np.cos(phi)[:, None] * e1 + np.sin(phi)[:, None] * e2
    out = []
    if length > 0:
        t = np.linspace(0.0, length, max(int(math.ceil(length / spacing)), 1) + 1)
        out.append((a + t[:, None, None] * u + r * ring[None]).reshape(-1, 3))
    n_cap = max(int(math.ceil(2 * math.pi * r * r / spacing**2)), 16)  # a hemisphere's area / spacing^2
    k = np.arange(n_cap) + 0.5
    z = k / n_cap  # uniform in height: uniform in area on a sphere
    ang = math.pi * (1 + 5**0.5) * k
    s = np.sqrt(1 - z * z)
    cap = s[:, None] * (np.cos(ang)[:, None] * e1 + np.sin(ang)[:, None] * e2)
    out.append(b + r * (cap + z[:, None] * u))
    out.append(a + r * (cap - z[:, None] * u))
    out.append(np.array([a - r * u, b + r * u]))
    return np.concatenate(out)


def polytope_distance(points: np.ndarray, hull: ConvexHull, chunk: int = 2000) -> np.ndarray:
    """Distances (n,) of ``points`` to the convex polytope ``hull`` (0 inside; m): the least
    distance to its triangles, each the plane distance if the foot falls inside the
    triangle and otherwise the least distance to its three edges.  Only the triangles whose
    bounding ball comes within the nearest hull vertex's distance can hold the nearest point."""
    tri = hull.points[hull.simplices]  # (m, 3, 3)
    inside = (points @ hull.equations[:, :3].T + hull.equations[:, 3]).max(axis=1) <= 1e-12
    centre = tri.mean(axis=1)
    ball = np.linalg.norm(tri - centre[:, None], axis=2).max(axis=1)
    vertices = hull.points[hull.vertices]
    out = np.zeros(len(points))
    todo = np.flatnonzero(~inside)
    for start in range(0, len(todo), chunk):
        idx = todo[start:start + chunk]
        p = points[idx]
        nearest = np.sqrt(((p[:, None] - vertices[None]) ** 2).sum(-1)).min(axis=1)
        reach = np.sqrt(((p[:, None] - centre[None]) ** 2).sum(-1)) - ball[None]
        pi, ti = np.nonzero(reach <= nearest[:, None] + 1e-12)
        out[idx] = nearest
        np.minimum.at(out, idx[pi], _point_triangle_distance(p[pi], tri[ti]))
    return out


def _point_triangle_distance(p: np.ndarray, tri: np.ndarray) -> np.ndarray:
    """Distances (n,) of points ``p`` (n, 3) to triangles ``tri`` (n, 3, 3), pairwise (m)."""
    v0, e1, e2 = tri[:, 0], tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]
    normal = np.cross(e1, e2)
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    w = p - v0
    d00, d01, d11 = (e1 * e1).sum(1), (e1 * e2).sum(1), (e2 * e2).sum(1)
    d20, d21 = (w * e1).sum(1), (w * e2).sum(1)
    denom = d00 * d11 - d01 * d01
    beta = (d11 * d20 - d01 * d21) / denom
    gamma = (d00 * d21 - d01 * d20) / denom
    foot_in = (beta >= 0) & (gamma >= 0) & (beta + gamma <= 1)
    best = np.where(foot_in, np.abs((w * normal).sum(1)), np.inf)
    for i, j in ((0, 1), (1, 2), (2, 0)):
        a, ab = tri[:, i], tri[:, j] - tri[:, i]
        ap = p - a
        t = np.clip((ap * ab).sum(1) / (ab * ab).sum(1), 0.0, 1.0)
        best = np.minimum(best, np.linalg.norm(ap - t[:, None] * ab, axis=1))
    return best


def largest_gap(capsules: list[dict], hull: ConvexHull) -> float:
    """Largest distance (m) from the surface of the union of ``capsules`` to ``hull``: how far
    the envelope over-covers, estimated on surface samples :data:`GAP_SPACING` apart."""
    samples = []
    for i, c in enumerate(capsules):
        s = capsule_surface(c)
        others = [o for j, o in enumerate(capsules) if j != i]
        if others:
            s = s[~contains([{**o, "radius": o["radius"] - 1e-9} for o in others], s)]
        samples.append(s)
    return float(polytope_distance(np.concatenate(samples), hull).max())


def union_volume(capsules: list[dict], spacing: float = 0.0015) -> float:
    """Volume (m^3) of the union of one or two capsules: exact for one; for two the sum less
    their intersection, counted on a grid of ``spacing`` (m) over the first's bounding box."""
    total = sum(capsule_volume(c["a"], c["b"], c["radius"]) for c in capsules)
    if len(capsules) == 1:
        return total
    first, second = capsules
    ends = np.array([first["a"], first["b"]])
    lo, hi = ends.min(0) - first["radius"], ends.max(0) + first["radius"]
    axes = [np.arange(lo[i] + 0.5 * spacing, hi[i], spacing) for i in range(3)]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 3)
    both = contains([first], grid) & contains([second], grid)
    return total - float(both.sum()) * spacing**3


# --------------------------------------------------------------------------- per-link fit


def fit_two(points: np.ndarray, coaxial: bool = False) -> dict:
    """Two capsules for the hull of ``points``, cut by a plane: the cut (normal, offset; m)
    of least summed volume over the principal axes and the frame axes (only z if
    ``coaxial``) and offsets 10%..90% of the way across the points along each, a coarse fit
    per part first, then the best cut refitted."""
    centre = points.mean(axis=0)
    normals = [np.array([0.0, 0.0, 1.0])]
    if not coaxial:
        normals = list(np.linalg.svd(points - centre, full_matrices=False)[2]) + list(np.eye(3))
    best = None
    for normal in normals:
        heights = points @ normal
        for offset in heights.min() + np.arange(0.1, 0.91, 0.05) * np.ptp(heights):
            parts = clip_hull(points, normal, float(offset))
            if min(np.ptp(part @ normal) for part in parts) < 1e-3:  # a sliver: no part of its own
                continue
            caps = [_capsule_from_line(part, np.zeros(3), np.array([0.0, 0.0, 1.0])) if coaxial
                    else _quick_capsule(part) for part in parts]
            volume = sum(capsule_volume(c["a"], c["b"], c["radius"]) for c in caps)
            if best is None or volume < best[0]:
                best = (volume, normal, float(offset))
    _, normal, offset = best
    parts = clip_hull(points, normal, offset)
    capsules = [fit_capsule(part, coaxial) for part in parts]
    return {"capsules": capsules, "cut": {"normal": normal, "offset": offset}, "parts": parts}


def _quick_capsule(points: np.ndarray) -> dict:
    """A capsule about the points' principal axis through their centroid (screening only)."""
    centre = points.mean(axis=0)
    axis = np.linalg.svd(points - centre, full_matrices=False)[2][0]
    return _capsule_from_line(points, centre, axis)


def floor_height(k: int, capsules: list[dict]) -> float:
    """Lowest point (m, world z) of link ``k``'s capsules at q = 0, the upright arm."""
    frame = frame_transforms(np.zeros(6))[k]
    return min(float(frame[2, :3] @ c[end] + frame[2, 3]) - c["radius"] for c in capsules for end in "ab")


def choose_capsules(k: int, single: dict, two: dict) -> tuple[bool, str]:
    """Whether two capsules replace one on link ``k``, and why: they cut the union volume by
    more than :data:`TWO_VOLUME_CUT`; or the single capsule's largest gap exceeds
    :data:`TWO_GAP_LIMIT` and two cut it by at least :data:`TWO_GAP_GAIN`; or, for a link
    that moves (2..6), one capsule reaches the floor (z <= 0) at q = 0 and two do not: the
    upright arm stands clear of it, so that would be a false contact."""
    cut = 1.0 - two["volume"] / single["volume"]
    gain = single["gap"] - two["gap"]
    if cut > TWO_VOLUME_CUT:
        return True, f"two cut the volume by {100 * cut:.0f}% (> {100 * TWO_VOLUME_CUT:.0f}%)"
    if single["gap"] > TWO_GAP_LIMIT and gain >= TWO_GAP_GAIN:
        return True, (f"one capsule's largest gap {1e3 * single['gap']:.0f} mm > "
                      f"{1e3 * TWO_GAP_LIMIT:.0f} mm and two cut it by {1e3 * gain:.0f} mm")
    if k >= 2:
        low_one, low_two = floor_height(k, single["capsules"]), floor_height(k, two["capsules"])
        if low_one <= 0.0 < low_two:
            return True, (f"one capsule reaches the floor at q = 0 (lowest point z = "
                          f"{1e3 * low_one:.1f} mm), two stand {1e3 * low_two:.1f} mm clear; two also cut "
                          f"the volume by {100 * cut:.0f}% and the largest gap by {1e3 * gain:.0f} mm")
    return False, (f"two would cut the volume by {100 * cut:.0f}% and the largest gap by "
                   f"{1e3 * gain:.0f} mm (from {1e3 * single['gap']:.0f} mm): not worth a second capsule")


def fit_link(k: int, points: np.ndarray) -> dict:
    """The envelope of link ``k`` from its hull vertices (n, 3; m, DH frame k): one or two
    capsules with their fit quality, and the alternatives weighed."""
    hull = ConvexHull(points)

    def assess(capsules, parts=None):
        out = {"capsules": capsules, "volume": union_volume(capsules), "gap": largest_gap(capsules, hull)}
        if parts is not None:
            out["part_gaps"] = [largest_gap([c], ConvexHull(p)) for c, p in zip(capsules, parts, strict=True)]
        return out

    free = assess([fit_capsule(points)])
    coaxial_note = None
    coaxial = False
    if k in COAXIAL_LINKS:
        held = assess([fit_capsule(points, coaxial=True)])
        cost = held["volume"] / free["volume"] - 1.0
        coaxial = held["capsules"][0]["radius"] - free["capsules"][0]["radius"] <= COAXIAL_RADIUS_COST
        coaxial_note = {"held_on_z": coaxial, "volume_cost": round(cost, 4),
                        "free_radius": free["capsules"][0]["radius"],
                        "coaxial_radius": held["capsules"][0]["radius"],
                        "free_gap_mm": round(1e3 * free["gap"], 1),
                        "coaxial_gap_mm": round(1e3 * held["gap"], 1)}
        single = held if coaxial else free
    else:
        single = free
    pair = fit_two(points, coaxial)
    two = assess(pair["capsules"], pair["parts"])
    use_two, reason = choose_capsules(k, single, two)
    chosen = two if use_two else single
    return {"chosen": chosen, "single": single, "two": two, "cut": pair["cut"] if use_two else None,
            "reason": reason, "coaxial": coaxial_note, "hull": hull, "hull_volume": float(hull.volume)}


# --------------------------------------------------------------------------- comparisons


def uniform_segments() -> list[tuple[np.ndarray, np.ndarray]]:
    """Today's uniform model: segment k from frame k's origin to frame k+1's, in frame k (m),
    k = 0..5.  Frame k+1's origin in frame k does not depend on q (modified DH)."""
    frames = frame_transforms(np.zeros(6))
    return [(np.zeros(3), (np.linalg.inv(frames[k]) @ frames[k + 1])[:3, 3]) for k in range(6)]


def uniform_coverage(links: list[dict]) -> list[dict]:
    """Per link, how the 5 cm capsule of its own polyline segment covers its hull vertices:
    the fraction inside and the largest distance (m) by which a vertex lies outside.  Link 6
    has no segment of its own; segment 5 lies on frame 6's z axis, so it is rigid in frame 6
    too and stands in.  ``with_previous``: the same for the union with segment k-1 where that
    is rigid in frame k too (a_{k-1} = 0: links 1, 2, 5), pose-independent either way."""
    segments = uniform_segments()
    frames = frame_transforms(np.zeros(6))

    def into(k, segment):
        """Segment k - 1 (in frame k - 1) in frame k's coordinates (q = 0 stands for any q here)."""
        to_k = np.linalg.inv(frames[k]) @ frames[k - 1]
        return tuple(to_k[:3, :3] @ p + to_k[:3, 3] for p in segment)

    out = []
    for k, link in enumerate(links):
        v = np.asarray(link["vertices"])
        own = [segments[k] if k < 6 else into(6, segments[5])]
        extra = [into(k, segments[k - 1])] if k in (1, 2, 5) else []
        row = {}
        for tag, segs in (("own", own), ("with_previous", own + extra)):
            d = np.min([point_segment_distance(v, a, b) for a, b in segs], axis=0)
            row[tag] = {"inside": float(np.mean(d <= UNIFORM_RADIUS)),
                        "outside_by": float(max(d.max() - UNIFORM_RADIUS, 0.0))}
        out.append(row)
    return out


def world_capsules(envelope: list[list[dict]], q: np.ndarray) -> list[list[tuple]]:
    """Each link's capsules in the world at ``q`` (rad): (a, b, radius) triples (m)."""
    frames = frame_transforms(q)
    return [[(frames[k, :3, :3] @ c["a"] + frames[k, :3, 3], frames[k, :3, :3] @ c["b"] + frames[k, :3, 3],
              c["radius"]) for c in caps] for k, caps in enumerate(envelope)]


def link_clearance(caps_i, caps_j) -> float:
    """Least capsule-capsule clearance (m) between two links' capsules: axis distance less
    both radii (negative: they overlap)."""
    return min(segment_segment_distance(a1, b1, a2, b2) - r1 - r2
               for a1, b1, r1 in caps_i for a2, b2, r2 in caps_j)


def hull_clearance(first: np.ndarray, second: np.ndarray) -> float:
    """Clearance (m) between the convex hulls of two point sets (n, 3): negative if they
    overlap (then minus the largest ball's radius that fits both, from a linear
    programme); else the least distance of a vertex of either to the other hull, an upper
    bound of the true distance (an edge of one may pass nearer an edge of the other)."""
    hulls = [ConvexHull(first), ConvexHull(second)]
    eq = np.vstack([h.equations for h in hulls])
    lp = linprog([0.0, 0.0, 0.0, -1.0], A_ub=np.c_[eq[:, :3], np.ones(len(eq))], b_ub=-eq[:, 3],
                 bounds=[(None, None)] * 3 + [(None, 1.0)])
    if lp.status == 0 and -lp.fun > 0:
        return float(lp.fun)
    return float(min(polytope_distance(first, hulls[1]).min(), polytope_distance(second, hulls[0]).min()))


def self_clearances(envelope: list[list[dict]], links: list[dict], seed: int = 0, poses: int = 3000) -> dict:
    """Pairwise link clearances (m) at :data:`POSES_DEG`, of the fitted capsules and of the
    hulls themselves (:func:`hull_clearance`), and per pair over random poses (uniform
    within +-175 deg): the share where the capsules overlap and the least clearance met."""
    pairs = [(i, j) for i in range(7) for j in range(i + 1, 7)]
    named, hulls = {}, {}
    for name, deg in POSES_DEG.items():
        q = np.deg2rad(deg)
        caps = world_capsules(envelope, q)
        named[name] = {p: link_clearance(caps[p[0]], caps[p[1]]) for p in pairs}
        frames = frame_transforms(q)
        world = [np.asarray(link["vertices"]) @ frames[k, :3, :3].T + frames[k, :3, 3]
                 for k, link in enumerate(links)]
        hulls[name] = {p: hull_clearance(world[p[0]], world[p[1]]) for p in pairs if p[1] > p[0] + 1}
    rng = np.random.default_rng(seed)
    overlap, least = dict.fromkeys(pairs, 0), dict.fromkeys(pairs, np.inf)
    for q in rng.uniform(-np.deg2rad(175), np.deg2rad(175), (poses, 6)):
        caps = world_capsules(envelope, q)
        for p in pairs:
            c = link_clearance(caps[p[0]], caps[p[1]])
            overlap[p] += c < 0
            least[p] = min(least[p], c)
    sweeps = {p: sweep_clearance(envelope, *p) for p in pairs if p[1] > p[0] + 1}
    return {"poses": named, "hulls": hulls, "random_overlap": {p: n / poses for p, n in overlap.items()},
            "least": least, "sweeps": sweeps, "pairs": pairs, "samples": poses}


def sweep_clearance(envelope: list[list[dict]], i: int, j: int, step_deg: float = 0.05) -> dict | None:
    """Least clearance (m) of links i < j over the joint range +-175 deg when only one joint
    moves them against each other: joints i+1..j, less joint j if link j's capsules lie on
    its z axis (joint j then turns them in place).  None if more than one joint is left.
    Between samples ``step_deg`` apart no point moves more than lever * step, under 0.2 mm
    for the wrist."""
    joints = list(range(i + 1, j + 1))
    if all(abs(c["a"][0]) + abs(c["a"][1]) + abs(c["b"][0]) + abs(c["b"][1]) == 0 for c in envelope[j]):
        joints.remove(j)
    if len(joints) != 1:
        return None
    best = (np.inf, 0.0)
    for angle in np.arange(-175.0, 175.0 + 1e-9, step_deg):
        q = np.zeros(6)
        q[joints[0] - 1] = np.deg2rad(angle)
        caps = world_capsules(envelope, q)
        best = min(best, (link_clearance(caps[i], caps[j]), float(angle)))
    return {"joint": joints[0], "least": best[0], "at_deg": best[1]}


def self_pairs(selfc: dict) -> tuple[list, dict]:
    """The non-adjacent link pairs the self check should measure, and why each other one is
    left out: a pair whose capsules overlap at q = 0 (the upright arm, whose hulls are apart)
    is an artefact of the envelope; a pair that one joint alone moves and whose sweep
    (:func:`sweep_clearance`) stays clear can never meet within the joint range."""
    keep, left_out = [], {}
    for p in selfc["pairs"]:
        if p[1] == p[0] + 1:
            continue
        sweep = selfc["sweeps"][p]
        if selfc["poses"]["q = 0"][p] < 0:
            left_out[p] = (f"capsules overlap by {-1e3 * selfc['poses']['q = 0'][p]:.1f} mm at q = 0 (and at "
                           f"{100 * selfc['random_overlap'][p]:.0f}% of random poses), where the hulls are "
                           f"{1e3 * selfc['hulls']['q = 0'][p]:.1f} mm apart: an artefact of the envelope")
        elif sweep is not None and sweep["least"] > 0:
            left_out[p] = (f"only joint {sweep['joint']} moves them against each other and they stay "
                           f"{1e3 * sweep['least']:.1f} mm clear over +-175 deg (least at "
                           f"{sweep['at_deg']:g} deg)")
        else:
            keep.append(p)
    return keep, left_out


def forearm_offset(links: list[dict], envelope: list[list[dict]]) -> dict:
    """Where the forearm's hull and capsules sit along the elbow axis (frame 3's z, m) from
    the frame-origin polyline (which lies at z = 0 in frame 3), and which way that is in the
    turret frame (y: distance from the base axis's plane x-z)."""
    v = np.asarray(links[3]["vertices"])
    frames = frame_transforms(np.zeros(6))
    turret = np.linalg.inv(_homogeneous(_rot(2, float(JOINT_OFFSETS[0]))))  # world -> turret at q1 = 0
    z3_in_turret = float((turret @ frames[3])[1, 2])  # the elbow axis's turret y; the polyline's is d2 > 0
    return {"z_min": float(v[:, 2].min()), "z_max": float(v[:, 2].max()),
            "axis_z": [float(c["a"][2]) for c in envelope[3]] + [float(c["b"][2]) for c in envelope[3]],
            "z3_toward_base_axis": z3_in_turret < 0}


# --------------------------------------------------------------------------- outputs


def _fmt_json(data) -> str:
    """JSON with each innermost list of numbers (a vertex, a point) on one line."""
    def one_line(match):
        return "[" + re.sub(r"\s*\n\s*", " ", match.group(1)) + "]"

    return re.sub(r"\[\s*([^\[\]{}]*?)\s*\]", one_line, json.dumps(data, indent=1)) + "\n"


def _capsule_json(c: dict) -> dict:
    return {"a": [float(x) for x in c["a"]], "b": [float(x) for x in c["b"]], "radius": c["radius"]}


def envelope_json(hulls: dict, fits: list[dict], uniform: list[dict], selfc: dict | None = None) -> dict:
    """The envelope file's content: per link its capsules in DH frame k and the fit quality;
    with ``selfc`` (:func:`self_clearances`) also the self pairs (:func:`self_pairs`), as
    pairs of (link, capsule number)."""
    links = []
    for link, fit in zip(hulls["links"], fits, strict=True):
        chosen = fit["chosen"]
        caps = []
        for i, c in enumerate(chosen["capsules"]):
            entry = _capsule_json(c)
            entry["axis_length"] = round(float(np.linalg.norm(np.subtract(c["b"], c["a"]))), 6)
            if fit["cut"] is not None:
                entry["largest_gap_mm"] = round(1e3 * chosen["part_gaps"][i], 1)
                entry["holds"] = "normal . x <= offset" if i == 0 else "normal . x >= offset"
            else:
                entry["largest_gap_mm"] = round(1e3 * chosen["gap"], 1)
            caps.append(entry)
        k = link["index"]
        row = {"link": k, "name": link["name"], "capsules": caps,
               "mesh_vertices": link["mesh_vertices"], "hull_vertices": len(link["vertices"]),
               "hull_volume_m3": round(fit["hull_volume"], 9),
               "volume_ratio": round(chosen["volume"] / fit["hull_volume"], 3),
               "largest_gap_mm": round(1e3 * chosen["gap"], 1), "why": fit["reason"],
               "single_capsule": {**_capsule_json(fit["single"]["capsules"][0]),
                                  "volume_ratio": round(fit["single"]["volume"] / fit["hull_volume"], 3),
                                  "largest_gap_mm": round(1e3 * fit["single"]["gap"], 1)},
               "two_capsules": {"volume_ratio": round(fit["two"]["volume"] / fit["hull_volume"], 3),
                                "largest_gap_mm": round(1e3 * fit["two"]["gap"], 1)},
               "uniform_5cm": {"inside_fraction": round(uniform[k]["own"]["inside"], 4),
                               "outside_by_mm": round(1e3 * uniform[k]["own"]["outside_by"], 1)}}
        if fit["cut"] is not None:
            row["cut"] = {"normal": [float(x) for x in fit["cut"]["normal"]], "offset": fit["cut"]["offset"]}
        if fit["coaxial"] is not None:
            row["coaxial_with_z"] = fit["coaxial"]
        links.append(row)
    src = hulls["source"]
    base = np.asarray(hulls["links"][0]["vertices"])
    radial = math.ceil(float(np.hypot(base[:, 0], base[:, 1]).max()) * 10**DECIMALS) / 10**DECIMALS + SAFETY
    data = {
        "units": "m",
        "source": {key: src[key] for key in ("repository", "commit", "package", "version", "license")},
        "frames": "capsule ends in the project's modified-DH frame k (aubo_env.robot.frame_transforms); "
                  "link k is rigid in frame k",
        "hulls": "aubo_env/assets/aubo_i5_hulls.json (AUBO's collision meshes; see its source block)",
        "guarantee": "every hull vertex lies within radius of the nearest capsule axis; with two capsules "
                     "the hull cut by the plane normal . x = offset puts each part in its own capsule, so "
                     f"the union holds the whole hull.  Radii carry +{SAFETY:g} m after rounding to 1e-6 m",
        "fit": "least-volume capsule (Nelder-Mead over the axis line; radius and segment in closed form); "
               f"links {list(COAXIAL_LINKS)} held on their frame's z axis if that adds <= "
               f"{1e3 * COAXIAL_RADIUS_COST:g} mm of radius; two capsules if they cut the volume by > "
               f"{100 * TWO_VOLUME_CUT:.0f}% or the single capsule's largest gap exceeds "
               f"{1e3 * TWO_GAP_LIMIT:.0f} mm and two cut it by >= {1e3 * TWO_GAP_GAIN:.0f} mm, or if one "
               "capsule of a moving link (2..6) reaches the floor z = 0 at q = 0 and two do not",
        "largest_gap": "largest distance from the envelope's surface to the hull, sampled "
                       f"{1e3 * GAP_SPACING:g} mm apart",
        "links": links,
        "base_cylinder": {"radius": round(radial, DECIMALS),
                          "z": [float(base[:, 2].min()), float(base[:, 2].max())],
                          "note": "the base hull's bounding cylinder about frame 0's z axis (m): a tighter "
                                  "stand-in for the static base than its capsule"},
    }
    if selfc is not None:
        keep, left_out = self_pairs(selfc)
        data["self_pairs"] = [[[i, m], [j, n]] for i, j in keep for m in range(len(links[i]["capsules"]))
                              for n in range(len(links[j]["capsules"]))]
        data["self_pairs_left_out"] = {f"{i}-{j}": why for (i, j), why in left_out.items()}
        data["self_pairs_rule"] = ("every pair of capsules on non-adjacent links, but for the link pairs in "
                                   "self_pairs_left_out (see benchmarks/results/envelope_fit.md)")
    return data


def markdown(hulls: dict, fits: list[dict], uniform: list[dict], selfc: dict, offset: dict) -> str:
    """The results table (markdown) with the uniform-model comparison and the self overlaps."""
    rows = []
    for link, fit in zip(hulls["links"], fits, strict=True):
        caps = fit["chosen"]["capsules"]
        rows.append([f"{link['index']} {link['name']}", f"`{link['urdf_link']}.STL`",
                     f"{link['mesh_vertices']} / {len(link['vertices'])}", len(caps),
                     ", ".join(f"{1e3 * c['radius']:.1f}" for c in caps),
                     ", ".join(f"{1e3 * np.linalg.norm(np.subtract(c['b'], c['a'])):.1f}" for c in caps),
                     f"{fit['chosen']['volume'] / fit['hull_volume']:.2f}",
                     f"{1e3 * fit['chosen']['gap']:.1f}",
                     f"{fit['two']['volume'] / fit['hull_volume']:.2f}, {1e3 * fit['two']['gap']:.1f}",
                     f"{1e3 * floor_height(link['index'], caps):.1f} / {1e3 * _hull_floor(link):.1f}",
                     fit["reason"]])
    worst = max(range(7), key=lambda k: fits[k]["chosen"]["gap"])
    lines = ["# Capsule envelope of the AUBO-i5 (AUBO's collision meshes)", "",
             "Generated by `python benchmarks/envelope_fit.py --mesh-repo <git dir of AuboRobot/aubo_robot>` "
             f"(hulls from `{MESH_DIR}` at {COMMIT[:12]}, aubo_description {hulls['source']['version']}, "
             "BSD); "
             "capsules in the project's modified-DH frame k.", "",
             markdown_table(["link", "mesh", "vertices (mesh / hull)", "capsules", "radius (mm)",
                             "axis length (mm)", "volume / hull", "largest gap (mm)",
                             "best two: volume / hull, gap (mm)", "lowest z at q = 0 (mm): capsules / hull",
                             "why"], rows), "",
             f"Largest gap overall: {1e3 * fits[worst]['chosen']['gap']:.1f} mm "
             f"({hulls['links'][worst]['name']}).  "
             "Largest gap: the largest distance from the envelope's surface to the link's convex hull "
             f"(surface sampled {1e3 * GAP_SPACING:g} mm apart).  Volume: the union's over the hull's.  "
             "Rule: "
             f"two capsules if they cut the volume by > {100 * TWO_VOLUME_CUT:.0f}%, or if one capsule's gap "
             f"exceeds {1e3 * TWO_GAP_LIMIT:.0f} mm and two cut it by >= {1e3 * TWO_GAP_GAIN:.0f} mm, or if "
             "one "
             "capsule of a moving link (2..6) reaches the floor (z = 0) at q = 0 and two do not.", ""]
    for k in COAXIAL_LINKS:
        c = fits[k]["coaxial"]
        lines.append(f"Link {k} on its z axis: radius {1e3 * c['coaxial_radius']:.1f} mm against "
                     f"{1e3 * c['free_radius']:.1f} mm free, volume +{100 * c['volume_cost']:.1f}%, "
                     "largest gap "
                     f"{c['coaxial_gap_mm']:.1f} mm against {c['free_gap_mm']:.1f} mm: "
                     f"{'held on z' if c['held_on_z'] else 'left free'} (rule: at most "
                     f"{1e3 * COAXIAL_RADIUS_COST:g} mm of radius).")
    lines += ["", "## Today's uniform model: 5 cm capsules along the frame-origin polyline", "",
              "Segment k runs from frame k's origin to frame k+1's, rigid in frame k (link 6: segment 5, "
              "which lies on frame 6's z axis).  Share of the link's hull vertices inside it, and the "
              "largest distance by which a vertex lies outside; then the same with segment k-1 added where "
              "it is rigid in frame k too (a_{k-1} = 0).", ""]
    urows = []
    for link, u in zip(hulls["links"], uniform, strict=True):
        prev = u["with_previous"]
        extra = (f"{100 * prev['inside']:.1f}%", f"{1e3 * prev['outside_by']:.1f}")
        if link["index"] not in (1, 2, 5):
            extra = ("", "")
        urows.append([f"{link['index']} {link['name']}", f"{100 * u['own']['inside']:.1f}%",
                      f"{1e3 * u['own']['outside_by']:.1f}", *extra])
    lines += [markdown_table(["link", "vertices inside", "outside by (mm)", "with segment k-1: inside",
                              "outside by (mm)"], urows), ""]
    lines += [f"Forearm: its hull spans z = {1e3 * offset['z_min']:.1f} .. {1e3 * offset['z_max']:.1f} mm "
              "along the elbow axis (frame 3's z) from the polyline (z = 0), "
              f"{'towards' if offset['z3_toward_base_axis'] else 'away from'} the base axis; its capsule "
              f"axis at z = {', '.join(f'{1e3 * z:.1f}' for z in offset['axis_z'])} mm.", ""]
    names = list(POSES_DEG)
    lines += ["## Self overlaps of the fitted capsules", "",
              "Least clearance (mm; negative: overlap) per link pair at named poses: the fitted capsules, "
              "and after the slash the convex hulls themselves (an upper bound: the least vertex-to-hull "
              f"distance).  Then the share of {selfc['samples']} random poses (uniform within +-175 deg) "
              "where the capsules overlap, and the least capsule clearance met there.  Pairs (k, k+1) share "
              "a joint: their capsules overlap by design.", "",
              "Poses (deg): " + "; ".join(f"{n} = {list(POSES_DEG[n])}" for n in names) + ".", ""]
    header = ["pair"] + names + ["overlap, random poses", "least, random (mm)", "self check"]
    keep, left_out = self_pairs(selfc)
    prow = []
    for p in selfc["pairs"]:
        adjacent = p[1] == p[0] + 1
        cells = [f"{1e3 * selfc['poses'][n][p]:.1f}"
                 + ("" if adjacent else f" / {1e3 * selfc['hulls'][n][p]:.1f}") for n in names]
        check = "adjacent" if adjacent else ("yes" if p in keep else "left out: " + left_out[p])
        prow.append([f"{p[0]}-{p[1]}", *cells, f"{100 * selfc['random_overlap'][p]:.1f}%",
                     f"{1e3 * selfc['least'][p]:.1f}", check])
    lines += [markdown_table(header, prow), ""]
    return "\n".join(lines)


def _hull_floor(link: dict) -> float:
    """Lowest point (m, world z) of a link's hull at q = 0."""
    frame = frame_transforms(np.zeros(6))[link["index"]]
    return float((np.asarray(link["vertices"]) @ frame[2, :3] + frame[2, 3]).min())


def load_envelope(data: dict) -> list[list[dict]]:
    """Per link its capsules from the envelope file's content, ends as arrays (m)."""
    return [[{k: np.asarray(v) if k in ("a", "b") else v for k, v in c.items()} for c in link["capsules"]]
            for link in data["links"]]


def main(argv=None) -> None:
    """Regenerate the hulls (with ``--mesh-repo``), the envelope and the table."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--mesh-repo", type=Path,
                        help="git directory of AuboRobot/aubo_robot: re-extract the hulls from its meshes")
    args = parser.parse_args(argv)
    if args.mesh_repo is not None:
        atomic_write_text(HULLS_PATH, _fmt_json(extract_hulls(args.mesh_repo)))
    hulls = json.loads(HULLS_PATH.read_text())
    fits = []
    for link in hulls["links"]:
        fits.append(fit_link(link["index"], np.asarray(link["vertices"])))
        print(f"link {link['index']}: {len(fits[-1]['chosen']['capsules'])} capsule(s), "
              f"gap {1e3 * fits[-1]['chosen']['gap']:.1f} mm; {fits[-1]['reason']}", flush=True)
    uniform = uniform_coverage(hulls["links"])
    envelope = load_envelope(envelope_json(hulls, fits, uniform))
    selfc = self_clearances(envelope, hulls["links"])
    atomic_write_text(ENVELOPE_PATH, _fmt_json(envelope_json(hulls, fits, uniform, selfc)))
    RESULTS.mkdir(parents=True, exist_ok=True)
    offset = forearm_offset(hulls["links"], envelope)
    atomic_write_text(TABLE_PATH, markdown(hulls, fits, uniform, selfc, offset))
    print("wrote", ", ".join(str(p.relative_to(ROOT)) for p in (HULLS_PATH, ENVELOPE_PATH, TABLE_PATH)))


if __name__ == "__main__":
    main()
