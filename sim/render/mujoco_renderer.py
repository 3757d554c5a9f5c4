"""MuJoCo offscreen renderer of a World, from any camera pose and intrinsics."""

from __future__ import annotations

import mujoco
import numpy as np

from sim.camera import CameraConfig
from sim.render.gl import gl_context_class
from sim.world import GROUP_SCENE, World


class MujocoRenderer:
    """Renders the World's MuJoCo model (the robot and collision boxes hidden).

    The camera is set on MuJoCo's scene directly (position, axes and an
    off-centre frustum from K), so any pose and any pinhole K render exactly;
    RGB and depth come from one render pass.
    """

    def __init__(self, world: World, camera: CameraConfig | None = None, share: MujocoRenderer | None = None):
        """share: a renderer of the same world whose GL context, MuJoCo render context and
        scene this one draws with, into a viewport of its own size in the model's offscreen
        buffer (``CameraConfig`` keeps every camera within it): a render context uploads the
        scene's meshes and textures, an eighth of a second, and the same viewport in the same
        buffer rasterises the same. The renderer shared stays the context's owner: once it is
        closed, this one refuses to render."""
        self.world = world
        self.camera = camera or CameraConfig()
        w, h = self.camera.width, self.camera.height
        model = world.model
        self._share = share  # held: the context lives as long as its owner is open
        if share is not None:
            if share.world is not world:
                raise ValueError("a renderer can share the context of a renderer of its own world only")
            self._gl, self._con, self._scn, self._opt = share._gl, share._con, share._scn, share._opt
        else:
            self._gl = gl_context_class()(w, h)
            self._gl.make_current()
            self._con = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_100)
            mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, self._con)
            self._con.readDepthMap = mujoco.mjtDepthMap.mjDEPTH_ZEROFAR
            self._scn = mujoco.MjvScene(model, maxgeom=model.ngeom + 16)
            self._opt = mujoco.MjvOption()
            self._opt.geomgroup[:] = 0
            self._opt.geomgroup[GROUP_SCENE] = 1
        self._cam = mujoco.MjvCamera()
        self._rect = mujoco.MjrRect(0, 0, w, h)
        self._rgb = np.empty((h, w, 3), dtype=np.uint8)
        self._depth = np.empty((h, w), dtype=np.float32)
        c = self.camera
        n = c.near
        left, right = (-0.5 - c.cx) / c.fx * n, (w - 0.5 - c.cx) / c.fx * n
        top, bottom = (c.cy + 0.5) / c.fy * n, -(h - 0.5 - c.cy) / c.fy * n
        self._frustum = ((left + right) / 2, (right - left) / 2, bottom, top)
        # reversed-Z depth buffer to metric z (as mujoco.Renderer does, in float64)
        zn, zf = np.float32(c.near), np.float32(c.far)
        cc = -(zf + zn) / (zf - zn)
        dc = -(np.float32(2) * zf * zn) / (zf - zn)
        self._c_coef, self._d_coef = np.float32(-0.5) * cc - np.float32(0.5), np.float32(-0.5) * dc
        self._closed = False

    def _prepare(self, pose: np.ndarray, segment: bool) -> None:
        if self._closed:
            raise RuntimeError("renderer is closed")
        if self._share is not None and self._share._closed:
            raise RuntimeError("the renderer whose context this one shares is closed")
        self._gl.make_current()
        mujoco.mjv_updateScene(
            self.world.model,
            self.world.data,
            self._opt,
            None,
            self._cam,
            mujoco.mjtCatBit.mjCAT_ALL,
            self._scn,
        )
        pos, fwd, up = pose[:3, 3], pose[:3, 2], -pose[:3, 1]
        center, half_w, bottom, top = self._frustum
        for cam in self._scn.camera:
            cam.pos[:] = pos
            cam.forward[:] = fwd
            cam.up[:] = up
            cam.frustum_center = center
            cam.frustum_width = half_w
            cam.frustum_bottom = bottom
            cam.frustum_top = top
            cam.frustum_near = self.camera.near
            cam.frustum_far = self.camera.far
            cam.orthographic = 0
        for i in range(self._scn.nlight):  # the headlight follows our camera, not MuJoCo's
            light = self._scn.lights[i]
            if light.headlight:
                light.pos[:] = pos
                light.dir[:] = fwd
        self._scn.flags[mujoco.mjtRndFlag.mjRND_SEGMENT] = segment
        self._scn.flags[mujoco.mjtRndFlag.mjRND_IDCOLOR] = segment
        self._scn.flags[mujoco.mjtRndFlag.mjRND_SKYBOX] = 0
        mujoco.mjr_render(self._rect, self._scn, self._con)

    def _metric(self, raw: np.ndarray) -> np.ndarray:
        # the same float64 arithmetic as before, in place: a third of this function's time
        # went to temporaries
        z = raw[::-1].astype(np.float64)
        z += self._c_coef
        np.divide(self._d_coef, z, out=z)
        z = z.astype(np.float32)
        z[(raw[::-1] <= 0.0) | (z >= self.camera.far)] = 0.0  # far plane: nothing hit
        return z

    def render(self, pose: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        self._prepare(pose, segment=False)
        mujoco.mjr_readPixels(self._rgb, self._depth, self._rect, self._con)
        rgb = self._rgb[::-1].copy()
        self._rgb.fill(0)  # the HR frame leaves with the caller only, not in a buffer kept here
        return rgb, self._metric(self._depth)

    def render_depth(self, pose: np.ndarray) -> np.ndarray:
        """Metric depth alone, from a flat-coloured (segmentation) pass: the same geometry
        writes the same depth buffer as the shaded pass of ``render`` (every scene geom is
        opaque; tests compare the two exactly), but without lighting and texturing, which
        are most of llvmpipe's time: about half the time of ``render``."""
        self._prepare(pose, segment=True)
        mujoco.mjr_readPixels(None, self._depth, self._rect, self._con)
        return self._metric(self._depth)

    def render_instances(self, pose: np.ndarray) -> np.ndarray:
        self._prepare(pose, segment=True)
        mujoco.mjr_readPixels(self._rgb, None, self._rect, self._con)
        img = np.flipud(self._rgb).astype(np.int64)
        segid = img[..., 0] + (img[..., 1] << 8) + (img[..., 2] << 16)
        n = self._scn.ngeom
        lut = np.zeros(n + 1, dtype=np.int32)  # segid 0 is background
        for i in range(n):
            g = self._scn.geoms[i]
            if g.segid >= 0 and g.objtype == mujoco.mjtObj.mjOBJ_GEOM:
                lut[g.segid + 1] = self.world.geom_instance[g.objid]
        return lut[np.clip(segid, 0, n)]

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        if self._share is not None:  # the context is its owner's to free
            return
        self._gl.make_current()  # free MuJoCo's GL objects in its own context, not another's
        self._con.free()
        self._gl.free()

    def __del__(self) -> None:
        try:
            self.close()
        except Exception:  # noqa: BLE001 - interpreter shutdown may have torn down GL already
            pass
