"""Another physics engine under hilo's tasks: the plumbing with a hand-written engine (what it
is given, what the task sees, errors), and MuJoCo against hilo-sim on a standing robot."""

import numpy as np
import pytest

import hilo
from hilo import _hilo, sim2sim


class Frozen:
    """Holds the robot where it is; counts steps and records what it is handed."""

    def __init__(self, model, terrain):
        self.steps, self.dts, self.mass, self.flat = 0, set(), None, terrain.is_flat()
        self.fail = False

    def step(self, q, v, q_des, qd_des, kp, kd, tau_ff, strength, force, torque, dt):
        if self.fail:
            raise RuntimeError("engine exploded")
        self.steps += 1
        self.dts.add(dt)
        assert len(q) == 19 and len(v) == 18 and len(q_des) == 12 and len(strength) == 12
        feet = np.zeros((4, 3))
        feet[:, 2] = 30.0  # every foot carries 30 N
        return q, np.zeros_like(v), kp * (q_des - q[7:]), feet

    def randomize(self, mass, com, inertia, friction):
        self.mass = mass


@pytest.fixture
def frozen_backend():
    engines = []

    def factory(model, terrain):
        engines.append(Frozen(model, terrain))
        return engines[-1]

    _hilo.set_physics_backend(factory)
    yield engines
    sim2sim.use_hilo()


def test_an_engine_steps_every_physics_step_and_the_task_sees_its_state(frozen_backend):
    envs = hilo.make_vec("velocity-tracking", num_envs=1)
    assert len(frozen_backend) == 1
    e = frozen_backend[0]
    assert e.flat and e.mass > 5.0  # told the (randomised) base mass at once
    q0 = envs.core.q(0).copy()
    envs.reset(seed=0)
    act = np.full((1, envs.single_action_space.shape[0]), 0.5, np.float32)
    n0 = e.steps
    for _ in range(3):
        envs.step(act)
    # one engine step per physics step: policy_dt / dt of them per policy step
    per_step = round(envs.core.policy_dt / min(e.dts))
    assert e.steps - n0 == 3 * per_step
    np.testing.assert_allclose(envs.core.q(0)[:3], q0[:3], atol=1e-12)  # frozen in place


def test_several_environments_each_get_their_own_engine(frozen_backend):
    # built on rayon's threads, each calling the Python factory (the GIL must be free)
    envs = hilo.make_vec("cajun", num_envs=3)
    assert len(frozen_backend) == 3 and len({id(e) for e in frozen_backend}) == 3
    envs.reset(seed=0)
    envs.step(np.zeros((3, envs.single_action_space.shape[0]), np.float32))
    assert all(e.steps > 0 for e in frozen_backend)


def test_an_engine_error_ends_the_episode_as_a_divergence(frozen_backend):
    envs = hilo.make_vec("velocity-tracking", num_envs=1)
    envs.reset(seed=0)
    frozen_backend[0].fail = True
    _, _, term, _, info = envs.step(np.zeros((1, 12), np.float32))
    assert term[0] and info["end_reason"][0] == "diverged"
    assert envs.core.diverged() == 1


def test_mujoco_and_hilo_stand_the_robot_at_the_same_height():
    pytest.importorskip("mujoco")

    def stand_height():
        envs = hilo.make_vec("velocity-tracking", num_envs=1)
        envs.reset(seed=0)
        for _ in range(50):  # 1 s of the zero action (the default pose under PD)
            envs.step(np.zeros((1, 12), np.float32))
        return envs.core.q(0)[2]

    hilo_z = stand_height()
    sim2sim.use_mujoco()
    try:
        mujoco_z = stand_height()
    finally:
        sim2sim.use_hilo()
    assert 0.2 < hilo_z < 0.4
    # soft (MuJoCo) against hard (hilo) contacts: a few millimetres of sink at most
    assert mujoco_z == pytest.approx(hilo_z, abs=0.01)


def test_the_mujoco_height_field_follows_hilos_terrain_in_x_and_y():
    mujoco = pytest.importorskip("mujoco")
    # value-noise ground varies along both axes; at the field's vertices (a 2 cm grid from its
    # corner) MuJoCo's ray heights must equal hilo's (MuJoCo's elevation rows run from +y to
    # -y: a flip would show errors of the amplitude's size)
    terrain = _hilo.Terrain('type = "rough"\namplitude = 0.08\nseed = 3')
    assert not terrain.is_flat()
    model = _hilo.Model("go1")
    e = sim2sim.MujocoEngine(model, terrain)

    def worst_vertex_error():
        d = mujoco.MjData(e.m)
        mujoco.mj_forward(e.m, d)
        floor = mujoco.mj_name2id(e.m, mujoco.mjtObj.mjOBJ_GEOM, "floor")
        gid = np.zeros(1, dtype=np.int32)
        (cx, cy), (hx, hy) = e.center, e.extent
        errors = []
        for i, j in [(10, 7), (150, 40), (151, 160), (400, 33), (620, 199), (799, 1), (512, 390)]:
            x, y = cx - hx + 0.02 * i, cy - hy + 0.02 * j
            dist = mujoco.mj_ray(e.m, d, np.array([x, y, 1.0]), np.array([0.0, 0.0, -1.0]), None, 1, -1, gid)
            assert gid[0] == floor
            errors.append(abs((1.0 - dist) - terrain.height(x, y)))
        return max(errors)

    assert worst_vertex_error() < 1e-5
    # a robot that walks towards the field's edge gets a field rebuilt around it
    before = e.center
    q = model.standing_configuration()
    q[0], q[1] = before[0] + e.extent[0] - 1.0, 2.5
    q[2] += terrain.height(q[0], q[1])
    cmd = np.zeros(12)
    e.step(q, np.zeros(18), q[7:], cmd, cmd, cmd, cmd, np.ones(12), [0, 0, 0], [0, 0, 0], 0.002)
    assert e.center != before and abs(e.center[1] - 2.5) < 1e-9
    assert worst_vertex_error() < 1e-5


@pytest.mark.parametrize("toml", [
    'type = "incline"\nangle = 0.2618',
    'type = "incline"\nangle = -0.2618',
    'type = "pyramid_stairs"\nstep_height = 0.1\nstep_depth = 0.3\nplatform = 0.6\nnum_steps = 12',
    'type = "pyramid_stairs"\nstep_height = -0.1\nstep_depth = 0.3\nplatform = 0.6\nnum_steps = 12',
    'type = "gap"\nstart_x = 1.0\nwidth = 0.5\ndepth = 1.0',
    'type = "pit"\nstart_x = 0.5\nlength = 1.2\ndepth = 0.3',
    'type = "step_up"\nstart_x = 1.0\nheight = 0.2',
    'type = "step_up"\nstart_x = 1.0\nheight = -0.2',
])
def test_inclines_stairs_gaps_pits_and_steps_are_built_exactly(toml):
    # planes and boxes instead of a height field: MuJoCo's ground equals hilo's everywhere
    mujoco = pytest.importorskip("mujoco")
    terrain = _hilo.Terrain(toml)
    e = sim2sim.MujocoEngine(_hilo.Model("go1"), terrain)
    assert e.center is None  # no height field
    d = mujoco.MjData(e.m)
    mujoco.mj_forward(e.m, d)
    trunk = 1
    worst = 0.0
    for x, y in np.random.default_rng(0).uniform(-5.0, 5.0, (200, 2)):
        dist = mujoco.mj_ray(e.m, d, np.array([x, y, 6.0]), np.array([0.0, 0.0, -1.0]), None, 1, trunk, np.zeros(1, dtype=np.int32))
        worst = max(worst, abs((6.0 - dist) - terrain.height(x, y)))
    assert worst < 1e-9, worst
