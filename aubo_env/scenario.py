"""Planning tasks: start and goal configurations, spherical obstacles, link radius, limits.

A scenario loads from and saves to JSON or YAML::

    {"start_deg": [...6], "goal_deg": [...6],          # or "start"/"goal" in radians
     "obstacles": [{"center": [0.3, 0.7, 0.2], "radius": 0.1}],   # metres
     "link_radius": 0.05,                                # optional, metres
     "limits": {"position": [...], "velocity": [...], "acceleration": [...]}}  # optional

Every value is validated on construction; a bad one raises ``ValueError`` naming it (and,
from :meth:`Scenario.load`, the file): unknown keys at every level, values that are not
numbers, NaN or infinity, start equal to goal.  Degrees under ``start``/``goal`` get a hint
at ``start_deg``/``goal_deg``; values under ``*_deg`` that all lie within +-pi (radians,
most likely) raise a :class:`UserWarning`.
"""

from __future__ import annotations

import difflib
import json
import numbers
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .collision import CLEARANCE_KINDS, MAX_LINK_RADIUS, Sphere, configuration_clearances
from .files import atomic_write_text, read_mapping
from .robot import JointLimits, forward_kinematics
from .trajectory import direct_cubic

#: The paper scenario's start and goal (deg).  The arm reaches low and forward on one
#: side of the obstacle and must get to the same low reach on the other side: the direct
#: base sweep drives the forearm through the sphere, so the arm has to lift or fold to pass,
#: and that detour -- not a swerve of an idle joint -- sets the motion time.
PAPER_START_DEG = (45.0, -90.0, -15.0, 50.0, 60.0, 15.0)
PAPER_GOAL_DEG = (90.0, -90.0, 0.0, 60.0, 70.0, 20.0)

#: The keys a scenario mapping may hold, at each level.
SCENARIO_KEYS = ("name", "start", "goal", "start_deg", "goal_deg", "obstacles", "link_radius", "limits")
OBSTACLE_KEYS = ("center", "radius")
LIMIT_KEYS = ("position", "velocity", "acceleration")


def _check_keys(data: dict, known: tuple[str, ...], where: str) -> None:
    """ValueError for keys of ``data`` not in ``known``, with the nearest known key as a hint."""
    unknown = [k for k in data if k not in known]
    if not unknown:
        return
    hints = []
    for key in unknown:
        close = difflib.get_close_matches(str(key), known, n=1)
        hints.append(f"{key!r} (did you mean {close[0]!r}?)" if close else repr(key))
    label = "unknown scenario keys" if where == "scenario" else f"unknown keys in {where}"
    raise ValueError(f"{label}: {', '.join(hints)}; the known keys are {', '.join(known)}")


def _is_number(x) -> bool:
    return isinstance(x, (numbers.Real, np.number)) and not isinstance(x, (bool, np.bool_))


def _numbers(value, key: str) -> np.ndarray:
    """``value`` (a number or a nested list of numbers) as a float array; ValueError naming
    ``key`` and the value for anything else (strings, null, booleans, NaN, infinity)."""
    if isinstance(value, np.ndarray) and value.dtype.kind in "iuf":
        array = value.astype(float)
    else:
        stack, ok = [value], True
        while stack and ok:
            item = stack.pop()
            if isinstance(item, (list, tuple, np.ndarray)):
                stack.extend(item)
            else:
                ok = _is_number(item)
        if not ok:
            what = "numbers" if isinstance(value, (list, tuple)) else "a number"
            raise ValueError(f"{key} must be {what}, got {value!r}")
        array = np.asarray(value, dtype=float)
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{key} must be finite numbers, got {value!r}")
    return array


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
        if radius >= MAX_LINK_RADIUS:
            # The base column and links 2..4 are 12.15 cm apart at every pose: wider
            # capsules would touch everywhere, and the self check leaves that pair out.
            raise ValueError(f"link_radius must be below {MAX_LINK_RADIUS} m (half the 12.15 cm between "
                             f"the base column and the arm's plane), got {radius}")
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
                    f"+-{self.limits.position[j]:.4f} rad (degrees? give them as {name}_deg)"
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
        if np.array_equal(self.start, self.goal):
            raise ValueError(f"start equals goal: nothing to plan (both "
                             f"{np.round(self.start, 4).tolist()} rad)")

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
        """A scenario from a mapping (the file format above); every key and value is checked."""
        if not isinstance(data, dict):
            raise ValueError(f"a scenario must be a mapping, got {type(data).__name__}")
        _check_keys(data, SCENARIO_KEYS, "scenario")
        data = dict(data)
        limits = data.get("limits", {})
        if isinstance(limits, JointLimits):
            pass
        elif isinstance(limits, dict):
            _check_keys(limits, LIMIT_KEYS, "limits")
            limits = JointLimits(**{k: _numbers(v, f"limits.{k}") for k, v in limits.items()})
        else:
            raise ValueError(f"limits must be a mapping of {', '.join(LIMIT_KEYS)}, got {limits!r}")
        data["limits"] = limits
        for name in ("start", "goal"):
            if f"{name}_deg" in data:
                if name in data:
                    raise ValueError(f"give {name} or {name}_deg, not both")
                deg = _numbers(data.pop(f"{name}_deg"), f"{name}_deg")
                if deg.shape != (6,):
                    raise ValueError(f"{name}_deg must be 6 angles, got shape {deg.shape}")
                outside = np.abs(deg) > np.rad2deg(limits.position)
                if outside.any():
                    j = int(np.argmax(outside))
                    raise ValueError(f"{name}_deg[{j}] = {deg[j]:g} deg is outside the joint limit "
                                     f"+-{np.rad2deg(limits.position[j]):.4g} deg")
                if np.all(np.abs(deg) <= np.pi) and np.any(deg != 0):
                    warnings.warn(f"{name}_deg = {deg.tolist()}: every value is within +-pi, as radians "
                                  f"would be; they are read as degrees (at most {np.abs(deg).max():g} deg). "
                                  f"Give radians as {name}: instead", UserWarning, stacklevel=3)
                data[name] = np.deg2rad(deg)
            elif name in data:
                data[name] = _numbers(data[name], name)
            else:
                raise ValueError(f"scenario needs {name!r} (radians) or {name + '_deg'!r}")
        if "link_radius" in data:
            radius = _numbers(data["link_radius"], "link_radius")
            if radius.shape != ():
                raise ValueError(f"link_radius must be one number (m), got {data['link_radius']!r}")
            data["link_radius"] = float(radius)
        if "name" in data and not isinstance(data["name"], str):
            raise ValueError(f"name must be a string, got {data['name']!r}")
        obstacles = data.get("obstacles", [])
        if obstacles is None:
            obstacles = []
        if not isinstance(obstacles, (list, tuple)):
            raise ValueError(f"obstacles must be a list of {{center, radius}}, got {obstacles!r}")
        spheres = []
        for i, o in enumerate(obstacles):
            if isinstance(o, Sphere):
                spheres.append(o)
                continue
            where = f"obstacles[{i}]"
            if not isinstance(o, dict):
                raise ValueError(f"{where} must be a mapping {{center: [x, y, z], radius: r}}, got {o!r}")
            _check_keys(o, OBSTACLE_KEYS, where)
            missing = [k for k in OBSTACLE_KEYS if k not in o]
            if missing:
                raise ValueError(f"{where} needs {' and '.join(missing)} (m), got {o!r}")
            center = _numbers(o["center"], f"{where}.center")
            radius = _numbers(o["radius"], f"{where}.radius")
            if radius.shape != ():
                raise ValueError(f"{where}.radius must be one number (m), got {o['radius']!r}")
            try:
                spheres.append(Sphere(tuple(center) if center.ndim == 1 else center, float(radius)))
            except ValueError as error:
                raise ValueError(f"{where}: {error}") from None
        data["obstacles"] = tuple(spheres)
        return cls(**data)

    @classmethod
    def load(cls, path: str | Path) -> Scenario:
        """Read a scenario from a ``.json`` or ``.yaml``/``.yml`` file.  Every problem (a
        missing or unreadable file, malformed JSON or YAML, a bad key or value) raises a
        one-line ``ValueError`` (``FileNotFoundError`` for a missing file) naming the file."""
        path = Path(path)
        data = read_mapping(path, "scenario")
        data.setdefault("name", path.stem)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                scenario = cls.from_dict(data)
            except ValueError as error:
                raise ValueError(f"{path}: {error}") from None
        for warning in caught:  # the same warnings, naming the file
            warnings.warn(f"{path}: {warning.message}", warning.category, stacklevel=2)
        return scenario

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
