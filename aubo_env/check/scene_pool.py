"""PyBullet scenes kept for the next env of the same arm, tool and floor.

A planner builds one env a plan, and its PyBullet scene cost 60 ms of CPU to make
(connect a client, build and load the arm's URDF, add the tool's bodies): a fifth of a
fast-path plan, more than its re-check.  So a closed env's scene is kept here, and the
next env of the same arm, tool and floor takes it and sets its own obstacles: PyBullet
answers the same queries in it as in a new one (``tests/check/test_scene_pool.py``).

* Only a headless scene holding nothing but the arm, its floor, its tool and its obstacles
  is kept (not a GUI one, not one with a probe body added), at most `MAX_KEPT` of them.
* A kept scene is handed on as a new object: the closed env's reference is left without a
  client, so it fails as a closed scene does rather than read another env's world.
* PyBullet keeps every collision shape of a removed obstacle until the client
  disconnects, so a scene is made anew after `MAX_USES` envs.
* A forked child process starts with no kept scenes (it does not share its parent's).
"""

from __future__ import annotations

import atexit
import os
import threading

from aubo_env.check.sim import FLOOR, ROBOT, BulletScene
from aubo_env.geometry.envelope import Envelope, envelope_for

#: Scenes kept at most (each a few MB); the oldest goes first.
MAX_KEPT = 4
#: Envs a scene serves before it is made anew (its removed obstacles' shapes freed).
MAX_USES = 256

_kept: list[BulletScene] = []
_lock = threading.Lock()
_pid = os.getpid()


def take_scene(envelope, tool, floor_z: float) -> BulletScene:
    """A headless scene of this arm ``envelope``, ``tool`` and floor height ``floor_z`` (m):
    a kept one when there is one, else a new one.  Its obstacles are the last user's: set
    them (`BulletScene.set_obstacles`)."""
    envelope = envelope if isinstance(envelope, Envelope) else envelope_for(envelope)
    with _lock:
        _forget_after_fork()
        for i, scene in enumerate(_kept):
            if scene.serves(envelope, tool, floor_z):
                return _kept.pop(i)
    return BulletScene(envelope, tool, floor_z=floor_z)


def give_scene(scene: BulletScene) -> None:
    """Keep ``scene`` for a later `take_scene` when it can serve one, else close it; either
    way ``scene`` itself is left closed."""
    if not _reusable(scene):
        scene.close()
        return
    handed = scene.hand_over()
    with _lock:
        _forget_after_fork()
        _kept.append(handed)
        while len(_kept) > MAX_KEPT:
            _kept.pop(0).close()


def kept_scenes() -> int:
    """How many scenes are kept now."""
    return len(_kept)


def clear() -> None:
    """Close every kept scene."""
    with _lock:
        while _kept:
            _kept.pop().close()


atexit.register(clear)


def _reusable(scene: BulletScene) -> bool:
    if scene.client is None or scene.gui or scene.uses >= MAX_USES:
        return False
    expected = {ROBOT, FLOOR, *scene.obstacles, *(name for name, *_ in scene.tool_bodies)}
    return set(scene.bodies) == expected


def _forget_after_fork() -> None:
    """In a forked child the kept clients are the parent's copies: dropped, not used."""
    global _pid
    if os.getpid() != _pid:
        _kept.clear()
        _pid = os.getpid()
