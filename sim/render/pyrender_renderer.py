"""pyrender offscreen renderer of a Scene's trimesh geometry (the second backend).

It renders the same meshes as the MuJoCo backend from an independent GL
pipeline; tests check that both agree on depth. Lighting is the scene's
lighting translated to pyrender's units, so colours agree only roughly.
"""

from __future__ import annotations

import numpy as np
import trimesh

from sim.camera import CameraConfig
from sim.render.gl import gl_platform
from sim.scenes.scene import Scene
from sim.textures import Material, texture_image

#: OpenCV camera frame -> OpenGL camera frame (pyrender looks along -z, y up)
_CV_TO_GL = np.diag([1.0, -1.0, -1.0, 1.0])


class PyrenderRenderer:
    """Renders a Scene with pyrender; same interface as ``MujocoRenderer``."""

    def __init__(self, scene: Scene, camera: CameraConfig | None = None):
        gl_platform()  # sets PYOPENGL_PLATFORM before pyrender imports OpenGL
        try:
            import pyrender
        except ImportError as e:  # installed by `make setup` with --no-deps (its PyOpenGL pin breaks EGL)
            raise ImportError("pyrender is missing: pip install --no-deps pyrender==0.1.45") from e
        self._pr = pyrender
        self.camera = camera or CameraConfig()
        c = self.camera
        self._scene = pyrender.Scene(ambient_light=np.full(3, scene.lighting.ambient), bg_color=np.zeros(4))
        self._seg: dict = {}
        cache: dict[Material, object] = {}
        for obj, part in scene.parts:
            mat = part.material
            if mat not in cache:
                # privnav textures put row 0 at v = 0 (MuJoCo's convention); pyrender flips
                # images on upload, so flip back or text reads upside down
                image = np.ascontiguousarray(texture_image(mat)[::-1])
                cache[mat] = pyrender.MetallicRoughnessMaterial(
                    baseColorTexture=pyrender.Texture(source=image, source_channels="RGB"),
                    metallicFactor=0.0,
                    roughnessFactor=0.8,
                )
            tm = trimesh.Trimesh(part.vertices, part.faces, process=False)
            prim = pyrender.Primitive(
                positions=tm.vertices,
                normals=tm.vertex_normals,
                indices=tm.faces,
                texcoord_0=part.uv / mat.tile,
                material=cache[mat],
            )
            node = self._scene.add(pyrender.Mesh([prim]))
            self._seg[node] = obj.instance_id
        for li in scene.lighting.lights:
            pose = np.eye(4)
            pose[:3, 3] = li.position
            color = np.asarray(li.color)
            self._scene.add(
                pyrender.PointLight(color=color / max(color.max(), 1e-6), intensity=8.0 * color.max()),
                pose=pose,
            )
        self._cam_node = self._scene.add(self._intrinsics(0.5, 0.5), pose=np.eye(4))
        self._renderer = pyrender.OffscreenRenderer(c.width, c.height)
        # pyrender renders into a 4x multisampled buffer and blits depth with
        # GL_NEAREST, so depth is sample 0's, not the pixel centre's: shift the
        # principal point by where the driver puts sample 0 (found by asking GL).
        self._cam_node.camera = self._intrinsics(*self._depth_sample_position())
        self._closed = False

    def _intrinsics(self, sx: float, sy: float):
        """pyrender camera whose depth samples at (sx, sy) within a pixel land on OpenCV pixel centres."""
        c = self.camera
        return self._pr.IntrinsicsCamera(c.fx, c.fy, c.cx + sx, c.cy + 1.0 - sy, znear=c.near, zfar=c.far)

    def _depth_sample_position(self) -> tuple[float, float]:
        import ctypes

        from OpenGL import GL

        self._renderer.render(self._scene, flags=self._pr.RenderFlags.DEPTH_ONLY)  # creates the buffers
        gl_renderer = self._renderer._renderer
        if gl_renderer._main_fb_ms is None:  # no offscreen framebuffer (OSMesa): no multisampling
            return 0.5, 0.5
        GL.glBindFramebuffer(GL.GL_FRAMEBUFFER, gl_renderer._main_fb_ms)
        pos = (ctypes.c_float * 2)()
        GL.glGetMultisamplefv(GL.GL_SAMPLE_POSITION, 0, pos)
        GL.glBindFramebuffer(GL.GL_FRAMEBUFFER, 0)
        return float(pos[0]), float(pos[1])

    def _set_pose(self, pose: np.ndarray) -> None:
        if self._closed:
            raise RuntimeError("renderer is closed")
        self._scene.set_pose(self._cam_node, pose @ _CV_TO_GL)

    def render(self, pose: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        self._set_pose(pose)
        rgb, depth = self._renderer.render(self._scene)
        return np.ascontiguousarray(rgb[..., :3]), self._clip(depth)

    def render_depth(self, pose: np.ndarray) -> np.ndarray:
        self._set_pose(pose)
        return self._clip(self._renderer.render(self._scene, flags=self._pr.RenderFlags.DEPTH_ONLY))

    def _clip(self, depth: np.ndarray) -> np.ndarray:
        depth = depth.astype(np.float32)
        depth[depth >= self.camera.far] = 0.0
        return depth

    def render_instances(self, pose: np.ndarray) -> np.ndarray:
        self._set_pose(pose)
        colors = {n: _id_color(i) for n, i in self._seg.items()}
        seg, _ = self._renderer.render(self._scene, flags=self._pr.RenderFlags.SEG, seg_node_map=colors)
        seg = seg.astype(np.int64)
        return (seg[..., 0] + (seg[..., 1] << 8) + (seg[..., 2] << 16)).astype(np.int32)

    def close(self) -> None:
        """Free the GL objects and this renderer's context (safe to call twice)."""
        if self._closed:
            return
        self._closed = True
        offscreen = self._renderer
        platform = offscreen._platform
        platform.make_current()
        offscreen._renderer.delete()
        if hasattr(platform, "_egl_context"):
            # pyrender's delete_context() also calls eglTerminate on the display,
            # which EGL shares per device with MuJoCo's contexts in this process:
            # destroy only our own context and leave the display alive.
            from OpenGL import EGL

            EGL.eglMakeCurrent(
                platform._egl_display, EGL.EGL_NO_SURFACE, EGL.EGL_NO_SURFACE, EGL.EGL_NO_CONTEXT
            )
            EGL.eglDestroyContext(platform._egl_display, platform._egl_context)
        else:
            platform.delete_context()
        offscreen._renderer = offscreen._platform = None

    def __del__(self) -> None:
        try:
            self.close()
        except Exception:  # noqa: BLE001 - interpreter shutdown may have torn down GL already
            pass


def _id_color(i: int) -> np.ndarray:
    return np.array([i & 255, (i >> 8) & 255, (i >> 16) & 255], dtype=np.uint8)
