"""Sim-to-sim: MuJoCo as the physics of hilo's tasks.

``use_mujoco()`` makes every hilo environment built afterwards step its robot in MuJoCo instead
of hilo-sim: the model is the one ``hilo export mjcf`` writes (elliptic cone, impratio 100),
an incline becomes a tilted plane, pyramid stairs, gaps, pits and step-ups become boxes (all
exact), other non-flat terrain a height field sampled from hilo's terrain, and hilo's motor model
(PD at the physics rate, motor strength, torque-speed limits; the command latency stays in
hilo) is applied as joint torque. Everything above the physics -- controllers, observations,
rewards, terminations, the tasks' own evaluations -- is hilo's unchanged code, so
``hilo.evaluate(checkpoint)`` under ``use_mujoco()`` reports the same metrics as
``hilo eval`` does in hilo-sim.

Needs ``pip install mujoco``.
"""

from __future__ import annotations

import math

import numpy as np

from . import _hilo

_LEGS = ("FR", "FL", "RR", "RL")


def _rotation(quat_wxyz):
    w, x, y, z = quat_wxyz
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def _hfield_xml(xml: str, terrain, half_x: float, half_y: float, cell: float, center_x: float, center_y: float = 0.0) -> str:
    """The floor plane replaced by a height field sampled from hilo's terrain on a grid of
    ``cell`` m (MuJoCo reads elevation rows from +y down to -y and normalises them to [0, 1])."""
    nx, ny = int(round(2 * half_x / cell)) + 1, int(round(2 * half_y / cell)) + 1
    half_x, half_y = 0.5 * (nx - 1) * cell, 0.5 * (ny - 1) * cell  # the grid's spacing is exactly `cell`
    h = terrain.heights(center_x - half_x, center_y - half_y, cell, nx, ny)
    lo, hi = float(h.min()), float(h.max())
    span = max(hi - lo, 1e-6)
    elev = " ".join(f"{(v - lo) / span:.6f}" for v in h[::-1].ravel())
    base = max(0.05, 0.5 * span)
    asset = f'<asset><hfield name="ground" nrow="{ny}" ncol="{nx}" size="{half_x} {half_y} {span} {base}" elevation="{elev}"/></asset>'
    head, sep, tail = xml.partition("<worldbody>")
    head = head.replace("</default>", "</default>\n  " + asset, 1)
    floor = '<geom name="floor" type="plane" size="0 0 0.05"/>'
    assert floor in tail, "the exported MJCF's floor plane was not found"
    # a plane 1 mm under the field's lowest point catches a robot that leaves the field, so it
    # is scored as landing there rather than falling forever
    ground = (f'<geom name="floor" type="hfield" hfield="ground" pos="{center_x} {center_y} {lo}"/>'
              f'<geom name="floor_beyond" type="plane" size="0 0 0.05" pos="0 0 {lo - 0.001}"/>')
    return head + sep + tail.replace(floor, ground, 1)


class MotorLimits:
    """A model's per-joint peak torque (N m), maximum speed (rad/s) and torque-speed curve, as
    arrays for ``motor_torque``."""

    def __init__(self, model):
        limits = model.motor_limits()
        self.effort = np.array([l[0] for l in limits])
        self.velocity = np.array([l[1] for l in limits])
        self.linear = np.array([l[2] == "linear" for l in limits])


def motor_torque(limits: MotorLimits, q, qd, q_des, qd_des, kp, kd, tau_ff, strength=1.0):
    """hilo-sim's motor model applied explicitly: strength (kp (q_des - q) + kd (qd_des - qd) +
    tau_ff), clipped into the torque-speed bounds at qd (linear curve: derated as effort
    (1 - |qd| / velocity) when torque and speed share a sign), scaled by strength too."""
    tau = strength * (kp * (q_des - q) + kd * (qd_des - qd) + tau_ff)
    derate = np.maximum(limits.effort * (1 - np.abs(qd) / limits.velocity), 0)
    hi = np.where(limits.linear & (qd >= 0), derate, limits.effort)
    lo = np.where(limits.linear & (qd < 0), -derate, -limits.effort)
    return np.clip(tau, strength * lo, strength * hi)


def _terrain_fields(terrain) -> dict:
    """The terrain's TOML keys (type without quotes, numbers as floats)."""
    out = {}
    for line in terrain.to_toml().splitlines():
        if " = " in line:
            k, v = line.split(" = ", 1)
            out[k] = v.strip('"') if v.startswith('"') else float(v)
    return out


def _incline_angle(terrain):
    """hilo's ``Incline`` angle (rad) if ``terrain`` is one, else None."""
    f = _terrain_fields(terrain)
    return f["angle"] if f.get("type") == "incline" else None


def _pyramid_stairs_xml(xml: str, f: dict, reach: float = 40.0) -> str:
    """hilo's ``PyramidStairs`` built from boxes -- exact edges, unlike a height field. Up
    (rise h > 0): the floor at 0 and, for ring j = 1..n, a square frame of boxes outside the
    half-width platform + (j - 1) depth with its top at j h. Down (h < 0): the floor at n h and,
    for j = 0..n-1, a square box inside the half-width platform + j depth with its top at j h.
    The highest top over a point is then the terrain's height there."""
    h, d, p, n = f["step_height"], f["step_depth"], f["platform"], int(f["num_steps"])
    boxes = []

    def box(x0, x1, y0, y1, z0, z1):
        boxes.append(f'<geom type="box" pos="{(x0 + x1) / 2} {(y0 + y1) / 2} {(z0 + z1) / 2}" '
                     f'size="{(x1 - x0) / 2} {(y1 - y0) / 2} {(z1 - z0) / 2}"/>')

    if h > 0:
        floor_z = 0.0
        for j in range(1, n + 1):
            s, top = p + (j - 1) * d, j * h
            box(s, reach, -reach, reach, -0.5, top)
            box(-reach, -s, -reach, reach, -0.5, top)
            box(-s, s, s, reach, -0.5, top)
            box(-s, s, -reach, -s, -0.5, top)
    else:
        floor_z = n * h
        for j in range(n):
            s = p + j * d
            box(-s, s, -s, s, floor_z - 0.5, j * h)
    floor = '<geom name="floor" type="plane" size="0 0 0.05"/>'
    assert floor in xml, "the exported MJCF's floor plane was not found"
    ground = f'<geom name="floor" type="plane" size="0 0 0.05" pos="0 0 {floor_z}"/>' + "".join(boxes)
    return xml.replace(floor, ground, 1)


def _trench_xml(xml: str, f: dict, reach: float = 40.0) -> str:
    """hilo's ``Gap`` / ``Pit`` (ground at -depth for start_x <= x < start_x + width|length) and
    ``StepUp`` (ground at +height from start_x on) from a plane and boxes -- exact edges."""
    x0 = f["start_x"]
    floor = '<geom name="floor" type="plane" size="0 0 0.05"/>'
    assert floor in xml, "the exported MJCF's floor plane was not found"

    def box(xa, xb, z0, z1):
        return (f'<geom type="box" pos="{(xa + xb) / 2} 0 {(z0 + z1) / 2}" '
                f'size="{(xb - xa) / 2} {reach} {(z1 - z0) / 2}"/>')

    if f["type"] == "step_up":
        h = f["height"]
        ground = floor + (box(x0, reach, -0.5, h) if h > 0 else "")
        if h < 0:  # a step down: the near side raised instead
            ground = f'<geom name="floor" type="plane" size="0 0 0.05" pos="0 0 {h}"/>' + box(-reach, x0, h - 0.5, 0.0)
    else:
        depth, x1 = f["depth"], x0 + f.get("width", f.get("length", 0.0))
        ground = (f'<geom name="floor" type="plane" size="0 0 0.05" pos="0 0 {-depth}"/>'
                  + box(-reach, x0, -depth - 0.5, 0.0) + box(x1, reach, -depth - 0.5, 0.0))
    return xml.replace(floor, ground, 1)


def _incline_xml(xml: str, angle: float) -> str:
    """The floor plane tilted by ``angle`` about the y axis through the origin (hilo's
    ``Incline``: z = x tan(angle)) -- exact, unlike a height field."""
    floor = '<geom name="floor" type="plane" size="0 0 0.05"/>'
    assert floor in xml, "the exported MJCF's floor plane was not found"
    # rotation about +y by -angle turns the plane's normal from +z to (-sin a, 0, cos a)
    half = -0.5 * angle
    return xml.replace(floor, f'<geom name="floor" type="plane" size="0 0 0.05" quat="{math.cos(half)} 0 {math.sin(half)} 0"/>', 1)


class MujocoEngine:
    """One MuJoCo model and data stepping one hilo world (see the module docs).

    ``substeps``: MuJoCo steps per hilo step (the torque is recomputed at each); ``extent``:
    half sizes (m) of the height field for non-flat terrain, built around the robot and rebuilt
    around it whenever it comes within ``margin`` m of the field's edge (the engine sets
    MuJoCo's whole state every step, so a new model takes over seamlessly); ``cell``: the grid
    spacing (m); ``contact_timeconst``: MuJoCo's contact solref time constant (s; ``None``
    keeps MuJoCo's 0.02, smaller is stiffer).
    """

    def __init__(self, model, terrain, substeps: int = 1, extent=(8.0, 4.0), margin: float = 2.0, cell: float = 0.02, contact_timeconst=None):
        import mujoco

        self.mj = mujoco
        self.xml, self.terrain = model.to_mjcf(), terrain
        self.extent, self.margin, self.cell, self.timeconst = extent, margin, cell, contact_timeconst
        self.center = None  # of the height field; None: flat ground, or not built yet
        self.randomization = None
        self.substeps = substeps
        self.nj = model.nj
        self.name = model.name
        self.limits = MotorLimits(model)
        self.trunk = 1  # the floating base is body 1 (body 0 is the world)
        self.force6 = np.zeros(6)
        self._build(0.0, 0.0)

    def _build(self, x, y):
        """(Re)builds the MuJoCo model, the height field (if any) centred ahead of (x, y)."""
        mujoco = self.mj
        xml = self.xml
        fields = _terrain_fields(self.terrain)
        if fields.get("type") == "incline":
            xml = _incline_xml(xml, fields["angle"])
        elif fields.get("type") == "pyramid_stairs":
            xml = _pyramid_stairs_xml(xml, fields)
        elif fields.get("type") in ("gap", "pit", "step_up"):
            xml = _trench_xml(xml, fields)
        elif not self.terrain.is_flat():
            # centred half a field ahead (+x, where the tasks walk), so one build lasts longest
            self.center = (x + self.extent[0] - 2 * self.margin, y)
            xml = _hfield_xml(xml, self.terrain, self.extent[0], self.extent[1], self.cell, *self.center)
        self.m = mujoco.MjModel.from_xml_string(xml)
        if self.timeconst is not None:
            self.m.geom_solref[:, 0] = self.timeconst
        self.d = mujoco.MjData(self.m)
        self.feet = {mujoco.mj_name2id(self.m, mujoco.mjtObj.mjOBJ_GEOM, f"{leg}_foot"): i for i, leg in enumerate(_LEGS)}
        if -1 in self.feet:
            raise ValueError(f"the exported MJCF of {self.name} lacks foot geoms named {', '.join(l + '_foot' for l in _LEGS)}")
        # hilo's torque (strength x limits) is applied as is; the export's ctrlrange (+-effort)
        # would clip a motor strength above 1 silently
        self.m.actuator_ctrllimited[:] = 0
        if self.randomization is not None:
            self.randomize(*self.randomization)

    def _near_edge(self, x, y):
        if self.center is None:
            return False
        (cx, cy), (hx, hy) = self.center, self.extent
        return abs(x - cx) > hx - self.margin or abs(y - cy) > hy - self.margin

    def _torque(self, q, qd, q_des, qd_des, kp, kd, tau_ff, strength):
        return motor_torque(self.limits, q, qd, q_des, qd_des, kp, kd, tau_ff, strength)

    def step(self, q, v, q_des, qd_des, kp, kd, tau_ff, strength, force, torque, dt):
        if self._near_edge(q[0], q[1]):
            self._build(q[0], q[1])
        m, d, nj = self.m, self.d, self.nj
        m.opt.timestep = dt / self.substeps
        r = _rotation(q[3:7])
        d.qpos[:] = q
        d.qvel[:3] = r @ v[:3]  # hilo: base frame; MuJoCo free joint: world frame
        d.qvel[3:] = v[3:]  # angular velocity (body frame) and joint rates: the same in both
        d.xfrc_applied[self.trunk, :3] = force
        d.xfrc_applied[self.trunk, 3:] = torque
        tau = np.zeros(nj)
        for _ in range(self.substeps):
            tau = self._torque(d.qpos[7:7 + nj], d.qvel[6:6 + nj], q_des, qd_des, kp, kd, tau_ff, strength)
            d.ctrl[:nj] = tau
            self.mj.mj_step(m, d)
        q_out = d.qpos.copy()
        v_out = d.qvel.copy()
        v_out[:3] = _rotation(q_out[3:7]).T @ d.qvel[:3]
        feet = np.zeros((len(_LEGS), 3))
        for i in range(d.ncon):
            c = d.contact[i]
            for g, sign in ((c.geom1, -1.0), (c.geom2, 1.0)):
                leg = self.feet.get(g)
                if leg is not None:
                    # contact-frame force acts on geom2 (normal from geom1 to geom2)
                    self.mj.mj_contactForce(m, d, i, self.force6)
                    feet[leg] += sign * (c.frame.reshape(3, 3).T @ self.force6[:3])
        return q_out, v_out, tau, feet

    def randomize(self, mass, com, inertia, friction):
        self.randomization = (mass, com, inertia, friction)
        m, b = self.m, self.trunk
        m.body_mass[b] = mass
        m.body_ipos[b] = com
        evals, evecs = np.linalg.eigh(np.asarray(inertia))
        if np.linalg.det(evecs) < 0:
            evecs[:, 0] = -evecs[:, 0]
        quat = np.zeros(4)
        self.mj.mju_mat2Quat(quat, evecs.ravel())
        m.body_inertia[b] = evals
        m.body_iquat[b] = quat
        m.geom_friction[:, 0] = friction
        self.mj.mj_setConst(m, self.d)


def use_mujoco(**engine_options) -> None:
    """Every hilo environment built from now on steps in MuJoCo (options as ``MujocoEngine``)."""
    _hilo.set_physics_backend(lambda model, terrain: MujocoEngine(model, terrain, **engine_options))


def use_hilo() -> None:
    """Back to hilo-sim for environments built from now on."""
    _hilo.set_physics_backend(None)


def evaluate(checkpoint, task=None, sets=(), seconds=None, seed=1000):
    """The task's own evaluation of ``checkpoint`` (as ``hilo eval``, whose default seed is
    also 1000) on the current physics backend: ``(report_dict, report_text)``."""
    import json

    j, text = _hilo.evaluate(str(checkpoint), task, list(sets), seconds, seed)
    return json.loads(j), text
