"""A per-process pool of built :class:`MujocoArm` objects: a process that runs many arm scenarios (a sweep
worker, `vsredund check`) compiles each scene and makes its GL contexts once, not once per run.

:func:`lease` hands out an idle arm of the same signature — every argument of the build and the robot's files
with their modification times — after :meth:`MujocoArm.reset` (the state of a fresh build), or builds one;
:func:`give_back_when_collected` returns it when its owner (the plant of one run) is garbage collected, so a
leased arm is never shared by two live runs. Arms are kept per thread too: a GL context is current in one
thread at a time. The pooled arms' GL contexts are freed at exit, before MuJoCo's EGL display is terminated
(both are atexit hooks, run last-registered first: ours is registered on the first return, after the display's,
which is registered when the first GL context is made).
Measured (`vsredund.bench.bench_arm_reuse`: a worker's batch of 8 rendered panda-case3e runs of 50 iterations,
2-core machine under load): 445–453 ms a run when each builds its arm, 217–299 ms with the pool, i.e.
150–230 ms saved a run (the scene's compilation, the GL context, MuJoCo's render context and scene).
"""

from __future__ import annotations

import atexit
import threading
import weakref
from collections.abc import Hashable, Sequence
from dataclasses import fields

import numpy as np

from vsredund.robot.description import RobotDescription
from vsredund.sim.mujoco.scene import ObstacleGeom
from vsredund.sim.mujoco.simulator import MujocoArm

__all__ = ["clear", "give_back_when_collected", "lease"]

_lock = threading.Lock()
_idle: dict[Hashable, list[MujocoArm]] = {}
_signature_of: dict[int, Hashable] = {}  # id(arm) -> its pool key, while leased
_exit_hook: list[bool] = []  # one entry once clear() is registered with atexit


def _value(value: object) -> Hashable:
    if isinstance(value, np.ndarray):
        return (value.shape, str(value.dtype), value.tobytes())
    if isinstance(value, tuple | list):
        return tuple(_value(v) for v in value)
    return value  # type: ignore[return-value]  # str, Path, float, None: hashable


def _signature(
    description: RobotDescription, offscreen_samples: int | None, obstacles: Sequence[ObstacleGeom]
) -> Hashable:
    """What makes two builds the same arm: the description's fields, the files it compiles (a file edited
    since makes another arm), the build arguments, and the calling thread."""
    files = (description.source, description.urdf_path, description.scene_path)
    return (
        tuple(_value(getattr(description, f.name)) for f in fields(description)),
        tuple(path.stat().st_mtime_ns for path in files),
        offscreen_samples,
        tuple(tuple(_value(getattr(o, f.name)) for f in fields(o)) for o in obstacles),
        threading.get_ident(),
    )


def lease(
    description: RobotDescription, *, offscreen_samples: int | None = None, obstacles: Sequence[ObstacleGeom] = ()
) -> MujocoArm:
    """An arm equal to ``MujocoArm(description, offscreen_samples=..., obstacles=...)`` just built: an idle
    one of the pool, reset, or a new one. It is the caller's until :func:`give_back_when_collected`'s owner
    is collected."""
    key = _signature(description, offscreen_samples, obstacles)
    with _lock:
        idle = _idle.get(key)
        arm = idle.pop() if idle else None
    if arm is None:
        arm = MujocoArm(description, offscreen_samples=offscreen_samples, obstacles=obstacles)
    else:
        arm.reset()
    with _lock:
        _signature_of[id(arm)] = key
    return arm


def give_back_when_collected(owner: object, arm: MujocoArm) -> None:
    """Return ``arm`` (leased) to the pool when ``owner`` — the object holding it for one run — is collected."""
    finalizer = weakref.finalize(owner, _give_back, arm)
    finalizer.atexit = False  # at exit the pool is being closed: nothing to return


def _give_back(arm: MujocoArm) -> None:
    with _lock:
        key = _signature_of.pop(id(arm), None)
        if key is not None:
            _idle.setdefault(key, []).append(arm)
        if not _exit_hook:
            atexit.register(clear)
            _exit_hook.append(True)


def clear() -> None:
    """Free the idle arms' GL contexts and forget them (at exit, and for tests that want fresh builds)."""
    with _lock:
        arms = [arm for idle in _idle.values() for arm in idle]
        _idle.clear()
    for arm in arms:
        arm.close()
