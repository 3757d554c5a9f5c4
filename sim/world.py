"""World: the MuJoCo model of a scene plus a differential-drive mobile base.

The scene's meshes are static visual geoms (the renderer draws exactly what
the physics was built from); furniture and walls collide as boxes. The base is
a cylinder on planar joints (x, y, yaw) driven by three velocity servos acting
at its centre in its own frame: forward speed, turn rate, and a stiff zero-speed
servo sideways, which is what the wheels' grip does to a differential drive.
Contact forces stop it at walls and furniture, and each step reports contact.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from sim.config import require
from sim.scenes.scene import Scene
from sim.textures import Material, emission, texture_image

#: geom groups: scene visuals render, robot and collision boxes are hidden from the camera
GROUP_SCENE, GROUP_ROBOT, GROUP_COLLIDER = 0, 2, 3
#: camera frame (OpenCV: x right, y down, z forward) relative to the base (x forward, z up)
BASE_TO_CAMERA = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])


@dataclass(frozen=True)
class RobotConfig:
    """The mobile base (defaults: Habitat ObjectNav's agent, radius 0.18 m, camera at 0.88 m).

    radius, height: the base's collision cylinder.
    camera_height: optical centre above the floor; camera_forward: ahead of the base centre.
    max_linear, max_angular: command limits (m/s, rad/s); commands are clipped to them.
    control_dt: duration of one ``World.step``; physics_dt: MuJoCo's timestep.
    mass: of the base, kg; drive_force: force limit of the drive servos (N).
    """

    radius: float = 0.18
    height: float = 1.0
    camera_height: float = 0.88
    camera_forward: float = 0.0
    max_linear: float = 1.0
    max_angular: float = 2.0
    control_dt: float = 0.1
    physics_dt: float = 0.005
    mass: float = 30.0
    drive_force: float = 150.0

    def __post_init__(self) -> None:
        require(0.05 <= self.radius <= 0.5, "radius", f"must be in [0.05, 0.5] m, got {self.radius}")
        require(0.2 <= self.height <= 2.0, "height", f"must be in [0.2, 2.0] m, got {self.height}")
        require(
            0.1 <= self.camera_height <= 2.0,
            "camera_height",
            f"must be in [0.1, 2.0] m, got {self.camera_height}",
        )
        require(
            abs(self.camera_forward) <= self.radius,
            "camera_forward",
            "must lie within the base radius",
        )
        require(self.max_linear > 0, "max_linear", f"must be > 0, got {self.max_linear}")
        require(self.max_angular > 0, "max_angular", f"must be > 0, got {self.max_angular}")
        require(0.0 < self.physics_dt <= self.control_dt, "physics_dt", "must be in (0, control_dt]")
        require(
            abs(round(self.control_dt / self.physics_dt) * self.physics_dt - self.control_dt) < 1e-9,
            "control_dt",
            "must be a whole multiple of physics_dt",
        )
        require(self.mass > 0, "mass", f"must be > 0, got {self.mass}")
        require(self.drive_force > 0, "drive_force", f"must be > 0, got {self.drive_force}")


@dataclass(frozen=True)
class BasePose:
    """Planar pose of the base in the world: position (m) and heading (rad)."""

    x: float
    y: float
    yaw: float


@dataclass(frozen=True)
class WorldState:
    """A full snapshot of the world: MuJoCo's physics state and the collision counter."""

    physics: np.ndarray
    collisions: int


class World:
    """A scene in MuJoCo with a mobile base; ``step`` drives it with (linear, angular) commands."""

    def __init__(self, scene: Scene, robot: RobotConfig | None = None):
        self.scene = scene
        self.robot = robot or RobotConfig()
        spec, self.geom_instance_names = _build_spec(scene, self.robot)
        self.model = spec.compile()
        self.data = mujoco.MjData(self.model)
        self._base_geom = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_GEOM, "base")
        # geom id -> scene instance id (0 for the robot and the collision boxes)
        self.geom_instance = np.zeros(self.model.ngeom, dtype=np.int32)
        for name, inst in self.geom_instance_names.items():
            self.geom_instance[mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_GEOM, name)] = inst
        self._substeps = int(round(self.robot.control_dt / self.robot.physics_dt))
        self.collisions = 0
        mujoco.mj_forward(self.model, self.data)

    # ------------------------------------------------------------------ state
    @property
    def pose(self) -> BasePose:
        x, y, yaw = self.data.qpos[:3]
        return BasePose(float(x), float(y), float(math.atan2(math.sin(yaw), math.cos(yaw))))

    def camera_pose(self) -> np.ndarray:
        """4x4 camera-to-world pose (OpenCV camera frame) of the base's camera."""
        p = self.pose
        return camera_pose(p, self.robot)

    def in_collision(self) -> bool:
        """True when the base touches any scene geometry now."""
        n = self.data.ncon
        if n == 0:
            return False
        g = self.data.contact.geom[:n]
        return bool(np.any(g == self._base_geom))

    def contact_points(self) -> np.ndarray:
        """(K, 3) world positions where the base touches the scene now (a bump sensor's reading)."""
        n = self.data.ncon
        if n == 0:
            return np.zeros((0, 3))
        c = self.data.contact
        hit = np.any(c.geom[:n] == self._base_geom, axis=1)
        return np.array(c.pos[:n][hit]).reshape(-1, 3)

    def reset(self, pose: BasePose) -> None:
        """Place the base at ``pose`` at rest and zero the collision counter.

        Raises ``ValueError`` when the base would intersect the scene there.
        """
        _check_finite("pose", (pose.x, pose.y, pose.yaw))
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[:3] = (pose.x, pose.y, pose.yaw)
        mujoco.mj_forward(self.model, self.data)
        self.collisions = 0
        if self.in_collision():
            raise ValueError(f"pose {pose} puts the base in collision with the scene")

    def step(self, linear: float, angular: float) -> bool:
        """Drive with forward speed ``linear`` (m/s) and turn rate ``angular`` (rad/s)
        for ``robot.control_dt``; commands are clipped to the robot's limits.

        Returns whether the base touched the scene during the step (also counted
        in ``collisions``). Raises ``ValueError`` on a non-finite command.
        """
        _check_finite("command", (linear, angular))
        r = self.robot
        # builtin min/max, not np.clip: scalar clips were a tenth of a step's Python time
        self.data.ctrl[:] = (
            min(max(float(linear), -r.max_linear), r.max_linear),
            0.0,
            min(max(float(angular), -r.max_angular), r.max_angular),
        )
        model, data, step = self.model, self.data, mujoco.mj_step
        touched = False
        for _ in range(self._substeps):
            step(model, data)
            if data.ncon and not touched:  # no contact at all is the common case: one int test
                touched = self.in_collision()
        self.collisions += int(touched)
        return touched

    def get_state(self) -> WorldState:
        spec = mujoco.mjtState.mjSTATE_INTEGRATION
        buf = np.empty(mujoco.mj_stateSize(self.model, spec))
        mujoco.mj_getState(self.model, self.data, buf, spec)
        return WorldState(buf, self.collisions)

    def set_state(self, state: WorldState) -> None:
        mujoco.mj_setState(self.model, self.data, state.physics, mujoco.mjtState.mjSTATE_INTEGRATION)
        mujoco.mj_forward(self.model, self.data)
        self.collisions = state.collisions


def camera_pose(pose: BasePose, robot: RobotConfig) -> np.ndarray:
    """4x4 camera-to-world pose (OpenCV frame) for a base at ``pose``."""
    c, s = math.cos(pose.yaw), math.sin(pose.yaw)
    yaw = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    m = np.eye(4)
    m[:3, :3] = yaw @ BASE_TO_CAMERA
    m[:3, 3] = (
        pose.x + c * robot.camera_forward,
        pose.y + s * robot.camera_forward,
        robot.camera_height,
    )
    return m


def _check_finite(name: str, values) -> None:
    if not all(math.isfinite(float(v)) for v in values):
        raise ValueError(f"{name} must be finite, got {tuple(values)}")


def _build_spec(scene: Scene, robot: RobotConfig) -> tuple[mujoco.MjSpec, dict[str, int]]:
    spec = mujoco.MjSpec()
    spec.modelname = "privnav_scene"
    spec.compiler.degree = False  # angles in radians, as everywhere in privnav
    spec.option.timestep = robot.physics_dt
    spec.option.gravity = (0.0, 0.0, -9.81)
    spec.visual.global_.offwidth = 640
    spec.visual.global_.offheight = 480
    spec.visual.quality.offsamples = 0  # no MSAA: exact depth edges and instance ids
    x0, y0, x1, y1 = scene.bounds
    spec.stat.extent = float(math.hypot(x1 - x0, y1 - y0) + scene.wall_height)
    spec.stat.center = ((x0 + x1) / 2, (y0 + y1) / 2, scene.wall_height / 2)
    light = scene.lighting
    spec.visual.headlight.ambient = (light.ambient,) * 3
    spec.visual.headlight.diffuse = (0.35,) * 3
    spec.visual.headlight.specular = (0.0,) * 3
    for i, li in enumerate(light.lights):
        spec.worldbody.add_light(
            name=f"light{i}",
            type=mujoco.mjtLightType.mjLIGHT_POINT,
            pos=li.position,
            diffuse=li.color,
            specular=(0.05,) * 3,
            castshadow=False,
            attenuation=(1.0, 0.05, 0.02),
        )

    materials: dict[Material, str] = {}
    names: dict[str, int] = {}
    for k, (obj, part) in enumerate(scene.parts):
        mat = part.material
        if mat not in materials:
            name = f"mat{len(materials)}"
            img = texture_image(mat)
            tex = spec.add_texture(
                name=name,
                type=mujoco.mjtTexture.mjTEXTURE_2D,
                width=img.shape[1],
                height=img.shape[0],
                nchannel=3,
            )
            tex.data = img.tobytes()
            m = spec.add_material(name=name, specular=0.1, shininess=0.2, emission=emission(mat))
            m.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = name
            materials[mat] = name
        mesh = spec.add_mesh(name=f"mesh{k}")
        mesh.uservert = part.vertices.ravel()
        mesh.userface = part.faces.ravel()
        mesh.usertexcoord = (part.uv / mat.tile).ravel()
        mesh.inertia = mujoco.mjtMeshInertia.mjMESH_INERTIA_SHELL
        gname = f"vis{k}"
        spec.worldbody.add_geom(
            name=gname,
            type=mujoco.mjtGeom.mjGEOM_MESH,
            meshname=f"mesh{k}",
            material=materials[mat],
            contype=0,
            conaffinity=0,
            group=GROUP_SCENE,
        )
        names[gname] = obj.instance_id
    for obj in scene.objects:
        for j, (centre, half, yaw) in enumerate(obj.colliders()):
            cylinder = obj.round  # a round table collides as its circle: its box corners are air
            spec.worldbody.add_geom(
                name=f"col{obj.instance_id}_{j}",
                type=mujoco.mjtGeom.mjGEOM_CYLINDER if cylinder else mujoco.mjtGeom.mjGEOM_BOX,
                size=(half[0], half[2], 0.0) if cylinder else half,
                pos=centre,
                euler=(0, 0, yaw),
                contype=1,
                conaffinity=0,
                group=GROUP_COLLIDER,
                rgba=(1, 0, 0, 0),
            )
    _add_base(spec, robot)
    return spec, names


def _add_base(spec: mujoco.MjSpec, robot: RobotConfig) -> None:
    base = spec.worldbody.add_body(name="base", pos=(0, 0, 0))
    base.add_joint(name="x", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=(1, 0, 0))
    base.add_joint(name="y", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=(0, 1, 0))
    base.add_joint(name="yaw", type=mujoco.mjtJoint.mjJNT_HINGE, axis=(0, 0, 1))
    # the cylinder sits 2 cm above the floor: the base touches furniture and walls, never the floor
    base.add_geom(
        name="base",
        type=mujoco.mjtGeom.mjGEOM_CYLINDER,
        size=(robot.radius, robot.height / 2 - 0.01, 0),
        pos=(0, 0, robot.height / 2 + 0.01),
        mass=robot.mass,
        contype=0,
        conaffinity=1,
        group=GROUP_ROBOT,
        rgba=(0.2, 0.2, 0.25, 1),
        friction=(0.3, 0.005, 0.0001),
    )
    base.add_site(name="drive", pos=(0, 0, 0.1))
    base.add_camera(
        name="camera",
        pos=(robot.camera_forward, 0, robot.camera_height),
        xyaxes=(0, -1, 0, 0, 0, 1),
        fovy=45.0,
    )
    kv = robot.mass / robot.control_dt * 2  # servo reaches the commanded speed within a step
    inertia_yaw = 0.5 * robot.mass * robot.radius**2
    for name, gear, gain, force in (
        ("forward", (1, 0, 0, 0, 0, 0), kv, robot.drive_force),
        ("sideways", (0, 1, 0, 0, 0, 0), kv * 4, robot.drive_force * 4),
        (
            "turn",
            (0, 0, 0, 0, 0, 1),
            inertia_yaw / robot.control_dt * 4,
            robot.drive_force * robot.radius,
        ),
    ):
        act = spec.add_actuator(name=name, target="drive", trntype=mujoco.mjtTrn.mjTRN_SITE, gear=gear)
        act.set_to_velocity(kv=gain)
        act.forcelimited = True
        act.forcerange = (-force, force)
