"""The MuJoCo arms: scene spec (scene.py), the object owning model and state (simulator.py), off-screen
rendering (render.py; the PNG views of `vsredund render`, views.py) and link meshes for 3-D views
(link_meshes.py). The only package of vsredund that imports mujoco; callers get plain arrays.

Importing this package first sets MUJOCO_GL=egl unless already set: mujoco picks its GL backend when first
imported, and EGL is the one that works headless (CI, no display). Every submodule import runs this first.
"""

import os

os.environ.setdefault("MUJOCO_GL", "egl")

from vsredund.sim.mujoco.render import RenderError
from vsredund.sim.mujoco.scene import ROBOT_PREFIX
from vsredund.sim.mujoco.simulator import MujocoArm, StepResult
from vsredund.sim.mujoco.views import render_views

__all__ = ["ROBOT_PREFIX", "MujocoArm", "RenderError", "StepResult", "render_views"]
