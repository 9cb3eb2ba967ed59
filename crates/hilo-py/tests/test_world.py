"""The simulator, models and controller from Python, checked against hand-computed physics
and against the Rust side's own numbers."""

import numpy as np
import pytest

import hilo
from hilo import _hilo


def test_builtin_models_and_a_urdf_round_trip(tmp_path):
    go1 = _hilo.Model("go1")
    assert (go1.nq, go1.nv, go1.nj) == (19, 18, 12)
    assert go1.name == "go1" and len(go1.joint_names) == 12
    path = tmp_path / "go1.urdf"
    path.write_text(go1.to_urdf())
    back = _hilo.Model.from_urdf(path)
    assert back.joint_names == go1.joint_names
    assert back.mass == pytest.approx(go1.mass, rel=1e-12)
    assert "<mujoco" in go1.to_mjcf()
    # a collision mesh that cannot be found is left out with a warning naming it
    meshy = go1.to_urdf().replace('<box size="0.3762 0.0935 0.114"/>', '<mesh filename="package://go1/meshes/missing_trunk.stl"/>', 1)
    assert "missing_trunk.stl" in meshy
    (tmp_path / "meshy.urdf").write_text(meshy)
    with pytest.warns(UserWarning, match="missing_trunk.stl"):
        _hilo.Model.from_urdf(tmp_path / "meshy.urdf")
    with pytest.raises(hilo.ModelError, match="nope"):
        _hilo.Model("nope")
    with pytest.raises(hilo.ModelError):
        _hilo.Model.from_urdf(tmp_path / "missing.urdf")


def test_free_fall_matches_g_t_squared_over_two():
    model = _hilo.Model("go1")
    world = _hilo.World(model, dt=0.001)
    q = model.standing_configuration()
    q[2] = 2.0  # far above the ground: no contact for the whole test
    world.reset(q, np.zeros(model.nv))
    world.set_command()  # motors off
    world.step(100)
    assert world.time == pytest.approx(0.1)
    # the joints are free but the base's centre of mass falls as a point mass would; with the
    # base origin off the centre of mass the drop still agrees to well under a millimetre here
    drop = 2.0 - world.q[2]
    assert drop == pytest.approx(0.5 * 9.81 * 0.1**2, abs=1e-3)
    assert world.num_contacts == 0


def test_pd_hold_stands_and_no_torque_collapses():
    model = _hilo.Model("go1")
    stand = model.standing_configuration()[7:]

    def height_after(kp, kd):
        world = _hilo.World(model)
        world.set_command(q_des=stand, kp=np.full(12, kp), kd=np.full(12, kd))
        world.step(1000)
        return world.sensors()["base_position"][2]

    held, limp = height_after(100.0, 2.0), height_after(0.0, 0.0)
    assert held == pytest.approx(model.standing_height, abs=0.03)
    assert limp < held - 0.1


def test_controller_trots_at_the_commanded_speed():
    model = _hilo.Model("go1")
    world = _hilo.World(model, dt=0.001)
    ctrl = _hilo.LocomotionController(model, gait="slow-trot", solver="qp")
    x0 = world.sensors()["base_position"][0]
    for _ in range(1500):  # 3 s at 500 Hz
        ctrl.step(world, vx=0.5, physics_steps=2)
    s = world.sensors()
    assert s["base_position"][2] > 0.2  # still up
    assert s["base_position"][0] - x0 == pytest.approx(0.5 * 3.0, abs=0.4)
    assert ctrl.estimate()["velocity"][0] == pytest.approx(0.5, abs=0.2)


def test_bad_inputs_raise_typed_errors_naming_the_field():
    model = _hilo.Model("a1")
    world = _hilo.World(model)
    with pytest.raises(hilo.ConfigError, match="q_des has length 3"):
        world.set_command(q_des=np.zeros(3))
    with pytest.raises(hilo.SimulationError, match="kp"):
        world.set_command(kp=np.full(12, -1.0))
    with pytest.raises(hilo.SimulationError):
        _hilo.World(model, terrain='type = "incline"\nangle_deg = 95')
    with pytest.raises(hilo.ConfigError, match="unknown gait `hop`"):
        _hilo.LocomotionController(model, gait="hop")
    with pytest.raises(hilo.ConfigError, match="unknown stance solver"):
        _hilo.LocomotionController(model, solver="lqr")
