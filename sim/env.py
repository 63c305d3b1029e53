"""TabletopEnv: the Panda-like arm, a table and a task's objects, stepped at 10 Hz.

One control step holds the action for ``control_dt / physics_dt`` (50) physics steps of 2 ms.
Action: np (8,) = 7 joint-position targets [rad] (clipped to the joint limits) + gripper command
in [0, 1] (1 open, 0 closed). Observation (all float32), the only thing base policies see:

- ``qpos (7,)`` arm joint angles [rad]; ``gripper (1,)`` opening (0 closed .. 1 open);
- ``ee_pos (3,)`` TCP (site "ee") in the world frame [m];
- ``objects (MAX_OBJECTS, 4)`` rows ``[x, y, z, kind]`` (body origin = bounding-box centre;
  kind 0 cube, 1 plate, 2 other), task objects first in the task's slot order, then
  distractors (objects beyond MAX_OBJECTS are left out of the observation);
- ``object_mask (MAX_OBJECTS,)`` 1.0 where a slot holds an object.

The robot base is the world origin and the table top is z = 0. ``reset(seed)`` rebuilds the
seeded scene: the nominal layout depends on the seed only, the perturbation then edits it with
its own seeded stream. The compiled model is reused while the set of objects is unchanged, so
renderers persist across resets of an in-distribution env.
"""

from __future__ import annotations

import dataclasses
import logging
from dataclasses import dataclass, field

import mujoco
import numpy as np
import trimesh

from sim import robot
from sim.camera import CameraParams, camera_params
from sim.objects import KIND_NAMES, ObjectSpec, shape_mesh
from sim.perturbations import PERTURBATIONS, Scenario, get_perturbation
from sim.render import SceneRenderer
from sim.scene import (
    TRAIN_REGION,
    CameraConfig,
    LayoutConfig,
    SceneSpec,
    build_spec,
    sample_layout,
)
from sim.tasks import TASKS, Task, get_task
from sim.world import ActionSpace, RobotBase

logger = logging.getLogger(__name__)

MAX_OBJECTS = 6
CAMERAS = ("front", "wrist")
LIFT_HEIGHT = 0.01        # a cube counts as grasped once held this far above its rest height [m]


@dataclass
class EnvConfig:
    """Which task and perturbation, and the simulation's timing and layout knobs."""

    task: str = "touch_cube"
    perturbation: str = "none"
    seed: int = 0
    control_dt: float = 0.1
    physics_dt: float = 0.002
    settle_time: float = 0.1          # physics time run at reset so objects come to rest [s]
    home_noise: float = 0.0           # std of Gaussian noise on HOME_QPOS at reset [rad]
    render_backend: str = "auto"      # auto | gl | raycast
    layout: LayoutConfig = field(default_factory=LayoutConfig)
    camera: CameraConfig = field(default_factory=CameraConfig)

    def __post_init__(self):
        if self.task not in TASKS:
            raise ValueError(f"unknown task {self.task!r}; choose from {sorted(TASKS)}")
        if self.perturbation not in PERTURBATIONS:
            raise ValueError(f"unknown perturbation {self.perturbation!r}; choose from "
                             f"{sorted(PERTURBATIONS)}")
        if self.physics_dt <= 0 or self.control_dt < self.physics_dt:
            raise ValueError(f"need 0 < physics_dt <= control_dt, got {self.physics_dt}, {self.control_dt}")
        ratio = self.control_dt / self.physics_dt
        if abs(ratio - round(ratio)) > 1e-6:
            raise ValueError(f"control_dt {self.control_dt} must be a multiple of physics_dt {self.physics_dt}")
        if self.settle_time < 0 or self.home_noise < 0:
            raise ValueError("settle_time and home_noise must be >= 0")
        if self.render_backend not in ("auto", "gl", "raycast"):
            raise ValueError(f"unknown render_backend {self.render_backend!r}; choose from auto, gl, raycast")


ACTION_SPACE = ActionSpace("joint_targets", dim=8, gripper_index=7, gripper_open=1.0, gripper_closed=0.0,
                           num_joints=7, urdf_path=robot.URDF_PATH, ee_link=robot.EE_LINK)


class TabletopEnv:
    """See the module docstring. Build with :func:`make_env` (or ``sim.make_world``); it is the
    tabletop implementation of ``sim.world.World``."""

    action_space = ACTION_SPACE
    cameras = CAMERAS
    # the box perception keeps keypoints in: the table in front of the robot (top at z = 0),
    # keeping the robot's own base out
    workspace_bounds = [[0.12, 1.1], [-0.8, 0.8], [-0.02, 0.6]]

    def __init__(self, config: EnvConfig | None = None, targets: dict[str, str] | str | None = None):
        self.config = config or EnvConfig()
        self.task_def = get_task(self.config.task)
        self._perturb = get_perturbation(self.config.perturbation)
        self._default_targets = targets
        self.n_substeps = int(round(self.config.control_dt / self.config.physics_dt))
        self.model: mujoco.MjModel | None = None
        self.data: mujoco.MjData | None = None
        self._signature = None
        self._renderer: SceneRenderer | None = None
        self._next_seed = self.config.seed
        self.reset(seed=self.config.seed)

    # ------------------------------------------------------------------ properties
    @property
    def control_dt(self) -> float:
        return self.config.control_dt

    @property
    def physics_dt(self) -> float:
        return self.config.physics_dt

    @property
    def objects(self) -> dict[str, str]:
        """{object name: MuJoCo body name} of this episode's objects, slot order."""
        return {o.name: o.body for o in self._specs}

    @property
    def object_specs(self) -> list[ObjectSpec]:
        return list(self._specs)

    @property
    def robot_base(self) -> RobotBase:
        """The arm's base body (``link0``) as the model places it: the world origin, facing +x."""
        return RobotBase.of_body(self.model, self.data, robot.ROBOT_ROOT_BODY)

    # ------------------------------------------------------------------ reset
    def reset(self, seed: int | None = None, targets: dict[str, str] | str | None = None) -> dict:
        """Rebuild the seeded scene and return the first observation.

        seed: None takes the next seed (config.seed, +1 per reset). targets: None keeps the
        env's targets (task defaults unless given to make_env), "random" draws them uniformly
        from the task's candidates with the episode seed, a name sets the main target ("blue
        cube"), a dict sets roles ({"cube": ..., "plate": ...}).
        """
        seed = self._next_seed if seed is None else int(seed)
        self._next_seed = seed + 1
        self.episode_seed = seed
        targets = self._default_targets if targets is None else targets
        targets = self.task_def.resolve_targets(targets, np.random.default_rng([seed, 2]))
        self.task: Task = self.task_def.make_task(targets)

        scenario = self._scenario(seed, targets)
        self._specs = scenario.objects
        scene = SceneSpec(scenario.objects, scenario.layout, self.config.camera)
        self.scene = scene
        if scene.signature() != self._signature:
            self._build(scene)
        self._reset_data(scene, np.random.default_rng([seed, 3]))
        return self.observation()

    def _scenario(self, seed: int, targets: dict[str, str]) -> Scenario:
        objects = self.task_def.objects()
        layout = sample_layout(objects, {o.name: TRAIN_REGION for o in objects},
                               np.random.default_rng([seed, 0]), self.config.layout)
        nominal = Scenario(objects, layout, targets)
        pert_id = sorted(PERTURBATIONS).index(self.config.perturbation)
        return self._perturb(nominal, np.random.default_rng([seed, 1, pert_id]), self.config.layout)

    def _build(self, scene: SceneSpec) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
        self.spec = build_spec(scene)
        self.spec.option.timestep = self.config.physics_dt
        self.model = self.spec.compile()
        self.data = mujoco.MjData(self.model)
        self._signature = scene.signature()
        m = self.model
        self._arm_qadr = np.array([m.jnt_qposadr[m.joint(n).id] for n in robot.JOINT_NAMES])
        self._arm_dadr = np.array([m.jnt_dofadr[m.joint(n).id] for n in robot.JOINT_NAMES])
        self._finger_qadr = np.array([m.jnt_qposadr[m.joint(n).id] for n in robot.FINGER_JOINT_NAMES])
        self._act = np.array([m.actuator(n).id for n in robot.ACTUATOR_NAMES])
        self._ee_site = m.site(robot.EE_LINK).id
        self._body_id = {o.name: m.body(o.body).id for o in scene.objects}
        # geom -> owner: object name, "table" or "robot"
        robot_bodies = _subtree(m, m.body(robot.ROBOT_ROOT_BODY).id)
        self.geom_to_object: dict[int, str] = {}
        body_owner = {b: name for name, b in self._body_id.items()}
        for g in range(m.ngeom):
            b = int(m.geom_bodyid[g])
            if b in robot_bodies:
                self.geom_to_object[g] = "robot"
            elif b in body_owner:
                self.geom_to_object[g] = body_owner[b]
            elif mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g) == "table":
                self.geom_to_object[g] = "table"
        gripper_bodies = {m.body(n).id for n in (robot.HAND_BODY, *robot.FINGER_BODIES)}
        # owner index per geom for vectorised contact checks: -1 none, -2 gripper, k object k
        self._names = [o.name for o in scene.objects]
        self._geom_owner = np.full(m.ngeom, -1, dtype=np.int64)
        for g in range(m.ngeom):
            b = int(m.geom_bodyid[g])
            if b in gripper_bodies:
                self._geom_owner[g] = -2
            elif b in body_owner:
                self._geom_owner[g] = self._names.index(body_owner[b])
        self._left_pad = {g for g in range(m.ngeom) if m.geom_bodyid[g] == m.body(robot.FINGER_BODIES[0]).id}
        self._right_pad = {g for g in range(m.ngeom) if m.geom_bodyid[g] == m.body(robot.FINGER_BODIES[1]).id}
        self._kinds = np.array([o.kind for o in scene.objects], dtype=np.float32)

    def _reset_data(self, scene: SceneSpec, rng: np.random.Generator) -> None:
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        home = np.array(robot.HOME_QPOS)
        if self.config.home_noise > 0:
            home = np.clip(home + rng.normal(0, self.config.home_noise, 7),
                           robot.JOINT_LIMITS[:, 0], robot.JOINT_LIMITS[:, 1])
        d.qpos[self._arm_qadr] = home
        d.qpos[self._finger_qadr] = robot.FINGER_MAX_OPENING
        for obj in scene.objects:
            place = scene.layout[obj.name]
            pos = np.array([place.x, place.y, obj.rest_height])
            quat = np.array([np.cos(place.yaw / 2), 0, 0, np.sin(place.yaw / 2)])
            b = self._body_id[obj.name]
            if obj.movable:
                jnt = m.body_jntadr[b]
                adr = m.jnt_qposadr[jnt]
                d.qpos[adr:adr + 3] = pos
                d.qpos[adr + 3:adr + 7] = quat
            else:
                m.body_pos[b] = pos
                m.body_quat[b] = quat
        d.ctrl[self._act[:7]] = home
        d.ctrl[self._act[7]] = robot.gripper_target(robot.GRIPPER_OPEN)
        mujoco.mj_forward(m, d)
        n_settle = int(round(self.config.settle_time / self.config.physics_dt))
        if n_settle:
            mujoco.mj_step(m, d, nstep=n_settle)
            mujoco.mj_forward(m, d)
        self.steps = 0
        self.first_touched: str | None = None
        self.first_grasped: str | None = None
        self.last_action = np.concatenate([home, [robot.GRIPPER_OPEN]])

    # ------------------------------------------------------------------ stepping
    def step(self, action) -> dict:
        """Apply one 10 Hz action (8,) and return the next observation."""
        action = np.asarray(action, dtype=float).reshape(-1)
        if action.shape != (8,):
            raise ValueError(f"action must have 8 entries (7 joint targets + gripper), got {action.shape}")
        if not np.all(np.isfinite(action)):
            raise ValueError(f"action has non-finite entries: {action}")
        m, d = self.model, self.data
        q = np.clip(action[:7], robot.JOINT_LIMITS[:, 0], robot.JOINT_LIMITS[:, 1])
        d.ctrl[self._act[:7]] = q
        d.ctrl[self._act[7]] = robot.gripper_target(action[7])
        self.last_action = np.concatenate([q, [np.clip(action[7], 0.0, 1.0)]])
        for _ in range(self.n_substeps):
            mujoco.mj_step(m, d)
            if self.first_touched is None:
                self._track_touch()
        # mj_step leaves positions-derived quantities one substep behind qpos; refresh them so
        # observations, contacts and renders all describe the same state
        mujoco.mj_forward(m, d)
        if self.first_grasped is None:
            self._track_grasp()
        self.steps += 1
        return self.observation()

    def _contact_pairs(self) -> np.ndarray:
        """Active contacts as owner pairs (ncon, 2) (see _geom_owner)."""
        ncon = self.data.ncon
        if ncon == 0:
            return np.zeros((0, 2), dtype=np.int64)
        return self._geom_owner[self.data.contact.geom[:ncon]]

    def _track_touch(self) -> None:
        pairs = self._contact_pairs()
        if not len(pairs):
            return
        grip = (pairs == -2).any(axis=1)
        for a, b in pairs[grip]:
            k = a if a >= 0 else b
            if k >= 0 and self._specs[k].kind == 0:
                self.first_touched = self._names[k]
                return

    def _track_grasp(self) -> None:
        for obj in self._specs:
            if obj.kind != 0:
                continue
            left, right = self._finger_contacts(obj.name)
            lifted = self.object_position(obj.name)[2] > obj.rest_height + LIFT_HEIGHT
            if left and right and lifted:
                self.first_grasped = obj.name
                return

    def _finger_contacts(self, name: str) -> tuple[bool, bool]:
        d = self.data
        b = self._body_id[name]
        left = right = False
        for i in range(d.ncon):
            g1, g2 = d.contact.geom[i]
            for ga, gb in ((g1, g2), (g2, g1)):
                if self.model.geom_bodyid[gb] == b:
                    left |= int(ga) in self._left_pad
                    right |= int(ga) in self._right_pad
        return left, right

    # ------------------------------------------------------------------ state queries
    def observation(self) -> dict[str, np.ndarray]:
        d = self.data
        objs = np.zeros((MAX_OBJECTS, 4), dtype=np.float32)
        mask = np.zeros(MAX_OBJECTS, dtype=np.float32)
        for k, obj in enumerate(self._specs[:MAX_OBJECTS]):
            objs[k, :3] = d.xpos[self._body_id[obj.name]]
            objs[k, 3] = obj.kind
            mask[k] = 1.0
        return {
            "qpos": d.qpos[self._arm_qadr].astype(np.float32),
            "gripper": np.array([robot.gripper_opening(d.qpos[self._finger_qadr])], dtype=np.float32),
            "ee_pos": self.ee_position().astype(np.float32),
            "objects": objs,
            "object_mask": mask,
        }

    def success(self) -> bool:
        return bool(self.task_def.success(self))

    def outcome(self) -> dict:
        return self.task_def.outcome(self)

    def decided(self) -> bool:
        """The outcome is final: success, or a complete behavior on some object (a cube was
        touched; a grasped cube was released on a plate)."""
        return self.success() or self.task_def.behavior_complete(self.outcome())

    @staticmethod
    def gripper_opening(obs: dict[str, np.ndarray]) -> float:
        """The observed gripper opening, 0 closed .. 1 open."""
        return float(obs["gripper"][0])

    def last_sent(self) -> np.ndarray:
        """The arm joint targets ``(7,)`` of the last step as sent (clipped to the joint limits);
        before the first step, the observed joint angles (float32, as the policy sees them)."""
        if self.steps:
            return self.last_action[:7]
        return self.observation()["qpos"].astype(np.float64)

    def physics_state(self) -> dict[str, np.ndarray]:
        """What a recording stores per step: ``qpos``, ``qvel``, ``ctrl`` (copies)."""
        return {"qpos": self.data.qpos.copy(), "qvel": self.data.qvel.copy(), "ctrl": self.data.ctrl.copy()}

    def ee_position(self) -> np.ndarray:
        """TCP (site "ee") in the world frame (3,) [m]."""
        return self.data.site_xpos[self._ee_site].copy()

    def ee_rotation(self) -> np.ndarray:
        """TCP orientation (3, 3), columns = site axes in the world frame (z points out of the hand)."""
        return self.data.site_xmat[self._ee_site].reshape(3, 3).copy()

    def arm_qpos(self) -> np.ndarray:
        return self.data.qpos[self._arm_qadr].copy()

    def arm_qvel(self) -> np.ndarray:
        return self.data.qvel[self._arm_dadr].copy()

    def _check_object(self, name: str) -> int:
        if name not in self._body_id:
            raise ValueError(f"no object {name!r} in this scene; objects: {list(self._body_id)}")
        return self._body_id[name]

    def object_position(self, name: str) -> np.ndarray:
        """Body origin (bounding-box centre) of an object in the world (3,) [m]."""
        return self.data.xpos[self._check_object(name)].copy()

    def object_rotation(self, name: str) -> np.ndarray:
        return self.data.xmat[self._check_object(name)].reshape(3, 3).copy()

    def object_velocity(self, name: str) -> np.ndarray:
        """Linear velocity of the object's origin (3,) [m/s] (zero for static plates)."""
        b = self._check_object(name)
        vel = np.zeros(6)
        mujoco.mj_objectVelocity(self.model, self.data, mujoco.mjtObj.mjOBJ_BODY, b, vel, 0)
        return vel[3:].copy()

    def objects_of_kind(self, kind: str) -> list[str]:
        """Names of the objects of kind "cube", "plate" or "other"."""
        if kind not in KIND_NAMES.values():
            raise ValueError(f"unknown kind {kind!r}; choose from {list(KIND_NAMES.values())}")
        return [o.name for o in self._specs if KIND_NAMES[o.kind] == kind]

    def in_contact(self, a: str, b: str) -> bool:
        """Whether objects ``a`` and ``b`` (names) touch now."""
        ka, kb = self._names.index(a), self._names.index(b)
        pairs = self._contact_pairs()
        return bool(((pairs[:, 0] == ka) & (pairs[:, 1] == kb) | (pairs[:, 0] == kb) & (pairs[:, 1] == ka)).any())

    def gripper_contacts(self, name: str) -> bool:
        """Whether the hand or a finger touches object ``name`` now."""
        k = self._names.index(name)
        pairs = self._contact_pairs()
        return bool(((pairs[:, 0] == -2) & (pairs[:, 1] == k) | (pairs[:, 1] == -2) & (pairs[:, 0] == k)).any())

    def warnings(self) -> dict[str, int]:
        """Non-zero MuJoCo warning counters since the last reset, by name."""
        out = {}
        for i, w in enumerate(self.data.warning):
            if w.number:
                out[mujoco.mjtWarning(i).name] = int(w.number)
        return out

    def get_state(self) -> dict:
        return {"qpos": self.data.qpos.tolist(), "qvel": self.data.qvel.tolist(),
                "ctrl": self.data.ctrl.tolist(), "episode_seed": self.episode_seed,
                "targets": dict(self.task.targets)}

    def set_state(self, state: dict) -> None:
        """Restore qpos/qvel (and ctrl if present) of this scene; reset to the same seed first
        to restore a scene from another env."""
        d = self.data
        for key, arr in (("qpos", d.qpos), ("qvel", d.qvel), ("ctrl", d.ctrl)):
            if key not in state:
                if key == "ctrl":
                    continue
                raise ValueError(f"state needs {key!r}")
            values = np.asarray(state[key], dtype=float)
            if values.shape != arr.shape:
                raise ValueError(f"state[{key!r}] has shape {values.shape}, this scene needs {arr.shape}")
            arr[:] = values
        mujoco.mj_forward(self.model, d)

    def scene_xml(self) -> str:
        """MJCF of the current scene with objects at their reset layout (self-contained)."""
        for obj in self._specs:
            place = self.scene.layout[obj.name]
            body = self.spec.body(obj.body)
            body.pos = [place.x, place.y, obj.rest_height]
            body.quat = [np.cos(place.yaw / 2), 0, 0, np.sin(place.yaw / 2)]
        return self.spec.to_xml()

    # ------------------------------------------------------------------ geometry & rendering
    def object_mesh(self, name: str) -> trimesh.Trimesh:
        """True surface of an object in the world frame at its current pose."""
        b = self._check_object(name)
        spec = self._specs[self._names.index(name)]
        mesh = shape_mesh(spec.shape).copy()
        T = np.eye(4)
        T[:3, :3] = self.data.xmat[b].reshape(3, 3)
        T[:3, 3] = self.data.xpos[b]
        mesh.apply_transform(T)
        return mesh

    def camera(self, name: str = "front", width: int = 320, height: int = 240) -> CameraParams:
        """Intrinsics and extrinsics (OpenCV convention) of camera ``name`` now."""
        if name not in CAMERAS:
            raise ValueError(f"unknown camera {name!r}; choose from {list(CAMERAS)}")
        return camera_params(self.model, self.data, name, width, height)

    def render(self, camera: str = "front", width: int = 320, height: int = 240,
               modalities: tuple[str, ...] = ("rgb", "depth", "seg")) -> dict[str, np.ndarray]:
        """{"rgb": (H,W,3) uint8, "depth": (H,W) float32 m (0 = nothing), "seg": (H,W) int32 geom id or -1}."""
        if camera not in CAMERAS:
            raise ValueError(f"unknown camera {camera!r}; choose from {list(CAMERAS)}")
        if self._renderer is None:
            self._renderer = SceneRenderer(self.model, backend=self.config.render_backend)
        return self._renderer.render(self.data, camera, width, height, modalities)

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None


def _subtree(model: mujoco.MjModel, root: int) -> set[int]:
    out = {root}
    for b in range(model.nbody):
        p = b
        while p > 0:
            if p == root:
                out.add(b)
                break
            p = int(model.body_parentid[p])
    return out


def make_env(task: str | None = None, perturbation: str | None = None, seed: int | None = None, *,
             targets: dict[str, str] | str | None = None, config: EnvConfig | None = None,
             **overrides) -> TabletopEnv:
    """Build a :class:`TabletopEnv` (already reset with ``seed``).

    task / perturbation / seed default to ``config``'s (or EnvConfig's) values; unknown names
    raise ValueError listing the valid ones. ``overrides`` set other EnvConfig fields.
    """
    for key, value in (("task", task), ("perturbation", perturbation), ("seed", seed)):
        if value is not None:
            overrides[key] = value
    return TabletopEnv(dataclasses.replace(config or EnvConfig(), **overrides), targets=targets)


def tabletop_targets(task: str, instruction: str = "", explicit: dict[str, str] | None = None
                     ) -> dict[str, str] | None:
    """Explicit targets (checked against the task's candidates), else the ones the task reads
    from ``instruction`` (``TaskDef.targets_from_instruction``), else None (its defaults)."""
    tdef = get_task(task)
    if explicit:
        return tdef.resolve_targets(dict(explicit))
    return tdef.targets_from_instruction(instruction) if instruction else None


def make_tabletop_world(task: str, perturbation: str, seed: int, *, instruction: str = "",
                        targets: dict[str, str] | None = None, config: EnvConfig | None = None) -> TabletopEnv:
    """The ``sim.world`` factory of the tabletop (targets as ``tabletop_targets`` reads them)."""
    return make_env(task, perturbation, seed, targets=tabletop_targets(task, instruction, targets),
                    config=config)
