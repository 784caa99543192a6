"""The PyBullet scene: one client per instance (DIRECT, or GUI for human rendering).

Every raw PyBullet call of the project lives here, and bodies are addressed by name,
as in panda-gym.  The scene is the exact reference (Bullet's own closest-point queries
on the URDF's capsules) and the renderer; the planner's hot path is the numpy code in
`aubo_env.check.collision`.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from aubo_env.check.quiet import quiet_c_output

with quiet_c_output((1, 2)):  # "pybullet build time: ..." on import
    import pybullet
    from pybullet_utils.bullet_client import BulletClient

from aubo_env.check.collision import is_table  # noqa: E402
from aubo_env.check.urdf import urdf_path  # noqa: E402
from aubo_env.geometry.envelope import NUM_LINKS, Envelope, envelope_for  # noqa: E402
from aubo_env.geometry.tool import CHECKED_LINKS  # noqa: E402
from aubo_env.kinematics.robot import NUM_JOINTS  # noqa: E402

ROBOT = "robot"
FLOOR = "floor"
#: Every pair of links 0..6 that are not neighbours in the chain: the re-check asks
#: PyBullet about all of them, not about the planner's own list, so a pair that list
#: leaves out cannot hide a contact from it.
NON_ADJACENT_LINK_PAIRS = tuple((i, j) for i in range(NUM_LINKS) for j in range(i + 2, NUM_LINKS))
_JOINTS = list(range(NUM_JOINTS))


def _quaternion_of(rotation: np.ndarray) -> list[float]:
    """The quaternion (x, y, z, w) of a rotation matrix (3, 3)."""
    from scipy.spatial.transform import Rotation

    return [float(c) for c in Rotation.from_matrix(rotation).as_quat()]


def _quaternion_z_to(direction) -> tuple[float, float, float, float]:
    """The quaternion (x, y, z, w) of the shortest rotation taking the z axis to the unit
    vector ``direction`` (a half turn about x for -z)."""
    x, y, z = (float(c) for c in direction)
    if z < -1.0 + 1e-12:
        return (1.0, 0.0, 0.0, 0.0)
    q = np.array([-y, x, 0.0, 1.0 + z])  # (z cross n, 1 + z.n), normalised
    return tuple(float(c) for c in q / np.linalg.norm(q))


#: PyBullet's closest-points distance (m) beyond which a pair is not measured, when none
#: is asked for: far beyond any two points of the arm's cell.
UNLIMITED_REACH = 10.0


class BulletScene:
    """A PyBullet world holding the AUBO-i5 (its envelope: an Envelope, a uniform radius in
    m, or None for the fitted one) with its tool, a floor plane (at height ``floor_z``, m)
    and named obstacles (spheres, boxes, cylinders, half-spaces)."""

    def __init__(self, envelope: Envelope | float | None = None, tool=None, gui: bool = False,
                 floor_z: float = 0.0) -> None:
        # "argv[0]=" on stdout at every connection; a GUI's errors still reach stderr.
        with quiet_c_output((1,)):
            self.client = BulletClient(connection_mode=pybullet.GUI if gui else pybullet.DIRECT)
        self._bind()
        self.bodies: dict[str, int] = {}
        self.gui = bool(gui)
        #: The envs this client has served before (`aubo_env.check.scene_pool`).
        self.uses = 0
        self.envelope = envelope if isinstance(envelope, Envelope) else envelope_for(envelope)
        self.tool = tool
        self.floor_z = float(floor_z)
        self.bodies[ROBOT] = self.client.loadURDF(
            str(urdf_path(self.envelope)), useFixedBase=True,
            flags=pybullet.URDF_USE_SELF_COLLISION_EXCLUDE_PARENT)
        plane = self.client.createCollisionShape(pybullet.GEOM_PLANE)
        self.bodies[FLOOR] = self.client.createMultiBody(0.0, plane, basePosition=[0.0, 0.0, float(floor_z)])
        self.obstacles: list[str] = []
        self.tables: set[str] = set()
        # The tool's shapes are bodies of their own, placed on the flange by PyBullet's own
        # kinematics at every pose (a URDF link's compound shape keeps Bullet's default
        # margin, which rounds boxes and cylinders).
        # (name, position, quaternion) of each in the flange frame: placed by
        # multiplyTransforms, no rotation matrix to convert at each pose.
        self.tool_bodies: list[tuple[str, list[float], list[float]]] = []
        for i, shape in enumerate(tool.shapes if tool is not None else ()):
            self._add_shape(f"tool{i}", shape, (0.95, 0.55, 0.15, 0.9), obstacle=False)
            local = np.eye(4)
            if shape.kind == "capsule":
                a, b = np.asarray(shape.a), np.asarray(shape.b)
                local[:3, 3] = 0.5 * (a + b)
                if np.linalg.norm(b - a) > 0:
                    local[:3, :3] = np.reshape(self.client.getMatrixFromQuaternion(
                        _quaternion_z_to((b - a) / np.linalg.norm(b - a))), (3, 3))
            else:
                local[:3, 3] = shape.center
                if shape.kind != "sphere":
                    local[:3, :3] = shape.rotation
            self.tool_bodies.append((f"tool{i}", local[:3, 3].tolist(), _quaternion_of(local[:3, :3])))

    def _bind(self) -> None:
        """The re-check's PyBullet calls bound to this client once: its wrapper makes a new
        partial function at every attribute read, a tenth of a probe's cost."""
        c = self.client
        self._calls = SimpleNamespace(closest=c.getClosestPoints, reset_joints=c.resetJointStatesMultiDof,
                                      link_state=c.getLinkState, place=c.resetBasePositionAndOrientation,
                                      multiply=c.multiplyTransforms)

    # -- scene content -------------------------------------------------------------------
    def _add_static(self, name: str, shape: int, visual: int, position, orientation=(0.0, 0.0, 0.0, 1.0),
                    sharp: bool = False, obstacle: bool = True) -> None:
        """A static body called ``name`` from a collision and a visual shape.  ``sharp``:
        collision margin 0, so that Bullet's box and cylinder keep their edges (by default
        it rounds them by a margin of up to 4 cm, 0.1 of the smallest half size: 0.7 mm
        at the corner of a 20 cm cube)."""
        if name in self.bodies:
            raise ValueError(f"a body named {name!r} already exists")
        body = self.client.createMultiBody(0.0, shape, visual, basePosition=[float(x) for x in position],
                                           baseOrientation=[float(x) for x in orientation])
        if sharp:
            self.client.changeDynamics(body, -1, collisionMargin=0.0)
        self.bodies[name] = body
        if obstacle:
            self.obstacles.append(name)

    def add_sphere(self, name: str, center, radius: float, rgba=(0.85, 0.2, 0.2, 0.7)) -> None:
        """A static sphere obstacle (metres)."""
        if name in self.bodies:
            raise ValueError(f"a body named {name!r} already exists")
        shape = self.client.createCollisionShape(pybullet.GEOM_SPHERE, radius=float(radius))
        visual = self.client.createVisualShape(pybullet.GEOM_SPHERE, radius=float(radius), rgbaColor=rgba)
        self._add_static(name, shape, visual, center)

    def add_box(self, name: str, center, size, rpy=(0.0, 0.0, 0.0), rgba=(0.85, 0.2, 0.2, 0.7)) -> None:
        """A static box obstacle: centre and full edge lengths (m), roll, pitch, yaw (rad,
        R = Rz Ry Rx, which is PyBullet's getQuaternionFromEuler convention)."""
        half = [0.5 * float(s) for s in size]
        shape = self.client.createCollisionShape(pybullet.GEOM_BOX, halfExtents=half)
        visual = self.client.createVisualShape(pybullet.GEOM_BOX, halfExtents=half, rgbaColor=rgba)
        orientation = self.client.getQuaternionFromEuler([float(a) for a in rpy])
        self._add_static(name, shape, visual, center, orientation, sharp=True)

    def add_cylinder(self, name: str, center, radius: float, length: float, rpy=(0.0, 0.0, 0.0),
                     rgba=(0.85, 0.2, 0.2, 0.7)) -> None:
        """A static cylinder obstacle: centre, radius and full length (m), axis along its
        local z, roll, pitch, yaw (rad) as for `add_box`."""
        radius, length = float(radius), float(length)
        shape = self.client.createCollisionShape(pybullet.GEOM_CYLINDER, radius=radius, height=length)
        visual = self.client.createVisualShape(pybullet.GEOM_CYLINDER, radius=radius, length=length,
                                               rgbaColor=rgba)
        orientation = self.client.getQuaternionFromEuler([float(a) for a in rpy])
        self._add_static(name, shape, visual, center, orientation, sharp=True)

    def add_plane(self, name: str, point, normal, rgba=(0.85, 0.2, 0.2, 0.35), extent: float = 2.0) -> None:
        """A static half-space obstacle: the solid behind the plane through ``point`` (m)
        whose ``normal`` points to the free side.  Shown as a thin square of half width
        ``extent`` (m) just behind the plane, its face on it."""
        n = np.asarray(normal, dtype=float)
        if n.shape != (3,) or not np.all(np.isfinite(n)) or not np.any(n):
            raise ValueError(f"plane normal must be a nonzero 3-vector, got {normal!r}")
        n = n / np.linalg.norm(n)
        shape = self.client.createCollisionShape(pybullet.GEOM_PLANE, planeNormal=n.tolist())
        # The visual, a box of local z along n: rotated from z to n, its top on the plane.
        visual = self.client.createVisualShape(pybullet.GEOM_BOX, halfExtents=[extent, extent, 0.002],
                                               rgbaColor=rgba, visualFramePosition=(-0.002 * n).tolist(),
                                               visualFrameOrientation=_quaternion_z_to(n))
        self._add_static(name, shape, visual, point)

    def add_capsule(self, name: str, a, b, radius: float, rgba=(0.2, 0.4, 0.85, 0.7)) -> None:
        """A static capsule of ``radius`` (m) around the segment a-b (world, m): a probe for
        tests, not an obstacle (`clearances` ignores it).  Remove it with
        `remove_body`."""
        a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
        axis = b - a
        length = float(np.linalg.norm(axis))
        shape = self.client.createCollisionShape(pybullet.GEOM_CAPSULE, radius=float(radius), height=length)
        visual = self.client.createVisualShape(pybullet.GEOM_CAPSULE, radius=float(radius), length=length,
                                               rgbaColor=rgba)
        orientation = _quaternion_z_to(axis / length) if length > 0.0 else (0.0, 0.0, 0.0, 1.0)
        self._add_static(name, shape, visual, 0.5 * (a + b), orientation, obstacle=False)

    def remove_body(self, name: str) -> None:
        """Remove the body called ``name`` (an obstacle or a probe)."""
        self.client.removeBody(self.bodies.pop(name))
        if name in self.obstacles:
            self.obstacles.remove(name)

    def _add_shape(self, name: str, shape, rgba, obstacle: bool = True) -> None:
        """A static body of any shape kind (sphere, box, cylinder, plane, capsule)."""
        kind = getattr(shape, "kind", "sphere")
        if kind == "sphere":
            self.add_sphere(name, shape.center, shape.radius, rgba)
        elif kind == "box":
            self.add_box(name, shape.center, shape.size, shape.rpy, rgba)
        elif kind == "cylinder":
            self.add_cylinder(name, shape.center, shape.radius, shape.length, shape.rpy, rgba)
        elif kind == "plane":
            self.add_plane(name, shape.point, shape.normal)
        else:
            self.add_capsule(name, shape.a, shape.b, shape.radius, rgba)
        if not obstacle and name in self.obstacles:
            self.obstacles.remove(name)

    def set_obstacles(self, obstacles) -> None:
        """Replace every obstacle by the given sequence of `aubo_env.geometry.obstacles` shapes
        (Sphere, Box, Cylinder, HalfSpace, in any mix), named ``obstacle0``, ``obstacle1``..."""
        for name in self.obstacles:
            self.client.removeBody(self.bodies.pop(name))
        self.obstacles = []
        self.tables = set()
        for i, o in enumerate(obstacles):
            if getattr(o, "kind", "sphere") not in ("sphere", "box", "cylinder", "plane"):
                raise ValueError(f"obstacles[{i}] is not an obstacle shape: {o!r}")
            self._add_shape(f"obstacle{i}", o, (0.85, 0.2, 0.2, 0.7))
            if is_table(o):
                self.tables.add(f"obstacle{i}")

    def set_joint_angles(self, q, tool: bool = True) -> None:
        """Put the arm at joint angles ``q`` (rad, shape (6,)); the tool's bodies on its
        flange unless ``tool`` is False (a query of the arm alone needs no tool)."""
        robot, calls = self.bodies[ROBOT], self._calls
        calls.reset_joints(robot, _JOINTS, [[float(v)] for v in q[:NUM_JOINTS]])
        if self.tool_bodies and tool:
            # frame 6 (the flange) is PyBullet's link 5
            flange = calls.link_state(robot, NUM_LINKS - 2, computeForwardKinematics=True)[4:6]
            for name, position, orientation in self.tool_bodies:
                calls.place(self.bodies[name], *calls.multiply(*flange, position, orientation))

    # -- queries -------------------------------------------------------------------------
    def link_origins(self) -> np.ndarray:
        """World positions of frames 0..6 (m), shape (7, 3), from PyBullet's own kinematics."""
        robot = self.bodies[ROBOT]
        base, _ = self.client.getBasePositionAndOrientation(robot)
        states = self.client.getLinkStates(robot, list(range(NUM_JOINTS)), computeForwardKinematics=True)
        return np.array([base] + [s[4] for s in states])

    def closest_distance(self, body_a: str, body_b: str, link_a: int | None = None,
                         link_b: int | None = None, max_distance: float = UNLIMITED_REACH) -> float:
        """Signed distance (m, negative = penetration) between two bodies or links (-1 = base)."""
        kwargs = {}
        if link_a is not None:
            kwargs["linkIndexA"] = link_a
        if link_b is not None:
            kwargs["linkIndexB"] = link_b
        points = self.client.getClosestPoints(self.bodies[body_a], self.bodies[body_b],
                                              max_distance, **kwargs)
        return min((p[8] for p in points), default=np.inf)

    def link_distances(self, body_a: str, body_b: str, max_distance: float = UNLIMITED_REACH) -> dict:
        """Signed distance (m) of every pair of links (PyBullet's indices, -1 = base) of two
        bodies, ``{(link_a, link_b): distance}``, from one query: PyBullet returns each
        pair's closest points, the same as the pair's own query (one call instead of one per
        pair)."""
        out: dict[tuple[int, int], float] = {}
        for point in self.client.getClosestPoints(self.bodies[body_a], self.bodies[body_b], max_distance):
            key = (point[3], point[4])
            out[key] = min(out.get(key, np.inf), point[8])
        return out

    def _obstacle_distance(self, part: str, name: str, reach: float) -> float:
        """A part's distance to an obstacle body; against a table the arm stands on
        ([`is_table`][aubo_env.check.collision.is_table]), the robot's base link is left out."""
        if part == ROBOT and name in self.tables:
            links = self.link_distances(ROBOT, name, reach)
            return min((d for (a, _), d in links.items() if a >= 0), default=np.inf)
        return self.closest_distance(part, name, max_distance=reach)

    def link_frames(self) -> np.ndarray:
        """World poses (7, 4, 4) of frames 0..6 from PyBullet's own kinematics."""
        robot = self.bodies[ROBOT]
        out = np.tile(np.eye(4), (NUM_LINKS, 1, 1))
        position, orientation = self.client.getBasePositionAndOrientation(robot)
        states = [(position, orientation)] + [s[4:6] for s in self.client.getLinkStates(
            robot, list(range(NUM_LINKS - 1)), computeForwardKinematics=True)]
        for k, (p, o) in enumerate(states):
            out[k, :3, :3] = np.reshape(self.client.getMatrixFromQuaternion(o), (3, 3))
            out[k, :3, 3] = p
        return out

    def clearances(self, reach: float = UNLIMITED_REACH) -> np.ndarray:
        """Obstacle, floor and self clearance (m) of the current pose, as in
        `aubo_env.check.collision` (self: every non-adjacent pair of links,
        `NON_ADJACENT_LINK_PAIRS`, but those the envelope's capsules overlap at every pose,
        and the tool against links 0..4); 1e6 where there is nothing to measure, or nothing
        within ``reach`` (m: PyBullet's ``distance`` of its closest-points query; pairs
        farther apart than it are not measured)."""
        # PyBullet numbers links from -1 (base): link k of the model is k - 1.
        tool = [name for name, *_ in self.tool_bodies]
        parts = [ROBOT] + tool
        obstacle = min((self._obstacle_distance(part, name, reach)
                        for name in self.obstacles for part in parts), default=1.0e6)
        # Each body pair in one query, its link pairs picked from the answer.
        moving = range(1, NUM_LINKS - 1)  # the links off the base and shoulder
        floor = min([d for (a, _), d in self.link_distances(ROBOT, FLOOR, reach).items() if a in moving]
                    + [self.closest_distance(name, FLOOR, max_distance=reach) for name in tool])
        pairs = self.link_distances(ROBOT, ROBOT, reach)
        arm = [pairs.get((i - 1, j - 1), np.inf)
               for i, j in NON_ADJACENT_LINK_PAIRS if (i, j) not in self.envelope.overlapping]
        checked = {k - 1 for k in CHECKED_LINKS}
        held = [d for name in tool for (_, b), d in self.link_distances(name, ROBOT, reach).items()
                if b in checked]
        own = min(arm + held)
        return np.minimum(np.array([obstacle, floor, own]), 1.0e6)

    def probes(self) -> list[tuple[tuple, list[tuple[int, tuple, tuple]]]]:
        """The re-check's PyBullet queries, each ((body a, body b, link a, link b), channels):
        every query `clearances` makes, with the arm's own pairs a query each, and
        each query's answer split by the parts it measures.  A channel is (kind index into
        [`CLEARANCE_KINDS`][aubo_env.check.kinds.CLEARANCE_KINDS], part, (PyBullet link a, link b)):
        the part ``("link", k)`` (link k against an obstacle or the floor), ``("tool",)``,
        ``("pair", i, j)`` (links i < j) or ``("tool", k)`` (the tool against link k).  The
        smallest channel of each kind over every query is `clearances`' value."""
        tool = [name for name, *_ in self.tool_bodies]
        out = []
        for name in self.obstacles:  # a table the base stands on leaves the base out
            first = 1 if name in self.tables else 0
            out.append(((ROBOT, name, None, None),
                        [(0, ("link", k), (k - 1, -1)) for k in range(first, NUM_LINKS)]))
            out += [((part, name, None, None), [(0, ("tool",), (-1, -1))]) for part in tool]
        out.append(((ROBOT, FLOOR, None, None), [(1, ("link", k), (k - 1, -1)) for k in range(2, NUM_LINKS)]))
        out += [((part, FLOOR, None, None), [(1, ("tool",), (-1, -1))]) for part in tool]
        out += [((ROBOT, ROBOT, i - 1, j - 1), [(2, ("pair", i, j), (i - 1, j - 1))])
                for i, j in NON_ADJACENT_LINK_PAIRS if (i, j) not in self.envelope.overlapping]
        out += [((part, ROBOT, None, None), [(2, ("tool", k), (-1, k - 1)) for k in CHECKED_LINKS])
                for part in tool]
        return out

    def probe(self, query: tuple, channels: list, reach: float = UNLIMITED_REACH) -> np.ndarray:
        """One of `probes`' queries at the current pose: its channels' clearances (m;
        1e6 where nothing is within ``reach``)."""
        return self.prober(query, channels, reach)()

    def prober(self, query: tuple, channels: list, reach: float = UNLIMITED_REACH):
        """`probe` of this query as a function of no arguments, to call at pose after pose:
        its bodies, links and channels looked up once."""
        body_a, body_b, link_a, link_b = query
        a, b, closest = self.bodies[body_a], self.bodies[body_b], self._calls.closest
        kwargs = {} if link_a is None else {"linkIndexA": link_a, "linkIndexB": link_b}
        index = {key: n for n, (_, _, key) in enumerate(channels)}
        size = len(channels)

        def ask() -> np.ndarray:
            values = np.full(size, 1.0e6)
            for point in closest(a, b, reach, **kwargs):
                n = index.get((point[3], point[4]))
                if n is not None and point[8] < values[n]:
                    values[n] = point[8]
            return values

        return ask

    # -- rendering -----------------------------------------------------------------------
    def render(self, width: int = 480, height: int = 360, target=(0.2, 0.3, 0.35),
               distance: float = 1.9, yaw: float = 35.0, pitch: float = -25.0) -> np.ndarray:
        """An RGB image (height, width, 3) uint8 from the headless TinyRenderer."""
        return self.render_layers(width, height, target, distance, yaw, pitch)[0]

    def render_layers(self, width: int = 480, height: int = 360, target=(0.2, 0.3, 0.35),
                      distance: float = 1.9, yaw: float = 35.0, pitch: float = -25.0
                      ) -> tuple[np.ndarray, np.ndarray]:
        """The RGB image of `render` and where the arm and its tool are in it
        (height, width) bool, from the renderer's segmentation mask."""
        view = self.client.computeViewMatrixFromYawPitchRoll(list(target), distance, yaw, pitch, 0.0, 2)
        projection = self.client.computeProjectionMatrixFOV(50.0, width / height, 0.05, 10.0)
        _, _, rgba, _, segmentation = self.client.getCameraImage(width, height, view, projection,
                                                                 renderer=pybullet.ER_TINY_RENDERER)
        rgb = np.asarray(rgba, dtype=np.uint8).reshape(height, width, 4)[:, :, :3].copy()
        arm = [self.bodies[ROBOT]] + [self.bodies[name] for name, _, _ in self.tool_bodies]
        return rgb, np.isin(np.asarray(segmentation).reshape(height, width), arm)

    def serves(self, envelope: Envelope, tool, floor_z: float) -> bool:
        """Whether this scene holds the arm ``envelope``, ``tool`` and floor height ``floor_z`` (m)."""
        return self.envelope == envelope and self.tool == tool and self.floor_z == float(floor_z)

    def hand_over(self) -> BulletScene:
        """A new scene object that owns this one's client and bodies, one more use counted;
        this one is left without a client, as if closed."""
        handed = object.__new__(BulletScene)
        handed.__dict__.update(self.__dict__)
        handed.bodies, handed.obstacles = dict(self.bodies), list(self.obstacles)
        handed.uses = self.uses + 1
        self.client = self._calls = None
        return handed

    def close(self) -> None:
        """Disconnect the client; safe to call twice."""
        client, self.client, self._calls = getattr(self, "client", None), None, None
        if client is not None:
            try:
                client.disconnect()
            except pybullet.error:
                pass
