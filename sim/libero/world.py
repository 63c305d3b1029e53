"""``LiberoWorld``: one LIBERO / LIBERO-PRO task behind the world seam (``sim.world.World``).

The benchmark's own environment (``libero.libero.envs.OffScreenRenderEnv``, robosuite 1.4,
OSC_POSE controller at 20 Hz) runs the physics; this class adds what the runner and perception
need and nothing that changes the benchmark:

- reset = ``env.reset()`` + ``env.set_init_state(official init state)`` + ``SETTLE_STEPS``
  no-op steps with the gripper open (objects settle, as in LIBERO's own evaluation);
- success is the benchmark's ``env._check_success()`` (the BDDL goal predicates); with targets
  other than the BDDL goal's, the same ``On`` predicate of LIBERO on those objects;
- renders (RGB, z-depth, geom segmentation) with MuJoCo's own renderer on the env's model and
  data, robosuite's visual geoms only, shadows off, only when asked;
- the observation the frozen policies see has the tabletop's layout (``qpos (7,)``,
  ``gripper (1,)`` opening 0..1, ``ee_pos (3,)``, ``objects (MAX_OBJECTS, 4)`` rows
  ``[x, y, z, kind]`` with kind 0 bowl (the graspable kind of the task), 1 plate, 2 other,
  ``object_mask (MAX_OBJECTS,)``).

Object names are readable ("black bowl 1", "plate", "ramekin", "cookie box", "wooden cabinet",
"stove"); the articulated fixtures' parts are objects perception may ground too ("wooden cabinet
top drawer handle", "stove knob": ``sim.libero.parts``), with their own geoms in
``geom_to_object``, but no observation slot. Objects of one kind are numbered and slotted by
their position at reset (x, then y), not by LIBERO's ids: in libero_spatial the goal's bowl is
always ``akita_black_bowl_1``, and a slot order or name taken from the ids would hand the
target to a language-free policy (and to a VLM) for free. The world resolves which named
object the task's goal means (``task.targets``), from the BDDL goal.

Action: ``(7,)`` in [-1, 1]: EE delta position (3), delta rotation (3, axis-angle), gripper
(-1 open, 1 closed). ``DELTA_SCALE`` metres of EE motion per unit per control step is measured
by ``measure_delta_scale`` (and checked by the tests), not taken from the controller's
``output_max``: OSC only moves part of the commanded 5 cm per step.
"""

from __future__ import annotations

import contextlib
import io
import logging
import re
from dataclasses import dataclass

import mujoco
import numpy as np

from sim.camera import CameraParams, camera_params
from sim.libero.parts import VISUAL_GROUP, fixture_parts
from sim.tasks import Task
from sim.world import ActionSpace, RobotBase

logger = logging.getLogger(__name__)

MAX_OBJECTS = 8                         # libero_spatial: 5 objects + 2 fixtures (tabletop: 6)
SETTLE_STEPS = 10
CONTROL_DT = 0.05                       # robosuite control_freq 20 Hz
# measured: steady EE speed per unit position command (sim.libero.world.measure_delta_scale,
# libero_spatial/0 init 0, |a| = 0.25 and 0.5 along x, y, z: 0.01278 .. 0.01308 m)
DELTA_SCALE = 0.0129
ACTION_SPACE = ActionSpace(kind="ee_delta", dim=7, gripper_index=-1, gripper_open=-1.0,
                           gripper_closed=1.0, delta_scale=DELTA_SCALE)
# LIBERO's evaluation horizons (max steps per episode) by suite family
HORIZONS = {"libero_spatial": 220, "libero_object": 280, "libero_goal": 300, "libero_10": 520,
            "libero_90": 400}
CAMERA_ALIASES = {"front": "agentview", "wrist": "robot0_eye_in_hand"}
KIND_BOWL, KIND_PLATE, KIND_OTHER = 0, 1, 2
FINGER_GAP_MAX = 0.08                   # Panda finger separation when fully open [m]
LIFT_HEIGHT = 0.03                      # a bowl counts as grasped once this far above its rest
# readable names of LIBERO object categories (the id's trailing _N is dropped)
READABLE = {
    "akita_black_bowl": "black bowl", "glazed_rim_porcelain_ramekin": "ramekin",
    "cookies": "cookie box", "plate": "plate", "wooden_cabinet": "wooden cabinet",
    "flat_stove": "stove", "white_cabinet": "white cabinet", "wine_bottle": "wine bottle",
}


def readable_category(libero_name: str) -> str:
    """``"akita_black_bowl_2"`` -> ``"black bowl"``; unknown ids lose the suffix and underscores."""
    base = re.sub(r"_\d+$", "", libero_name)
    return READABLE.get(base, base.replace("_", " "))


def object_kind(libero_name: str) -> int:
    base = re.sub(r"_\d+$", "", libero_name)
    if "bowl" in base:
        return KIND_BOWL
    if "plate" in base:
        return KIND_PLATE
    return KIND_OTHER


def _articulation(inner, obj: LiberoObject) -> dict:
    """The LIBERO object's ``object_properties["articulation"]`` (``{}`` without one)."""
    props = getattr(inner.get_object(obj.libero_name), "object_properties", None) or {}
    return dict(props.get("articulation") or {})


@dataclass(frozen=True)
class LiberoObject:
    """One named object of the scene: readable name, LIBERO id, MuJoCo body, kind, fixture?"""

    name: str
    libero_name: str
    body: str
    body_id: int
    kind: int
    fixture: bool


class LiberoWorld:
    """A LIBERO task at one official init state; see the module docstring."""

    action_space = ACTION_SPACE
    # the box perception keeps keypoints in: the table in front of the robot (top at z ~ 0.9 m),
    # up to the cabinet's top; the robot's own base stays out
    workspace_bounds = [[-0.55, 0.35], [-0.5, 0.5], [0.86, 1.5]]

    def __init__(self, suite: str, index: int, seed: int = 0, *, instruction: str = "",
                 targets: dict[str, str] | str | None = None, task_name: str | None = None,
                 perturbation: str = "none", init_state: int | None = None,
                 settle_steps: int = SETTLE_STEPS, horizon: int | None = None):
        from libero.libero import benchmark
        from libero.libero.envs import OffScreenRenderEnv

        with contextlib.redirect_stdout(io.StringIO()):  # LIBERO prints its task order
            bench = benchmark.get_benchmark_dict()[suite]()
        if not 0 <= index < bench.n_tasks:
            raise ValueError(f"{suite} has tasks 0..{bench.n_tasks - 1}, got {index}")
        self.suite, self.index, self.perturbation = suite, index, perturbation
        self.task_name = task_name or f"{suite}/{index}"
        self.bench_task = bench.tasks[index]
        self.bddl_file = bench.get_task_bddl_file_path(index)
        self.init_states = np.asarray(bench.get_task_init_states(index))
        self.settle_steps = int(settle_steps)
        family = next((k for k in HORIZONS if suite.startswith(k)), "libero_90")
        self._horizon = int(horizon or HORIZONS[family])
        self.env = OffScreenRenderEnv(bddl_file_name=self.bddl_file, use_camera_obs=False,
                                      has_offscreen_renderer=False, hard_reset=False,
                                      ignore_done=True)
        self.env.seed(int(seed))
        self._renderers: dict[tuple[int, int], mujoco.Renderer] = {}
        self._option = mujoco.MjvOption()
        self._option.geomgroup[:] = 0
        self._option.geomgroup[1] = 1              # robosuite: group 1 visual, 0 collision
        self._option.sitegroup[:] = 0
        self._instruction_arg = instruction
        self._targets_arg = targets
        self.reset(seed, init_state=init_state)

    # ------------------------------------------------------------------ episode
    @property
    def inner(self):
        """The robosuite/LIBERO environment (``BDDLBaseDomain``)."""
        return self.env.env

    @property
    def model(self) -> mujoco.MjModel:
        return self.inner.sim.model._model

    @property
    def data(self) -> mujoco.MjData:
        return self.inner.sim.data._data

    @property
    def control_dt(self) -> float:
        return CONTROL_DT

    @property
    def robot_base(self) -> RobotBase:
        """The arm's base body (robosuite's ``robot0_base``) as the model places it: about
        (-0.66, 0, 0.91) facing +x, not the world origin."""
        return RobotBase.of_body(self.model, self.data, self.inner.robots[0].robot_model.root_body)

    def reset(self, seed: int = 0, *, init_state: int | None = None,
              targets: dict[str, str] | str | None = None) -> dict[str, np.ndarray]:
        """Official init state ``init_state`` (default ``seed % len(init_states)``), settled."""
        n = len(self.init_states)
        self.episode_seed = int(seed)
        self.init_index = int(seed % n if init_state is None else init_state)
        if not 0 <= self.init_index < n:
            raise ValueError(f"{self.task_name} has init states 0..{n - 1}, got {self.init_index}")
        self.env.reset()
        self._obs = self.env.set_init_state(self.init_states[self.init_index])
        self._last = ACTION_SPACE.open_gripper(np.zeros(7))
        for _ in range(self.settle_steps):
            self._obs, _, _, _ = self.env.step(self._last)
        self.steps = 0
        self._index_objects()
        self.task = self._make_task(self._targets_arg if targets is None else targets, seed)
        self._rest_z = {o.name: float(self.data.xpos[o.body_id][2]) for o in self._objects}
        self.first_grasped: str | None = None
        self._success = self._check_success()
        return self.observation()

    def _index_objects(self) -> None:
        inner, m = self.inner, self.model
        entries = [(k, False) for k in inner.objects_dict] + [(k, True) for k in inner.fixtures_dict]
        pos = {k: self.data.xpos[inner.obj_body_id[k]].copy() for k, _ in entries}
        by_cat: dict[str, list[str]] = {}
        for k, _ in entries:
            by_cat.setdefault(readable_category(k), []).append(k)
        name_of: dict[str, str] = {}
        for cat, ids in by_cat.items():
            if len(ids) == 1:
                name_of[ids[0]] = cat
                continue
            ordered = sorted(ids, key=lambda k: (round(float(pos[k][0]), 3), round(float(pos[k][1]), 3)))
            for j, k in enumerate(ordered):
                name_of[k] = f"{cat} {j + 1}"
        objs = []
        for k, fixture in entries:
            bid = int(inner.obj_body_id[k])
            objs.append(LiberoObject(name_of[k], k, mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, bid),
                                     bid, object_kind(k), fixture))
        # slots: movable objects by kind (bowls, plates, others), then fixtures; same-kind by name
        objs.sort(key=lambda o: (o.fixture, o.kind, o.name))
        self._objects = objs
        self._by_name = {o.name: o for o in objs}
        self._by_libero = {o.libero_name: o for o in objs}
        roots = {o.body_id: o.name for o in objs}
        g2o: dict[int, str] = {}
        for g in range(m.ngeom):
            b = int(m.geom_bodyid[g])
            while b > 0 and b not in roots:
                b = int(m.body_parentid[b])
            if b in roots:
                g2o[g] = roots[b]
        self._geom_owners = g2o
        self._parts = [p for o in objs if o.fixture
                       for p in fixture_parts(m, self.data, o.body_id, o.name, _articulation(inner, o))]
        self._geom_to_object = {**g2o, **{g: p.name for p in self._parts for g in p.geoms}}

    def _goal(self) -> list[list[str]]:
        return [list(p) for p in self.inner.parsed_problem["goal_state"]]

    def _make_task(self, targets, seed: int) -> Task:
        goal = self._goal()
        self._goal_targets: dict[str, str] = {}
        if len(goal) == 1 and goal[0][0].lower() == "on" and len(goal[0]) == 3:
            obj, support = goal[0][1], goal[0][2]
            if obj in self._by_libero and support in self._by_libero:
                role = "bowl" if object_kind(obj) == KIND_BOWL else "object"
                self._goal_targets = {role: self._by_libero[obj].name,
                                      "plate" if object_kind(support) == KIND_PLATE else "support":
                                          self._by_libero[support].name}
        if targets in (None, "", "goal"):
            chosen = dict(self._goal_targets)
        elif targets == "random":
            if not self._goal_targets:
                raise ValueError(f"{self.task_name}: random targets need a single 'on' goal, got {goal}")
            role, support_role = list(self._goal_targets)
            same = [o.name for o in self._objects if not o.fixture
                    and o.kind == self._by_name[self._goal_targets[role]].kind]
            rng = np.random.default_rng(seed)
            chosen = {role: same[int(rng.integers(len(same)))],
                      support_role: self._goal_targets[support_role]}
        elif isinstance(targets, dict):
            unknown = [v for v in targets.values() if v not in self._by_name]
            if unknown:
                raise ValueError(f"no object named {unknown} in {self.task_name}; objects: "
                                 f"{sorted(self._by_name)}")
            if self._goal_targets and set(targets) != set(self._goal_targets):
                raise ValueError(f"{self.task_name} has roles {sorted(self._goal_targets)}, got "
                                 f"{sorted(targets)}")
            chosen = dict(targets)
        else:
            raise ValueError(f"targets must be a dict, 'goal' or 'random', got {targets!r}")
        instruction = self._instruction_arg or self.benchmark_instruction
        return Task(name=self.task_name, instruction=instruction, targets=chosen, horizon=self._horizon)

    @property
    def benchmark_instruction(self) -> str:
        """The instruction the benchmark gives. LIBERO's is its task's ``language`` (from the BDDL
        file's name; the file's own ``:language`` line is a different phrasing). LIBERO-PRO's
        ``_lan`` and ``_task`` variants keep the file names and put their new instruction in the
        ``:language`` line (``libero_goal_task/0`` opens the *bottom* drawer), so theirs is that."""
        if not self.suite.endswith(("_lan", "_task")):
            return self.bench_task.language
        words = self.inner.parsed_problem.get("language_instruction") or self.bench_task.language
        return (words if isinstance(words, str) else " ".join(words)).lower()

    def step(self, action: np.ndarray) -> dict[str, np.ndarray]:
        """One 20 Hz control step of ``action (7,)`` (clipped to [-1, 1])."""
        a = np.clip(np.asarray(action, dtype=np.float64).reshape(-1), -1.0, 1.0)
        if a.shape != (7,):
            raise ValueError(f"a LIBERO action is (7,), got {np.shape(action)}")
        self._obs, _, _, _ = self.env.step(a)
        self._last = a
        self.steps += 1
        self._track_grasp()
        self._success = self._check_success()
        return self.observation()

    # ------------------------------------------------------------------ judging
    def _on(self, obj: str, support: str) -> bool:
        """LIBERO's own ``On(obj, support)`` predicate, on readable names."""
        states = self.inner.object_states_dict
        a, b = self._by_name[obj].libero_name, self._by_name[support].libero_name
        return bool(states[b].check_ontop(states[a]))

    def _check_success(self) -> bool:
        if self.task.targets == self._goal_targets:
            return bool(self.inner._check_success())
        obj, support = list(self.task.targets.values())[:2]
        return self._on(obj, support)

    def _gripper_touches(self, name: str) -> bool:
        inner = self.inner
        return bool(inner._check_grasp(gripper=inner.robots[0].gripper,
                                       object_geoms=inner.get_object(self._by_name[name].libero_name)))

    def _track_grasp(self) -> None:
        if self.first_grasped is not None:
            return
        for o in self._objects:
            if o.fixture or o.kind != KIND_BOWL:
                continue
            if self.data.xpos[o.body_id][2] > self._rest_z[o.name] + LIFT_HEIGHT and self._gripper_touches(o.name):
                self.first_grasped = o.name
                return

    def success(self) -> bool:
        return bool(self._success)

    def outcome(self) -> dict:
        """``{"grasped": first bowl lifted in the gripper or None, "placed_on": the support the
        grasped bowl now rests on per LIBERO's On predicate, released, or None}``."""
        placed = None
        g = self.first_grasped
        if g is not None and not self._gripper_touches(g):
            for o in self._objects:
                if o.name != g and o.kind == KIND_PLATE and self._on(g, o.name):
                    placed = o.name
        return {"grasped": g, "placed_on": placed}

    def decided(self) -> bool:
        """Success, or a grasped bowl released onto a plate (right or wrong bowl)."""
        return self.success() or self.outcome()["placed_on"] is not None

    # ------------------------------------------------------------------ observation
    @property
    def objects(self) -> dict[str, str]:
        """{name: body name}: the scene's objects in slot order, then the fixtures' parts
        (drawer handles, knobs; ``parts``)."""
        return {**{o.name: o.body for o in self._objects}, **{p.name: p.body for p in self._parts}}

    @property
    def parts(self) -> dict[str, str]:
        """{part name: its fixture's name}: the perceivable parts of articulated fixtures
        (``sim.libero.parts``), e.g. "wooden cabinet top drawer handle" -> "wooden cabinet"."""
        return {p.name: p.owner for p in self._parts}

    @property
    def fixtures(self) -> tuple[str, ...]:
        """Names of the scene's fixtures (cabinet, stove: not movable)."""
        return tuple(o.name for o in self._objects if o.fixture)

    @property
    def libero_names(self) -> dict[str, str]:
        """{readable name: LIBERO object id}."""
        return {o.name: o.libero_name for o in self._objects}

    @property
    def geom_to_object(self) -> dict[int, str]:
        """{geom id: object or part name} for reading segmentation renders: a part's geoms are
        the part's, the rest of a fixture stays the fixture's (the masks are a partition)."""
        return dict(self._geom_to_object)

    @property
    def geom_owners(self) -> dict[int, str]:
        """{geom id: object name} with every geom of a fixture the fixture's, parts included
        (for the geometry of whole objects, as ``object_extent`` reads it)."""
        return dict(self._geom_owners)

    def object_position(self, name: str) -> np.ndarray:
        """Body origin of object ``name`` in the world (3,) [m] (LIBERO: the object's bottom)."""
        if name not in self._by_name:
            raise ValueError(f"no object {name!r} in {self.task_name}; objects: {sorted(self._by_name)}")
        return self.data.xpos[self._by_name[name].body_id].copy()

    def object_rotation(self, name: str) -> np.ndarray:
        """Orientation (3, 3) of object ``name``'s body in the world."""
        self.object_position(name)
        return self.data.xmat[self._by_name[name].body_id].reshape(3, 3).copy()

    def object_extent(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        """World-frame bounding box ``(lo (3,), hi (3,))`` of object ``name``'s visual meshes
        at its current pose (follows tilt, whatever the body origin's convention)."""
        self.object_position(name)
        m, d = self.model, self.data
        pts = []
        for g, owner in self._geom_owners.items():
            if owner != name or m.geom_type[g] != mujoco.mjtGeom.mjGEOM_MESH or m.geom_group[g] != VISUAL_GROUP:
                continue
            mid = m.geom_dataid[g]
            v = m.mesh_vert[m.mesh_vertadr[mid]: m.mesh_vertadr[mid] + m.mesh_vertnum[mid]]
            pts.append(v @ d.geom_xmat[g].reshape(3, 3).T + d.geom_xpos[g])
        if not pts:
            p = self.object_position(name)
            return p.copy(), p.copy()
        P = np.concatenate(pts)
        return P.min(0), P.max(0)

    def object_kind(self, name: str) -> int:
        return self._by_name[name].kind

    def ee_position(self) -> np.ndarray:
        return np.asarray(self._obs["robot0_eef_pos"], dtype=np.float64).copy()

    def ee_quat(self) -> np.ndarray:
        """EE orientation quaternion (x, y, z, w), robosuite's convention."""
        return np.asarray(self._obs["robot0_eef_quat"], dtype=np.float64).copy()

    def observation(self) -> dict[str, np.ndarray]:
        objs = np.zeros((MAX_OBJECTS, 4), dtype=np.float32)
        mask = np.zeros(MAX_OBJECTS, dtype=np.float32)
        for k, o in enumerate(self._objects[:MAX_OBJECTS]):
            objs[k, :3] = self.data.xpos[o.body_id]
            objs[k, 3] = o.kind
            mask[k] = 1.0
        fingers = np.asarray(self._obs["robot0_gripper_qpos"], dtype=np.float64)
        opening = np.clip((fingers[0] - fingers[1]) / FINGER_GAP_MAX, 0.0, 1.0)
        return {
            "qpos": np.asarray(self._obs["robot0_joint_pos"], dtype=np.float32),
            "gripper": np.array([opening], dtype=np.float32),
            "ee_pos": np.asarray(self._obs["robot0_eef_pos"], dtype=np.float32),
            "objects": objs,
            "object_mask": mask,
        }

    @staticmethod
    def gripper_opening(obs: dict[str, np.ndarray]) -> float:
        return float(obs["gripper"][0])

    def last_sent(self) -> np.ndarray:
        """The last action ``(7,)`` as sent (clipped); before the first step the settle action."""
        return self._last.copy()

    # ------------------------------------------------------------------ state
    def physics_state(self) -> dict[str, np.ndarray]:
        """``qpos``, ``qvel``, ``ctrl`` and robosuite's flattened ``sim_state`` (time, qpos, qvel:
        the format of LIBERO's init states; ``set_physics_state`` restores it)."""
        d = self.data
        return {"qpos": d.qpos.copy(), "qvel": d.qvel.copy(), "ctrl": d.ctrl.copy(),
                "sim_state": np.asarray(self.env.get_sim_state(), dtype=np.float64).copy()}

    def set_physics_state(self, state: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        """Restore a ``physics_state()`` of this task (as LIBERO restores an init state)."""
        self._obs = self.env.regenerate_obs_from_state(np.asarray(state["sim_state"], dtype=np.float64))
        self._success = self._check_success()
        return self.observation()

    # ------------------------------------------------------------------ cameras
    @property
    def cameras(self) -> tuple[str, ...]:
        names = tuple(self.model.camera(i).name for i in range(self.model.ncam))
        return tuple(CAMERA_ALIASES) + names

    def _camera_name(self, name: str) -> str:
        real = CAMERA_ALIASES.get(name, name)
        if mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_CAMERA, real) < 0:
            raise ValueError(f"unknown camera {name!r}; choose from {list(self.cameras)}")
        return real

    def camera(self, name: str = "front", width: int = 320, height: int = 240) -> CameraParams:
        """Intrinsics and extrinsics (OpenCV convention) of camera ``name`` now."""
        return camera_params(self.model, self.data, self._camera_name(name), width, height)

    def render(self, camera: str = "front", width: int = 320, height: int = 240,
               modalities: tuple[str, ...] = ("rgb", "depth", "seg")) -> dict[str, np.ndarray]:
        """{"rgb": (H,W,3) uint8, "depth": (H,W) float32 z-depth m (0 = nothing), "seg": (H,W)
        int32 geom id or -1}; visual geoms only, no shadows (LIBERO scenes: ~0.2 s a frame)."""
        bad = [m for m in modalities if m not in ("rgb", "depth", "seg")]
        if bad:
            raise ValueError(f"unknown modalities {bad}; choose from ['rgb', 'depth', 'seg']")
        cam = self._camera_name(camera)
        key = (int(width), int(height))
        if key not in self._renderers:
            try:
                self._renderers[key] = mujoco.Renderer(self.model, height=height, width=width)
            except Exception as err:  # noqa: BLE001 - mujoco raises several types here
                from sim.render import gl_error_message

                raise RuntimeError(gl_error_message(err)) from err
        r = self._renderers[key]
        r.update_scene(self.data, camera=cam, scene_option=self._option)
        r.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = 0
        r.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = 0
        from sim.render import read_modalities

        return read_modalities(r, self.model, modalities)

    def object_masks(self, frame: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        """{object or part name: (H, W) bool} from a render's ``seg`` (disjoint masks)."""
        seg = frame["seg"]
        out = {name: np.zeros(seg.shape, dtype=bool) for name in self.objects}
        ids = np.unique(seg[seg >= 0])
        for g in ids:
            name = self._geom_to_object.get(int(g))
            if name is not None:
                out[name] |= seg == g
        return out

    def close(self) -> None:
        for r in self._renderers.values():
            r.close()
        self._renderers.clear()
        if getattr(self, "env", None) is not None:
            self.env.close()
            self.env = None


def measure_delta_scale(world: LiberoWorld, magnitude: float = 0.5, steps: int = 30,
                        skip: int = 10) -> np.ndarray:
    """Metres of steady EE motion per unit of each position entry per step, ``(3,)`` (x, y, z).

    From the world's current init state, each axis in turn: command ``magnitude`` on that axis
    (gripper open) for ``steps`` steps and average the per-step displacement after the first
    ``skip`` (OSC's start-up lag). The world is reset to its init state before each axis and
    after the measurement.
    """
    out = np.zeros(3)
    for ax in range(3):
        world.reset(world.episode_seed, init_state=world.init_index)
        a = ACTION_SPACE.open_gripper(np.zeros(7))
        a[ax] = magnitude
        ps = [world.ee_position()]
        for _ in range(steps):
            world.step(a)
            ps.append(world.ee_position())
        d = np.diff(np.array(ps), axis=0)[skip:, ax]
        out[ax] = float(d.mean()) / magnitude
    world.reset(world.episode_seed, init_state=world.init_index)
    return out
