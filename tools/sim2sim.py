"""Sim-to-sim (issue 18), two parts, each printing a table (and JSON with --json):

* `walk`: hilo's low-level controller (hilo walk presets) in hilo-sim and, unchanged, in MuJoCo
  on the model `hilo export mjcf` writes (elliptic cone, impratio 100). In MuJoCo the controller
  reads MuJoCo's state as a robot's sensors are read (IMU quaternion, gyro, accelerometer from
  the velocity change, joint encoders, foot contacts from foot-floor contacts); its PD command
  is applied at every physics step as torque, clipped by hilo's torque-speed curve.
* `policies`: every pretrained policy through its task's own evaluation (what `hilo eval`
  prints), once on hilo-sim and once with MuJoCo as the physics of the same env cores
  (hilo.sim2sim.use_mujoco: observations, controllers, rewards and metrics stay hilo's code).

Usage (through tools/sim2sim.sh): sim2sim.py walk|policies|all [--cases NAME,...] [--seconds S]
[--json FILE] [--with-gait] [--substeps N]"""

import argparse
import json
import math
import time

import mujoco
import numpy as np

import hilo
from hilo import sim2sim

# (name, robot, gait, solver, vx m/s): hilo walk's presets (docs/control.md)
CASES = [
    ("go1 slow-trot 0.5", "go1", "slow-trot", "qp", 0.5),
    ("go1 slow-trot 1.0", "go1", "slow-trot", "qp", 1.0),
    ("go1 slow-trot 1.5", "go1", "slow-trot", "qp", 1.5),
    ("go1 fly-trot 2.0 mpc", "go1", "fly-trot", "mpc", 2.0),
    ("a1 slow-trot 1.0", "a1", "slow-trot", "qp", 1.0),
    ("a1 slow-trot 1.0 mpc", "a1", "slow-trot", "mpc", 1.0),
]
DT = 0.001  # physics step (s)
CONTROL_EVERY = 2  # 500 Hz control
SETTLE = 2.0  # s before speed is scored
RAMP = 1.0  # s to ramp the command up


def yaw_of(qw, qx, qy, qz):
    return math.atan2(2 * (qw * qz + qx * qy), 1 - 2 * (qy * qy + qz * qz))


def upright_of(qw, qx, qy, qz):
    return 1 - 2 * (qx * qx + qy * qy)  # R[2,2]


class Score:
    """Forward speed (yaw frame) error after the settle window; a fall ends the run."""

    def __init__(self, vx):
        self.vx, self.se, self.n, self.sum_v, self.fell_at, self.sum_h = vx, 0.0, 0, 0.0, None, 0.0

    def add(self, t, cmd, pos, quat, v_world):
        if pos[2] < 0.15 or upright_of(*quat) < 0.5:
            self.fell_at = t
            return False
        if t >= SETTLE:
            yaw = yaw_of(*quat)
            fwd = math.cos(yaw) * v_world[0] + math.sin(yaw) * v_world[1]
            self.se += (fwd - cmd) ** 2
            self.sum_v += fwd
            self.sum_h += pos[2]
            self.n += 1
        return True

    def result(self):
        n = max(self.n, 1)
        return {
            "fell_at_s": self.fell_at,
            "mean_speed": self.sum_v / n,
            "speed_rmse": math.sqrt(self.se / n),
            "mean_height": self.sum_h / n,
        }


def command(t, vx):
    return vx * min(t / RAMP, 1.0)


def run_hilo(robot, gait, solver, vx, seconds):
    model = hilo.Model(robot)
    world = hilo.World(model, dt=DT)
    ctrl = hilo.LocomotionController(model, gait=gait, solver=solver)
    score = Score(vx)
    for k in range(int(seconds / (DT * CONTROL_EVERY))):
        t = k * DT * CONTROL_EVERY
        c = command(t, vx)
        ctrl.step(world, vx=c, physics_steps=CONTROL_EVERY)
        s = world.sensors()
        if not score.add(t, c, s["base_position"], s["base_quaternion"], s["base_linear_velocity_world"]):
            break
    return score.result()


def run_mujoco(robot, gait, solver, vx, seconds):
    model = hilo.Model(robot)
    m = mujoco.MjModel.from_xml_string(model.to_mjcf(timestep=DT))
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    mujoco.mj_forward(m, d)
    ctrl = hilo.LocomotionController(model, gait=gait, solver=solver)
    limits = sim2sim.MotorLimits(model)
    nj = model.nj
    feet = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, f"{leg}_foot") for leg in ("FR", "FL", "RR", "RL")]
    floor = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "floor")
    score = Score(vx)
    v_prev = d.qvel[:3].copy()
    cmd = None
    steps = int(seconds / DT)
    for k in range(steps):
        if k % CONTROL_EVERY == 0:
            t = d.time
            quat = d.qpos[3:7].copy()  # w x y z, like hilo
            rot = np.empty(9)
            mujoco.mju_quat2Mat(rot, quat)
            rot = rot.reshape(3, 3)
            # specific force in the body frame, from the world velocity change of the last
            # control period (what an accelerometer reads)
            acc_world = (d.qvel[:3] - v_prev) / (DT * CONTROL_EVERY) + np.array([0.0, 0.0, 9.81])
            v_prev = d.qvel[:3].copy()
            contact = [False] * 4
            for c in d.contact[: d.ncon]:
                for i, g in enumerate(feet):
                    if (c.geom1 == g and c.geom2 == floor) or (c.geom2 == g and c.geom1 == floor):
                        contact[i] = True
            vc = command(t, vx)
            cmd = ctrl.compute(
                t,
                quat.tolist(),
                d.qvel[3:6].tolist(),  # free joint: angular velocity in the body frame
                (rot.T @ acc_world).tolist(),
                d.qpos[7 : 7 + nj].tolist(),
                d.qvel[6 : 6 + nj].tolist(),
                contact,
                vx=vc,
                dt=DT * CONTROL_EVERY,
            )
            if not score.add(t, vc, d.qpos[:3], quat, d.qvel[:3]):
                break
        q, qd = d.qpos[7 : 7 + nj], d.qvel[6 : 6 + nj]
        d.ctrl[:] = sim2sim.motor_torque(limits, q, qd, cmd["q_des"], cmd["qd_des"], cmd["kp"], cmd["kd"], cmd["tau_ff"])
        mujoco.mj_step(m, d)
    return score.result()


# (checkpoint, headline metric name, how to read it from the eval JSON, eval options)
POLICIES = [
    ("checkpoints/cajun/pronk", "distance 6 x 1 m (m)", lambda j: j["distance_6x1m"], []),
    ("checkpoints/cajun/bound", "distance 6 x 1 m (m)", lambda j: j["distance_6x1m"], []),
    ("checkpoints/cajun/bound_randomized", "distance 6 x 1 m (m)", lambda j: j["distance_6x1m"], []),
    ("checkpoints/cajun/e2e_pronk", "distance 6 x 1 m (m)", lambda j: j["distance_6x1m"], []),
    ("checkpoints/cajun/e2e_bound", "distance 6 x 1 m (m)", lambda j: j["distance_6x1m"], []),
    ("checkpoints/velocity_tracking/flat", "speed RMSE at 1 m/s (m/s), falls",
     lambda j: (j["commands"][0]["speed_rmse"], sum(c["falls"] for c in j["commands"])), []),
    ("checkpoints/velocity_tracking/rough", "worst speed RMSE over 6 terrains (m/s), falls",
     lambda j: (max(c["speed_rmse"] for c in j["commands"]), sum(c["falls"] for c in j["commands"])), ["terrain=rough"]),
    ("checkpoints/versatile_jumping/residual", "mean success, 5 randomised trials", lambda j: sum(r["policy_all"] for r in j["table"]) / len(j["table"]), ["trials=5"]),
]
GAIT = ("checkpoints/gait_transition", "mean CoT over bins, falls, ramp fell",
        lambda j: (j["learned_mean_cot"], j["learned_falls"], int(j["ramp"]["fell"])), [])


def run_policies(a):
    rows = []
    todo = POLICIES + ([GAIT] if a.with_gait else [])
    print(f"{'checkpoint':40s} {'metric':34s} | {'hilo-sim':>18s} | {'MuJoCo':>18s} | wall s hilo / MuJoCo")
    for ckpt, metric, read, sets in todo:
        out = {}
        for backend in ("hilo", "mujoco"):
            if backend == "mujoco":
                sim2sim.use_mujoco(substeps=a.substeps)
            else:
                sim2sim.use_hilo()
            t = time.time()
            j, text = sim2sim.evaluate(ckpt, sets=sets)
            out[backend] = {"headline": read(j), "wall_s": time.time() - t, "report": j, "text": text}
        sim2sim.use_hilo()
        rows.append({"checkpoint": ckpt, "metric": metric, **{k: {"headline": v["headline"], "wall_s": v["wall_s"], "text": v["text"]} for k, v in out.items()}})
        fmt = lambda h: (", ".join(f"{x:.3g}" for x in h) if isinstance(h, tuple) else f"{h:.3f}" if isinstance(h, float) else str(h))
        print(f"{ckpt:40s} {metric:34s} | {fmt(out['hilo']['headline']):>18s} | {fmt(out['mujoco']['headline']):>18s} | "
              f"{out['hilo']['wall_s']:.1f} / {out['mujoco']['wall_s']:.1f}", flush=True)
    return rows


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("part", nargs="?", default="all", choices=["walk", "policies", "all"])
    ap.add_argument("--cases", default="", help="comma-separated walk case names (default: all)")
    ap.add_argument("--seconds", type=float, default=10.0)
    ap.add_argument("--json", default="")
    ap.add_argument("--with-gait", action="store_true", help="also the gait-transition evaluation (~30 min in MuJoCo)")
    ap.add_argument("--substeps", type=int, default=1, help="MuJoCo steps per hilo physics step")
    a = ap.parse_args()
    result = {"mujoco": mujoco.__version__, "dt": DT}
    if a.part in ("policies", "all"):
        result["policies"] = run_policies(a)
    if a.part == "policies":
        if a.json:
            with open(a.json, "w") as f:
                json.dump(result, f, indent=1)
        return
    wanted = [c for c in a.cases.split(",") if c]
    rows = []
    print(f"{'case':24s} | {'hilo-sim: speed  rmse  fall':30s} | {'MuJoCo: speed  rmse  fall':30s}")
    for name, robot, gait, solver, vx in CASES:
        if wanted and name not in wanted:
            continue
        h = run_hilo(robot, gait, solver, vx, a.seconds)
        mj = run_mujoco(robot, gait, solver, vx, a.seconds)
        rows.append({"case": name, "command": vx, "seconds": a.seconds, "hilo": h, "mujoco": mj})
        fmt = lambda r: f"{r['mean_speed']:5.2f} {r['speed_rmse']:6.3f}  {('%.1f s' % r['fell_at_s']) if r['fell_at_s'] is not None else 'no'}"
        print(f"{name:24s} | {fmt(h):30s} | {fmt(mj):30s}", flush=True)
    result["walk"] = rows
    if a.json:
        with open(a.json, "w") as f:
            json.dump(result, f, indent=1)


if __name__ == "__main__":
    main()
