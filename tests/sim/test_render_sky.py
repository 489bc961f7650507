"""The wrist render leaves out the skybox only where the floor hides it: the image is then pixel-identical
to MuJoCo's own Renderer drawing everything (skybox included), at every configuration tried."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco
import numpy as np
import pytest

from vsredund.robot import ArmKinematics
from vsredund.sim.mujoco import MujocoArm
from vsredund.sim.mujoco.render import floor_hides_sky

FOVY_DEG, WIDTH, HEIGHT = 60.0, 320, 240
MSAA = 4  # the default antialiasing: the case the skip is for


def _reference(arm: MujocoArm, renderer: mujoco.Renderer, *, sky: bool) -> np.ndarray:
    """MuJoCo's Renderer on the same model and state, shadows and reflections off as in the fast setting."""
    renderer.update_scene(arm.data, camera="wrist")
    flags = renderer.scene.flags
    flags[mujoco.mjtRndFlag.mjRND_SHADOW] = flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = False
    flags[mujoco.mjtRndFlag.mjRND_SKYBOX] = sky
    return renderer.render()


@pytest.mark.parametrize("robot", ["panda", "ur5"])
def test_wrist_images_equal_a_full_render_with_and_without_visible_sky(robot: str) -> None:
    arm = MujocoArm(robot, offscreen_samples=MSAA)
    kin = ArmKinematics(arm.description)
    arm.render_wrist(FOVY_DEG, WIDTH, HEIGHT)  # sets the fovy and the off-screen size the reference uses
    reference = mujoco.Renderer(arm.model, height=HEIGHT, width=WIDTH)
    rng = np.random.default_rng(3)
    hidden = sky_seen = 0
    # near home (the camera over the board: the sky hidden) and anywhere in the joint range (often the sky)
    configurations = [kin.q_home + rng.normal(scale=0.15, size=kin.n) for _ in range(8)]
    configurations += [kin.random_configuration(rng) for _ in range(12)]
    for q in configurations:
        arm.set_q(np.clip(q, kin.q_min, kin.q_max))
        image = arm.render_wrist(FOVY_DEG, WIDTH, HEIGHT)
        full = _reference(arm, reference, sky=True)
        np.testing.assert_array_equal(image, full)
        if floor_hides_sky(arm.model, arm.data, arm.renderer.wrist_camera_id, WIDTH / HEIGHT):
            hidden += 1
        else:
            sky_seen += bool(np.any(_reference(arm, reference, sky=False) != full))
    reference.close()
    arm.close()
    # both cases were exercised: views the skip applies to, and views where the sky really shows
    assert hidden >= 4 and sky_seen >= 1


def test_a_view_beyond_the_floor_edge_keeps_the_sky() -> None:
    """Looking at the horizon, or down at a floor too small for the view, the sky is not hidden."""
    arm = MujocoArm("panda")
    floor = mujoco.mj_name2id(arm.model, mujoco.mjtObj.mjOBJ_GEOM, "floor")
    camera = arm.renderer.wrist_camera_id
    assert floor_hides_sky(arm.model, arm.data, camera, 4 / 3)  # home: the camera looks down at the board
    full_size = arm.model.geom_size[floor].copy()
    arm.model.geom_size[floor, :2] = 0.05  # a 10 cm floor cannot fill a view from tens of cm away
    assert not floor_hides_sky(arm.model, arm.data, camera, 4 / 3)
    arm.model.geom_size[floor] = full_size
    assert not floor_hides_sky(arm.model, arm.data, camera, 40.0)  # a very wide view reaches past the edge
    arm.close()
