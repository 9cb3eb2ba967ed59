#!/usr/bin/env python3
"""Cross-check hilo-sim against MuJoCo on the model `hilo export mjcf` writes, and time both.

Scenarios (same dt, same motor model: PD kp 100 kd 2 clipped by hilo's torque-speed curve):
  drop      Go1 dropped from base z 0.4 m, 3 s: settle height, joint torques at rest
  stand     Go1 started at its standing height, 5 s: height, torques
  open_loop Go1 in the air (z 2 m), tau_j = 2 sin(2 pi 3 t + j) for 0.5 s: joint trajectories
Timing (one thread, same dt): MuJoCo `rollout` (C loop) with PD as `general` actuators, on the
stand and trot scenarios of `hilo_sim::bench`; hilo's `bench_sim` example on 1 and 2 threads.

Usage: tools/mujoco_compare.sh [--dt 0.002] [--steps 20000] [--json out.json]
Expects target dir binaries built by the .sh wrapper (CARGO_TARGET_DIR or ./target).
"""
import argparse
import json
import math
import os
import re
import subprocess
import sys
import tempfile
import time

import mujoco
import numpy as np
from mujoco import rollout

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TARGET = os.environ.get("CARGO_TARGET_DIR", os.path.join(ROOT, "target"))


def run(cmd):
    return subprocess.run(cmd, check=True, capture_output=True, text=True, cwd=ROOT).stdout


def export_mjcf(dt):
    path = os.path.join(tempfile.mkdtemp(), "go1.xml")
    run([os.path.join(TARGET, "release", "hilo"), "export", "mjcf", "--robot", "go1", "--timestep", str(dt), "-o", path])
    with open(path) as f:
        return f.read()


def torque_bounds(effort, velocity, qd):
    """hilo's linear torque-speed curve (TorqueSpeedCurve::Linear)."""
    derate = np.maximum(effort * (1.0 - np.abs(qd) / velocity), 0.0)
    hi = np.where(qd >= 0.0, derate, effort)
    lo = np.where(qd >= 0.0, -effort, -derate)
    return lo, hi


def pd_run(xml, h, z0, seconds):
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    d.qpos[2] = z0
    eff, vel, qdes = np.array(h["effort"]), np.array(h["velocity"]), np.array(h["default_pose"])
    n = int(round(seconds / m.opt.timestep))
    every = int(round(0.01 / m.opt.timestep))
    zs, tau = [], np.zeros(12)
    for k in range(n):
        q, qd = d.qpos[7:], d.qvel[6:]
        lo, hi = torque_bounds(eff, vel, qd)
        tau = np.clip(h["kp"] * (qdes - q) - h["kd"] * qd, lo, hi)
        d.ctrl[:] = tau
        mujoco.mj_step(m, d)
        if (k + 1) % every == 0:
            zs.append(float(d.qpos[2]))
    return {"z": zs, "final_z": float(d.qpos[2]), "tau": tau.tolist(), "final_q": d.qpos.tolist()}


def open_loop(xml, seconds):
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    d.qpos[2] = 2.0
    dt = m.opt.timestep
    every = int(round(0.01 / dt))
    qs = []
    for k in range(int(round(seconds / dt))):
        t = k * dt
        d.ctrl[:] = [2.0 * math.sin(2 * math.pi * 3.0 * t + j) for j in range(12)]
        mujoco.mj_step(m, d)
        if (k + 1) % every == 0:
            qs.append(d.qpos.copy())
    return np.array(qs)


def pd_actuator_xml(xml, kp, kd):
    """Torque motors -> MuJoCo PD `general` actuators (ctrl = q_des), force clipped at +-effort."""
    def repl(mo):
        name, joint, lo, hi = mo.group(1), mo.group(2), mo.group(3), mo.group(4)
        return (f'<general name="{name}" joint="{joint}" gainprm="{kp}" biastype="affine" biasprm="0 {-kp} {-kd}" '
                f'forcelimited="true" forcerange="{lo} {hi}"/>')
    return re.sub(r'<motor name="([^"]+)" joint="([^"]+)" ctrlrange="([^ ]+) ([^"]+)"/>', repl, xml)


def scenario_controls(h, scenario, nstep, dt):
    qdes = np.tile(np.array(h["default_pose"]), (nstep, 1))
    if scenario == "trot":
        t = np.arange(nstep) * dt
        s = np.sin(2 * np.pi * 2.0 * t)
        for leg in range(4):
            lift = np.maximum(s, 0.0) if leg in (0, 3) else np.maximum(-s, 0.0)
            qdes[:, 3 * leg + 1] += 0.35 * lift
            qdes[:, 3 * leg + 2] -= 0.7 * lift
    return qdes


def menagerie_options(xml):
    """The menagerie Go1's solver settings (facts.md §1.4): elliptic cones, impratio 100, condim 6 feet."""
    xml = re.sub(r'<option ', '<option cone="elliptic" impratio="100" ', xml, count=1)
    return xml.replace('priority="1" condim="3"', 'priority="1" condim="6"')


def time_mujoco(xml, h, scenario, nstep, dt, warmup=500):
    kp, kd = (100.0, 2.0) if scenario == "stand" else (60.0, 1.5)
    m = mujoco.MjModel.from_xml_string(pd_actuator_xml(xml, kp, kd))
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state0 = np.zeros(mujoco.mj_stateSize(m, spec))
    mujoco.mj_getState(m, d, state0, spec)
    ctrl = scenario_controls(h, scenario, nstep + warmup, dt)
    rollout.rollout(m, d, state0, ctrl[None, :warmup])
    t0 = time.perf_counter()
    state, _ = rollout.rollout(m, d, state0, ctrl[None, warmup:])
    wall = time.perf_counter() - t0
    return {"steps_per_second": nstep / wall, "final_base_height": float(state[0, -1, 3]), "ncon_last": int(d.ncon)}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--dt", type=float, default=0.002)
    ap.add_argument("--steps", type=int, default=20000)
    ap.add_argument("--json", default=None)
    a = ap.parse_args()

    xml = export_mjcf(a.dt)
    h = json.loads(run([os.path.join(TARGET, "release", "examples", "mujoco_scenarios"), str(a.dt)]))
    out = {"mujoco_version": mujoco.__version__, "dt": a.dt}

    for name, z0, secs in (("drop", 0.4, 3.0), ("stand", h["standing_height"], 5.0)):
        mj = pd_run(xml, h, z0, secs)
        hz, mz = np.array(h[name]["z"]), np.array(mj["z"])
        ht, mt = np.array(h[name]["tau"]), np.array(mj["tau"])
        out[name] = {
            "hilo_final_z": h[name]["final_z"], "mujoco_final_z": mj["final_z"],
            "final_z_diff_mm": 1e3 * (h[name]["final_z"] - mj["final_z"]),
            "hilo_tau": ht.round(4).tolist(), "mujoco_tau": mt.round(4).tolist(),
            "tau_rel_diff": float(np.linalg.norm(ht - mt) / np.linalg.norm(mt)),
            "z_traj_max_diff_mm": float(1e3 * np.max(np.abs(hz - mz))),
            "z_traj_rms_diff_mm": float(1e3 * np.sqrt(np.mean((hz - mz) ** 2))),
        }
    mq = open_loop(xml, 0.5)
    hq = np.array(h["open_loop"]["q"])
    dq = np.abs(hq[:, 7:] - mq[:, 7:])
    out["open_loop"] = {
        "joint_max_diff_rad": float(dq.max()),
        "joint_rms_diff_rad": float(np.sqrt(np.mean(dq ** 2))),
        "joint_max_diff_at_0.1s": float(dq[:10].max()),
        "base_z_diff_mm": float(1e3 * np.max(np.abs(hq[:, 2] - mq[:, 2]))),
    }

    bench = {}
    for scenario in ("stand", "trot"):
        # interleave MuJoCo and hilo twice and keep each one's best (the machine may be shared)
        mj, mjm, runs = [], [], {1: [], 2: []}
        for _ in range(2):
            mj.append(time_mujoco(xml, h, scenario, a.steps, a.dt))
            mjm.append(time_mujoco(menagerie_options(xml), h, scenario, a.steps, a.dt))
            for threads in (1, 2):
                runs[threads].append(json.loads(run([os.path.join(TARGET, "release", "examples", "bench_sim"), scenario, str(threads), str(a.steps)])))
        best = lambda rs: max(rs, key=lambda r: r["steps_per_second"])
        mj, mjm, h1, h2 = best(mj), best(mjm), best(runs[1]), best(runs[2])
        bench[scenario] = {
            "mujoco_1t_steps_per_second": mj["steps_per_second"], "mujoco_final_base_height": mj["final_base_height"],
            "mujoco_menagerie_opts_1t_steps_per_second": mjm["steps_per_second"],
            "mujoco_menagerie_opts_final_base_height": mjm["final_base_height"],
            "hilo_1t_steps_per_second": h1["steps_per_second"], "hilo_2t_steps_per_second": h2["steps_per_second"],
            "hilo_final_base_height": h1["final_base_height"], "hilo_mean_contacts": h1["mean_contacts"],
            "speedup_1t": h1["steps_per_second"] / mj["steps_per_second"],
            "speedup_1t_vs_menagerie_opts": h1["steps_per_second"] / mjm["steps_per_second"],
            "scaling_2t_over_1t": h2["steps_per_second"] / h1["steps_per_second"],
        }
    out["bench"] = bench
    text = json.dumps(out, indent=1)
    print(text)
    if a.json:
        with open(a.json, "w") as f:
            f.write(text)


if __name__ == "__main__":
    sys.exit(main())
