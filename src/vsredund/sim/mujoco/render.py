"""Off-screen rendering of an arm's scene: the wrist camera and the outside view (PNGs of both: views.py).

Images are uint8 RGB, H×W×3, row 0 at the top (MuJoCo's Renderer already flips OpenGL's bottom-up rows).
Intrinsics follow MuJoCo: ``fovy_deg`` spans the full image height, square pixels, principal point at the
image centre — f = (H/2)/tan(fovy/2) px, (cx, cy) = ((W−1)/2, (H−1)/2) in pixel-centre coordinates (see
vsredund.vision.camera). The default fast setting (no shadows, reflections or multisampling: scene.xml's)
renders a 640×480 frame in a few ms on a software rasteriser; ``pretty=True`` turns them on, for figures.

Two things make the fast wrist render cheaper without changing a pixel (measured in
``python -m vsredund.bench``, see the docs' *Rendered images*): each GL context's off-screen buffer is the
size of the images it renders (not scene.xml's ``offwidth``/``offheight``: a 1280×960 buffer behind a 640×480
image made the 4× multisample render ~1.4× slower), and the skybox — a textured cylinder around the
camera, the most expensive thing in the frame on the software rasteriser, ~60 % of a 4×-multisampled
640×480 render — is not drawn when an opaque floor plane covers the whole view, since it would be hidden
behind the floor at every sample (:func:`floor_hides_sky`).
"""

from __future__ import annotations

import mujoco
import numpy as np
from numpy.typing import NDArray

from vsredund.errors import VsredundError

__all__ = ["ArmRenderer", "RenderError", "floor_hides_sky"]

_SHADOW_SIZE_PRETTY = 4096
_MULTISAMPLES_PRETTY = 4
# MuJoCo draws the skybox at 0.7 × the far clipping distance (skyboxdst in render_gl3.c): a floor hit nearer
# than this is in front of it.
_SKYBOX_DISTANCE_PER_FAR = 0.7
# The view's corner rays must meet the floor this far inside its edges: a margin for the rasteriser's
# rounding, far above it (1 mm) and far below any floor's size.
_FLOOR_MARGIN_M = 1e-3


class RenderError(VsredundError):
    """No off-screen OpenGL context: MuJoCo was imported with a GL backend that cannot run headless."""


class ArmRenderer:
    """Renders the wrist and outside cameras of one compiled scene from the state of one MjData.

    The render settings are applied to the model here, once, before any GL context exists: ``pretty``
    turns on shadows, reflections and 4× multisampling; ``offscreen_samples`` (multisamples of the
    off-screen buffer) overrides the multisampling either way, None keeping scene.xml's (or pretty's).
    One GL context per image size, made on first use and reused, its off-screen buffer of that size.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        *,
        wrist_camera_id: int,
        outside_camera_id: int,
        pretty: bool = False,
        offscreen_samples: int | None = None,
    ) -> None:
        if offscreen_samples is not None and offscreen_samples < 0:
            raise ValueError(f"offscreen_samples must be a non-negative integer, got {offscreen_samples!r}")
        self.model, self.data = model, data
        self.wrist_camera_id, self.outside_camera_id = wrist_camera_id, outside_camera_id
        self.pretty = pretty
        if pretty:
            model.vis.quality.shadowsize = _SHADOW_SIZE_PRETTY
            model.vis.quality.offsamples = _MULTISAMPLES_PRETTY
        if offscreen_samples is not None:
            model.vis.quality.offsamples = int(offscreen_samples)
        self._contexts: dict[tuple[int, int], mujoco.Renderer] = {}

    def _context(self, width: int, height: int) -> mujoco.Renderer:
        """The Renderer (GL context + framebuffer) of this image size, created on first use and reused."""
        key = (int(width), int(height))
        renderer = self._contexts.get(key)
        if renderer is None:
            # MuJoCo sizes the context's off-screen buffer from the model when the context is made: the image's
            # size, not scene.xml's bound (a larger buffer renders the same pixels more slowly)
            vis = self.model.vis.global_
            vis.offwidth, vis.offheight = key
            try:
                renderer = mujoco.Renderer(self.model, height=key[1], width=key[0])
            except mujoco.FatalError as exc:
                raise RenderError(
                    f"cannot create an off-screen OpenGL context ({exc}). This happens when mujoco was "
                    "imported, with MUJOCO_GL unset, before vsredund.sim.mujoco: set MUJOCO_GL=egl in "
                    "the environment, or import vsredund.sim.mujoco first"
                ) from exc
            flags = renderer.scene.flags
            flags[mujoco.mjtRndFlag.mjRND_SHADOW] = self.pretty
            flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = self.pretty
            self._contexts[key] = renderer
        return renderer

    def prepare(self, width: int, height: int) -> None:
        """Make the GL context of this image size now (a few hundred ms on the software rasteriser), e.g. when
        a loop is built, so that it is not paid inside the first iteration."""
        self._context(width, height)

    def wrist(self, fovy_deg: float, width: int, height: int) -> NDArray[np.uint8]:
        """The wrist camera's image (uint8 RGB, height×width×3, row 0 at the top)."""
        self.model.cam_fovy[self.wrist_camera_id] = fovy_deg
        renderer = self._context(width, height)
        renderer.update_scene(self.data, camera=self.wrist_camera_id)
        hidden = not self.pretty and floor_hides_sky(self.model, self.data, self.wrist_camera_id, width / height)
        renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SKYBOX] = not hidden
        return renderer.render()

    def outside(self, width: int, height: int) -> NDArray[np.uint8]:
        """A view of arm and target from scene.xml's fixed camera ``outside`` (uint8 RGB, H×W×3)."""
        renderer = self._context(width, height)
        renderer.update_scene(self.data, camera=self.outside_camera_id)
        renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SKYBOX] = True
        return renderer.render()

    def close(self) -> None:
        """Free the GL contexts now rather than at garbage collection."""
        for renderer in self._contexts.values():
            renderer.close()
        self._contexts.clear()


def floor_hides_sky(model: mujoco.MjModel, data: mujoco.MjData, camera_id: int, aspect: float) -> bool:
    """True when every ray of camera ``camera_id``'s view (aspect = width/height) meets an opaque plane geom of
    finite size in front of the skybox: the sky then shows at no sample, and the image is the same without it.

    The view is a rectangle of directions; the rays through its four corners meeting the plane inside its
    rectangle suffice: the directions that meet a plane from above form a convex set, and a central
    projection maps the view's rectangle onto the convex quadrilateral of the corners' hits, inside the
    (convex) floor rectangle when they are. MuJoCo's camera frame: x right, y up, looking along −z; fovy spans
    the height."""
    tan_half = float(np.tan(np.deg2rad(model.cam_fovy[camera_id]) / 2.0))
    R_world_cam = data.cam_xmat[camera_id].reshape(3, 3)
    corners_cam = np.array([[sx * aspect * tan_half, sy * tan_half, -1.0] for sx in (-1, 1) for sy in (-1, 1)])
    rays_world = corners_cam @ R_world_cam.T
    camera_world = data.cam_xpos[camera_id]
    sky_m = _SKYBOX_DISTANCE_PER_FAR * model.vis.map.zfar * model.stat.extent
    for geom in np.flatnonzero(model.geom_type == mujoco.mjtGeom.mjGEOM_PLANE):
        half_x, half_y = model.geom_size[geom, :2]
        material = model.geom_matid[geom]
        alpha = model.mat_rgba[material, 3] if material >= 0 else model.geom_rgba[geom, 3]
        if half_x <= _FLOOR_MARGIN_M or half_y <= _FLOOR_MARGIN_M or alpha < 1.0:
            continue  # an infinite (size 0) or translucent plane: not used as a cover
        R_world_plane = data.geom_xmat[geom].reshape(3, 3)
        height_m = float((camera_world - data.geom_xpos[geom]) @ R_world_plane[:, 2])
        towards = rays_world @ R_world_plane[:, 2]  # < 0: the ray goes down to the plane
        if height_m <= 0.0 or np.any(towards >= 0.0):
            continue
        distance = height_m / -towards  # along each ray, in units of its (non-unit) direction
        hits_plane = (camera_world - data.geom_xpos[geom] + distance[:, None] * rays_world) @ R_world_plane[:, :2]
        inside = np.all(np.abs(hits_plane) <= (half_x - _FLOOR_MARGIN_M, half_y - _FLOOR_MARGIN_M))
        if inside and np.all(distance * np.linalg.norm(rays_world, axis=1) < sky_m):
            return True
    return False
