"""Planning tasks: start and goal configurations, spherical obstacles, link radius, limits.

A scenario loads from and saves to JSON or YAML::

    {"start_deg": [...6], "goal_deg": [...6],          # or "start"/"goal" in radians
     "obstacles": [{"center": [0.3, 0.7, 0.2], "radius": 0.1}],   # metres
     "link_radius": 0.05,                                # optional, metres
     "limits": {"position": [...], "velocity": [...], "acceleration": [...]}}  # optional

Every value is validated on construction; a bad one raises ``ValueError`` naming it.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .collision import CLEARANCE_KINDS, Sphere, configuration_clearances
from .files import atomic_write_text
from .robot import JointLimits, forward_kinematics
from .trajectory import direct_cubic

#: The paper scenario's start and goal (deg).  The arm reaches low and forward on one
#: side of the obstacle and must get to the same low reach on the other side: the direct
#: base sweep drives the forearm through the sphere, so the arm has to lift or fold to pass,
#: and that detour -- not a swerve of an idle joint -- sets the motion time.
PAPER_START_DEG = (45.0, -90.0, -15.0, 50.0, 60.0, 15.0)
PAPER_GOAL_DEG = (90.0, -90.0, 0.0, 60.0, 70.0, 20.0)


@dataclass(frozen=True)
class Scenario:
    """A planning task.  Angles in radians, lengths in metres."""

    start: np.ndarray
    goal: np.ndarray
    obstacles: tuple[Sphere, ...] = ()
    link_radius: float = 0.05
    limits: JointLimits = field(default_factory=JointLimits)
    name: str = "custom"

    def __post_init__(self) -> None:
        obstacles = tuple(o if isinstance(o, Sphere) else Sphere(**o) for o in self.obstacles)
        object.__setattr__(self, "obstacles", obstacles)
        if not isinstance(self.limits, JointLimits):
            object.__setattr__(self, "limits", JointLimits(**self.limits))
        radius = float(self.link_radius)
        if not np.isfinite(radius) or radius <= 0:
            raise ValueError(f"link_radius must be a positive number of metres, got {self.link_radius}")
        object.__setattr__(self, "link_radius", radius)
        for name in ("start", "goal"):
            q = np.array(getattr(self, name), dtype=float)
            if q.shape != (6,):
                raise ValueError(f"{name} must have shape (6,), got {q.shape}")
            if not np.all(np.isfinite(q)):
                raise ValueError(f"{name} must be finite, got {q.tolist()}")
            outside = np.abs(q) > self.limits.position
            if outside.any():
                j = int(np.argmax(outside))
                raise ValueError(
                    f"{name}[{j}] = {q[j]:.4f} rad is outside the joint limit "
                    f"+-{self.limits.position[j]:.4f} rad"
                )
            clearance = configuration_clearances(q, obstacles, radius)
            if clearance.min() < 0:
                kind = CLEARANCE_KINDS[int(np.argmin(clearance))]
                raise ValueError(
                    f"{name} {np.round(q, 4).tolist()} is in collision ({kind} clearance "
                    f"{clearance.min():.4f} m)"
                )
            q.setflags(write=False)
            object.__setattr__(self, name, q)

    def to_dict(self) -> dict:
        return {
            "name": self.name,
            "start": self.start.tolist(),
            "goal": self.goal.tolist(),
            "obstacles": [o.to_dict() for o in self.obstacles],
            "link_radius": self.link_radius,
            "limits": self.limits.to_dict(),
        }

    @classmethod
    def from_dict(cls, data: dict) -> Scenario:
        data = dict(data)
        for name in ("start", "goal"):
            if f"{name}_deg" in data:
                if name in data:
                    raise ValueError(f"give {name} or {name}_deg, not both")
                data[name] = np.deg2rad(np.asarray(data.pop(f"{name}_deg"), dtype=float))
            if name not in data:
                raise ValueError(f"scenario needs {name!r} (radians) or {name + '_deg'!r}")
        known = {"name", "start", "goal", "obstacles", "link_radius", "limits"}
        unknown = set(data) - known
        if unknown:
            raise ValueError(f"unknown scenario keys: {sorted(unknown)}")
        obstacles = data.get("obstacles", [])
        if not isinstance(obstacles, list):
            raise ValueError(f"obstacles must be a list of {{center, radius}}, got {obstacles!r}")
        data["obstacles"] = tuple(Sphere(**o) for o in obstacles)
        return cls(**data)

    @classmethod
    def load(cls, path: str | Path) -> Scenario:
        """Read a scenario from a ``.json`` or ``.yaml``/``.yml`` file."""
        path = Path(path)
        text = path.read_text()
        if path.suffix.lower() in (".yaml", ".yml"):
            import yaml

            data = yaml.safe_load(text)
        else:
            data = json.loads(text)
        if not isinstance(data, dict):
            raise ValueError(f"{path}: a scenario file must hold a mapping, got {type(data).__name__}")
        data.setdefault("name", path.stem)
        return cls.from_dict(data)

    def save(self, path: str | Path) -> None:
        """Write the scenario as JSON or YAML (by suffix), atomically."""
        path = Path(path)
        if path.suffix.lower() in (".yaml", ".yml"):
            import yaml

            text = yaml.safe_dump(self.to_dict(), sort_keys=False)
        else:
            text = json.dumps(self.to_dict(), indent=2)
        atomic_write_text(path, text)


def as_scenario(scenario: Scenario | str | Path | dict | None) -> Scenario:
    """A scenario object from an object, a file path, a mapping, or ``None`` (the paper's)."""
    if scenario is None:
        return paper_scenario()
    if isinstance(scenario, Scenario):
        return scenario
    if isinstance(scenario, dict):
        return Scenario.from_dict(scenario)
    if isinstance(scenario, (str, Path)):
        return Scenario.load(scenario)
    raise ValueError(f"scenario must be a Scenario, a mapping or a file path, got {scenario!r}")


def paper_scenario() -> Scenario:
    """The seed's obstacle, O = (0.30, 0.70, 0.20) m, R_o = 0.10 m, link radius 0.05 m.

    The seed's start and goal are both all-zero (a typo); ours are
    :data:`PAPER_START_DEG` and :data:`PAPER_GOAL_DEG`.
    """
    return Scenario(
        start=np.deg2rad(PAPER_START_DEG),
        goal=np.deg2rad(PAPER_GOAL_DEG),
        obstacles=(Sphere((0.30, 0.70, 0.20), 0.10),),
        link_radius=0.05,
        name="paper",
    )


def random_scenario(rng: np.random.Generator, max_obstacles: int = 3,
                    start_clearance: float = 0.05) -> Scenario:
    """A valid random task: 1 to ``max_obstacles`` spheres, start and goal clear of them by
    ``start_clearance`` (m) and clear of the floor and themselves.

    Half of the obstacles are placed on the direct motion's path (so that avoidance is
    exercised), the others anywhere in the arm's reach.
    """
    limits = JointLimits()
    span = np.deg2rad([170.0, 100.0, 150.0, 170.0, 170.0, 170.0])
    while True:
        start = rng.uniform(-span, span)
        goal = rng.uniform(-span, span)
        count = int(rng.integers(1, max_obstacles + 1))
        path = direct_cubic(start, goal, limits.velocity, limits.acceleration)
        spheres = []
        for i in range(count):
            radius = float(rng.uniform(0.05, 0.15))
            if i % 2 == 0:
                q, _, _ = path.sample([rng.uniform(0.3, 0.7) * path.duration])
                points = forward_kinematics(q[0])[2:]
                k = int(rng.integers(0, len(points) - 1))
                center = points[k] + rng.uniform(0.2, 0.8) * (points[k + 1] - points[k])
            else:
                center = np.array([*rng.uniform(-0.8, 0.8, 2), rng.uniform(0.1, 0.9)])
            spheres.append(Sphere(tuple(center), radius))
        ends = configuration_clearances(np.stack([start, goal]), spheres, 0.05)
        if ends[:, 0].min() >= start_clearance and ends[:, 1:].min() >= 0.0:
            return Scenario(start, goal, tuple(spheres), 0.05, limits, name="random")
