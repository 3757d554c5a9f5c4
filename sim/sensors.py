"""What the robot senses: 640x480 metric depth and 16x12 RGB (``Observation``).

The privacy contract (DESIGN.md): high-resolution RGB exists only inside
``Sensor`` (to integrate the 16x12 image) and behind the one explicitly named
privileged call, ``Sensor.privileged_ground_truth``, which serves training
targets and the privacy audit. ``Observation`` refuses to carry RGB larger than
16x12.

The 16x12 image is the HR render integrated over 40x40-pixel blocks (area
integration: the physical model of a 16x12 sensor behind the same lens). The
paper downsamples bicubically; area integration is the choice written down here.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from PIL import Image

from sim.camera import CameraConfig
from sim.config import require
from sim.render import BACKENDS
from sim.world import World

#: (height, width) of the ultra-low-resolution RGB image
ULR_SHAPE = (12, 16)


@dataclass(frozen=True)
class DepthNoiseConfig:
    """Structured-light depth noise (off by default), drawn from the caller's generator.

    axial: Gaussian axial noise with sigma(z) = 0.0012 + 0.0019 (z - 0.4)^2 m (Nguyen et al. 2012).
    baseline, focal: of the emitter-camera pair, for disparity quantisation (Kinect-like).
    disparity_step: disparity quantum in pixels (0 disables quantisation).
    edge_threshold: a depth jump (m) to a 4-neighbour that marks a depth edge.
    edge_dropout: probability that a pixel on a depth edge reads invalid.
    """

    axial: bool = True
    baseline: float = 0.075
    focal: float = 577.870605
    disparity_step: float = 0.125
    edge_threshold: float = 0.05
    edge_dropout: float = 0.5

    def __post_init__(self) -> None:
        require(self.baseline > 0, "baseline", f"must be > 0, got {self.baseline}")
        require(self.focal > 0, "focal", f"must be > 0, got {self.focal}")
        require(self.disparity_step >= 0, "disparity_step", f"must be >= 0, got {self.disparity_step}")
        require(self.edge_threshold > 0, "edge_threshold", f"must be > 0, got {self.edge_threshold}")
        require(
            0.0 <= self.edge_dropout <= 1.0,
            "edge_dropout",
            f"must be in [0, 1], got {self.edge_dropout}",
        )


@dataclass(frozen=True)
class DepthFilterConfig:
    """An edge-preserving spatial filter on disparity, run on each depth frame after the noise:
    the post-processing a structured-light driver applies (RealSense's spatial filter works in
    the disparity domain; KinectFusion bilateral-filters raw depth before anything reads it).
    In disparity the sensor's error is about the same everywhere (its quantum is a fixed
    fraction of a pixel, its axial noise grows as z^2 in depth), so one range sigma fits every
    distance: axial noise and quantisation steps average out along a surface, while a jump of
    several sigma (a depth edge) is kept. Invalid pixels (0) stay invalid and weigh nothing.

    Then holes are filled, as the drivers' hole-filling filters do: a pixel the sensor could
    not measure (the edge dropout leaves holes a pixel or two wide along every depth edge)
    takes the nearest depth among its measured 8-neighbours (RealSense's "nearest from around":
    where a hole lies between an object and what is behind it, the object's side, so no
    obstacle is thinned), repeated ``max_hole_px`` times, so holes up to that many pixels from
    a measured one are filled; wider gaps (nothing in range) stay invalid.

    diameter: the pixel neighbourhood. sigma_disparity: the range sigma (disparity pixels).
    sigma_space: the spatial sigma (pixels). baseline, focal: as ``DepthNoiseConfig``'s, to
    convert depth to disparity. max_hole_px: the widest hole filled (0: none).
    """

    diameter: int = 7
    sigma_disparity: float = 0.3
    sigma_space: float = 3.0
    baseline: float = 0.075
    focal: float = 577.870605
    max_hole_px: int = 3

    def __post_init__(self) -> None:
        require(
            isinstance(self.diameter, int) and self.diameter >= 3 and self.diameter % 2 == 1,
            "diameter",
            f"must be an odd integer >= 3, got {self.diameter!r}",
        )
        for name in ("sigma_disparity", "sigma_space", "baseline", "focal"):
            v = getattr(self, name)
            require(v > 0, name, f"must be > 0, got {v}")
        require(
            isinstance(self.max_hole_px, int) and self.max_hole_px >= 0,
            "max_hole_px",
            f"must be an integer >= 0, got {self.max_hole_px!r}",
        )


@dataclass(frozen=True)
class SensorConfig:
    """The robot's camera.

    camera: intrinsics of the depth image (the RGB shares its optics).
    min_depth, max_depth: valid depth range; readings outside it are 0 (invalid).
    noise: depth noise model, or None for ideal depth.
    depth_filter: the driver's filter on each depth frame after the noise, or None.
    backend: renderer, "mujoco" (the physics model) or "pyrender" (the trimesh scene).
    """

    camera: CameraConfig = field(default_factory=CameraConfig)
    min_depth: float = 0.1
    max_depth: float = 10.0
    noise: DepthNoiseConfig | None = None
    depth_filter: DepthFilterConfig | None = None
    backend: str = "mujoco"

    def __post_init__(self) -> None:
        require(
            0.0 <= self.min_depth < self.max_depth,
            "min_depth",
            f"need 0 <= min_depth < max_depth, got {self.min_depth}, {self.max_depth}",
        )
        require(
            self.max_depth <= self.camera.far,
            "max_depth",
            f"must not exceed camera.far ({self.camera.far}), got {self.max_depth}",
        )
        require(self.backend in BACKENDS, "backend", f"{self.backend!r} not in {BACKENDS}")
        require(
            self.camera.width % ULR_SHAPE[1] == 0 and self.camera.height % ULR_SHAPE[0] == 0,
            "camera",
            f"image size {self.camera.width}x{self.camera.height} must be a multiple of 16x12",
        )


@dataclass(frozen=True)
class Observation:
    """One frame of the privacy-preserving sensors.

    depth: float32 (H, W) metres, 0 where invalid. rgb: uint8 (12, 16, 3).
    pose: 4x4 camera-to-world (OpenCV camera frame). K: 3x3 intrinsics of ``depth``.
    """

    depth: np.ndarray
    rgb: np.ndarray
    pose: np.ndarray
    K: np.ndarray

    def __post_init__(self) -> None:
        if self.rgb.shape != (*ULR_SHAPE, 3) or self.rgb.dtype != np.uint8:
            raise ValueError(
                f"Observation.rgb must be uint8 {(*ULR_SHAPE, 3)} (privacy contract), "
                f"got {self.rgb.dtype} {self.rgb.shape}"
            )
        if self.depth.ndim != 2 or self.depth.dtype != np.float32:
            raise ValueError(
                f"Observation.depth must be float32 (H, W), got {self.depth.dtype} {self.depth.shape}"
            )
        if self.pose.shape != (4, 4) or self.K.shape != (3, 3):
            raise ValueError("Observation.pose must be 4x4 and K 3x3")


@dataclass(frozen=True)
class PrivilegedGroundTruth:
    """Ground truth for training targets and the privacy audit: NOT for deployment.

    semantic: uint8 (H, W) class 0..19, 255 ignore. instance: int32 (H, W), 0 none.
    rgb_hr: uint8 (H, W, 3), the full-resolution colour image the sensor integrates.
    """

    semantic: np.ndarray
    instance: np.ndarray
    rgb_hr: np.ndarray


def integrate_ulr(rgb_hr: np.ndarray) -> np.ndarray:
    """Area-integrate an (H, W, 3) uint8 image to 16x12: the mean of each pixel block.

    PIL's ``Image.reduce`` is an exact box filter for integer factors, in C.
    """
    h, w = rgb_hr.shape[:2]
    factor = (w // ULR_SHAPE[1], h // ULR_SHAPE[0])
    return np.asarray(Image.fromarray(np.ascontiguousarray(rgb_hr)).reduce(factor))


def apply_depth_noise(depth: np.ndarray, noise: DepthNoiseConfig, rng: np.random.Generator) -> np.ndarray:
    """Axial noise, disparity quantisation and edge dropout on a metric depth image (0 stays 0)."""
    valid = depth > 0
    z = depth.astype(np.float64)
    out = z.copy()
    if noise.axial:
        sigma = 0.0012 + 0.0019 * (z - 0.4) ** 2
        out = out + rng.standard_normal(z.shape) * sigma
    if noise.disparity_step > 0:
        fb = noise.focal * noise.baseline
        disparity = fb / np.maximum(out, 1e-6)
        disparity = np.maximum(np.round(disparity / noise.disparity_step), 1.0) * noise.disparity_step
        out = fb / disparity
    if noise.edge_dropout > 0:
        jump = np.zeros(z.shape, dtype=bool)
        dz_v = np.abs(np.diff(z, axis=0)) > noise.edge_threshold
        dz_h = np.abs(np.diff(z, axis=1)) > noise.edge_threshold
        jump[1:] |= dz_v
        jump[:-1] |= dz_v
        jump[:, 1:] |= dz_h
        jump[:, :-1] |= dz_h
        drop = jump & (rng.random(z.shape) < noise.edge_dropout)
        out[drop] = 0.0
    out[~valid] = 0.0
    return out.astype(np.float32)


def filter_depth(depth: np.ndarray, config: DepthFilterConfig) -> np.ndarray:
    """``DepthFilterConfig``'s bilateral filter of a metric depth image, then its hole filling
    (a wider gap stays 0). OpenCV's bilateral filter: an invalid neighbour's disparity (0) is
    so far from a valid pixel's (at least 4 px within 10 m) that its weight underflows to 0.
    Holes by erosion (a 3x3 minimum) of the depth with holes at infinity: a pass costs under a
    millisecond, where a distance transform with indices took 40 ms a frame."""
    import cv2

    valid = depth > 0
    fb = np.float32(config.focal * config.baseline)
    disparity = np.where(valid, fb / np.maximum(depth, np.float32(1e-6)), np.float32(0.0))
    smooth = cv2.bilateralFilter(
        disparity.astype(np.float32), config.diameter, config.sigma_disparity, config.sigma_space
    )
    out = np.where(valid, fb / np.maximum(smooth, np.float32(1e-6)), np.float32(0.0)).astype(np.float32)
    if config.max_hole_px and valid.any() and not valid.all():
        filled = np.where(valid, out, np.float32(np.inf))
        kernel = np.ones((3, 3), np.uint8)
        for _ in range(config.max_hole_px):
            hole = np.isinf(filled)
            if not hole.any():
                break
            # off the image: its edge pixel again (the default border is FLT_MAX, a depth)
            nearest = cv2.erode(filled, kernel, borderType=cv2.BORDER_REPLICATE)
            filled[hole] = nearest[hole]
        out = np.where(np.isinf(filled), np.float32(0.0), filled)
    return out


class Sensor:
    """The robot's depth + 16x12 RGB camera on a World (or anywhere in its scene)."""

    def __init__(
        self,
        world: World,
        config: SensorConfig | None = None,
        rng: np.random.Generator | None = None,
    ):
        self.world = world
        self.config = config or SensorConfig()
        if self.config.noise is not None and rng is None:
            raise ValueError("rng: depth noise is on, so a numpy Generator must be passed")
        self._rng = rng
        self._renderer = self._make_renderer(self.config.camera)
        self._strided: dict[int, object] = {}  # step -> renderer of camera.strided(step)
        self.K = self.config.camera.K

    def _make_renderer(self, camera, share=None):
        """share: the renderer whose context a MuJoCo renderer draws with (``MujocoRenderer``)."""
        if self.config.backend == "mujoco":
            from sim.render.mujoco_renderer import MujocoRenderer

            return MujocoRenderer(self.world, camera, share=share)
        from sim.render.pyrender_renderer import PyrenderRenderer

        return PyrenderRenderer(self.world.scene, camera)

    @property
    def privileged_renderer(self):
        """PRIVILEGED: the backend renderer, which returns HR RGB (internal to ``sim``;
        benchmarks use it as the bare-render reference, tests to tamper with the colour)."""
        return self._renderer

    def observe(self, pose: np.ndarray | None = None) -> Observation:
        """Depth and 16x12 RGB from the base's camera, or from ``pose`` (4x4 camera-to-world)."""
        pose = self.world.camera_pose() if pose is None else _check_pose(pose)
        rgb_hr, depth = self._renderer.render(pose)
        return Observation(self._process_depth(depth), integrate_ulr(rgb_hr), pose, self.K.copy())

    def observe_depth(
        self, pose: np.ndarray | None = None, stride: int = 1
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(depth, K, pose) only: the same depth as ``observe`` (one render pass, the same noise
        draws), without reading back and integrating the colour image, for consumers of
        geometry alone (the nav map while driving).

        stride: only every ``stride``-th row and column of the frame, for a consumer that reads
        no others (the nav map reads every 4th). Without depth noise they are rendered at that
        size along the same rays (``CameraConfig.strided``): a sixth of the full render's time,
        the same depth to the depth buffer's precision (a few mm at most; a pixel on a
        silhouette can fall on the other side). With noise, the full frame is rendered and
        noised (its edge dropout needs every neighbour) and filtered, then subsampled. K stays the full
        frame's."""
        if isinstance(stride, bool) or not isinstance(stride, int) or stride < 1:
            raise ValueError(f"stride must be an integer >= 1, got {stride!r}")
        pose = self.world.camera_pose() if pose is None else _check_pose(pose)
        if stride == 1 or self.config.noise is not None or self.config.depth_filter is not None:
            depth = self._process_depth(self._renderer.render_depth(pose))
            return depth[::stride, ::stride].copy() if stride > 1 else depth, self.K.copy(), pose
        if stride not in self._strided:
            # with the full camera's context: the same depth, without a second upload of the scene
            self._strided[stride] = self._make_renderer(self.config.camera.strided(stride), self._renderer)
        return self._process_depth(self._strided[stride].render_depth(pose)), self.K.copy(), pose

    def _process_depth(self, depth: np.ndarray) -> np.ndarray:
        c = self.config
        if c.noise is not None:
            depth = apply_depth_noise(depth, c.noise, self._rng)
        if c.depth_filter is not None:
            depth = filter_depth(depth, c.depth_filter)
        depth[(depth < c.min_depth) | (depth > c.max_depth)] = 0.0
        return depth

    def privileged_ground_truth(self, pose: np.ndarray | None = None) -> PrivilegedGroundTruth:
        """PRIVILEGED: per-pixel class and instance, and the HR RGB image.

        Only for training targets and the privacy audit; nothing on the public
        path (observations, datasets for deployment, videos, reports) may use it.
        """
        pose = self.world.camera_pose() if pose is None else _check_pose(pose)
        instance = self._renderer.render_instances(pose)
        rgb_hr, _ = self._renderer.render(pose)
        semantic = self.world.scene.instance_classes()[np.clip(instance, 0, None)]
        return PrivilegedGroundTruth(semantic, instance, rgb_hr)

    def close(self) -> None:
        for r in (*self._strided.values(), self._renderer):
            r.close()

    def __enter__(self) -> Sensor:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _check_pose(pose: np.ndarray) -> np.ndarray:
    pose = np.asarray(pose, dtype=np.float64)
    if pose.shape != (4, 4) or not np.all(np.isfinite(pose)):
        raise ValueError(f"pose must be a finite 4x4 matrix, got shape {pose.shape}")
    return pose
