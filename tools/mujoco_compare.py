#!/usr/bin/env python3
"""Cross-check hilo-sim against MuJoCo on the model `hilo export mjcf` writes, and time both.

Scenarios on the MJCF exactly as exported (since issue 18: elliptic cones, impratio 100, the
menagerie Go1's solver settings), same dt, same motor model (PD kp 100 kd 2 clipped by hilo's
torque-speed curve):
  drop      Go1 dropped from base z 0.4 m, 3 s: settle height, joint torques at rest
  stand     Go1 started at its standing height, 5 s: height, torques
  open_loop Go1 in the air (z 2 m), tau_j = 2 sin(2 pi 3 t + j) for 0.5 s: joint trajectories
Timing (one thread, same dt): MuJoCo `rollout` (C loop) with PD as `general` actuators, on the
stand, trot, pronk (the CAJun jump's contact pattern) and trot_rough (5 cm value-noise ground as a
MuJoCo height field with hilo's vertices) scenarios of `hilo_sim::bench`, under four option sets
(`option_sets`); hilo's `bench_sim` example on 1 and 2 threads, and optionally a baseline binary.

Usage: tools/mujoco_compare.sh [--dt 0.002] [--steps 20000] [--json out.json]
         [--scenarios stand,trot,pronk,trot_rough] [--repeats 2] [--baseline path/to/bench_sim]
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


# PD gains per bench scenario (hilo_sim::bench::scenario_command)
GAINS = {"stand": (100.0, 2.0), "trot": (60.0, 1.5), "trot_rough": (60.0, 1.5), "pronk": (80.0, 2.0)}


def scenario_controls(h, scenario, nstep, dt):
    """q_des per step, as hilo_sim::bench::scenario_command computes it at t = k dt."""
    qdes = np.tile(np.array(h["default_pose"]), (nstep, 1))
    t = np.arange(nstep) * dt
    if scenario in ("trot", "trot_rough"):
        s = np.sin(2 * np.pi * 2.0 * t)
        for leg in range(4):
            lift = np.maximum(s, 0.0) if leg in (0, 3) else np.maximum(-s, 0.0)
            qdes[:, 3 * leg + 1] += 0.35 * lift
            qdes[:, 3 * leg + 2] -= 0.7 * lift
    elif scenario == "pronk":
        phase = np.mod(t * 2.0, 1.0)
        thigh = np.where(phase < 0.4, 0.3, np.where(phase < 0.6, -0.25, 0.0))
        calf = np.where(phase < 0.4, -0.6, np.where(phase < 0.6, 0.5, 0.0))
        for leg in range(4):
            qdes[:, 3 * leg + 1] += thigh
            qdes[:, 3 * leg + 2] += calf
    return qdes


def rough_xml(xml, rough):
    """The floor plane -> a height field carrying hilo's rough-ground vertices (MuJoCo
    normalises elevation data to [0, 1]: size z = max - min, geom raised by min)."""
    e = np.array(rough["heights"])
    lo, hi = float(e.min()), float(e.max())
    half = rough["half_size"]
    # MuJoCo reads elevation rows from +y down to -y; hilo wrote them from -y up
    elev = " ".join(f"{(v - lo) / (hi - lo):.9f}" for v in e.reshape(rough["nrow"], rough["ncol"])[::-1].ravel())
    asset = (f'<asset><hfield name="rough" nrow="{rough["nrow"]}" ncol="{rough["ncol"]}" '
             f'size="{half} {half} {hi - lo} 0.01" elevation="{elev}"/></asset>')
    xml = re.sub(r'(<option [^>]*/>)', r'\1' + asset, xml, count=1)
    return xml.replace('<geom name="floor" type="plane" size="0 0 0.05"/>',
                       f'<geom name="floor" type="hfield" hfield="rough" pos="0 0 {lo}"/>')


def rough_probe_errors(xml, rough):
    """|MuJoCo ray height - hilo height| at the probe points (m): vertices agree exactly, cell
    interiors differ by bilinear vs two-triangle interpolation."""
    m = mujoco.MjModel.from_xml_string(rough_xml(xml, rough))
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    floor = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "floor")
    out = []
    gid = np.zeros(1, dtype=np.int32)
    for x, y, z in rough["probes"]:
        dist = mujoco.mj_ray(m, d, np.array([x, y, 1.0]), np.array([0.0, 0.0, -1.0]), None, 1, -1, gid)
        out.append(abs((1.0 - dist) - z) if gid[0] == floor else float("nan"))
    return out


def set_options(xml, **attrs):
    """`xml` with the given attributes of its `<option>` element set: replaced where the export
    already writes them (it writes cone and impratio since issue 18), added otherwise. Setting
    them explicitly keeps an option set's meaning independent of the export's defaults."""
    def edit(m):
        tag = m.group(0)
        for k, v in attrs.items():
            tag, n = re.subn(r'\b%s="[^"]*"' % k, '%s="%s"' % (k, v), tag)
            if n == 0:
                tag = tag.replace("<option ", '<option %s="%s" ' % (k, v), 1)
        return tag
    out, n = re.subn(r"<option [^>]*>", edit, xml, count=1)
    if n != 1:
        raise ValueError("no <option> element in the exported MJCF")
    return out


def menagerie_options(xml):
    """The menagerie Go1's solver settings (facts.md §1.4): elliptic cones, impratio 100, condim 6 feet."""
    xml = set_options(xml, cone="elliptic", impratio="100")
    return xml.replace('priority="1" condim="3"', 'priority="1" condim="6"')


def time_mujoco(xml, h, scenario, nstep, dt, warmup=500):
    kp, kd = GAINS[scenario]
    if scenario == "trot_rough":
        xml = rough_xml(xml, h["rough"])
    m = mujoco.MjModel.from_xml_string(pd_actuator_xml(xml, kp, kd))
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    if scenario == "trot_rough":
        d.qpos[2] += h["rough"]["amplitude"]
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state0 = np.zeros(mujoco.mj_stateSize(m, spec))
    mujoco.mj_getState(m, d, state0, spec)
    ctrl = scenario_controls(h, scenario, nstep + warmup, dt)
    rollout.rollout(m, d, state0, ctrl[None, :warmup])
    t0 = time.perf_counter()
    state, _ = rollout.rollout(m, d, state0, ctrl[None, warmup:])
    wall = time.perf_counter() - t0
    z = state[0, :, 3]
    return {"steps_per_second": nstep / wall, "final_base_height": float(z[-1]), "mean_base_height": float(z.mean()),
            "ncon_last": int(d.ncon)}


def option_sets(xml):
    """MuJoCo settings timed per scenario, each set explicitly on the exported model:
      exported          MuJoCo's defaults (pyramidal cone, impratio 1, Newton, 100 iterations,
                        tolerance 1e-8). The name is the one the recorded tables use: until issue 18
                        the export wrote these defaults; it now writes elliptic / impratio 100, so
                        this set overrides cone and impratio back.
      menagerie         the menagerie Go1's (elliptic, impratio 100, condim 6 feet)
      elliptic_condim3  elliptic, impratio 100, condim 3 (hilo's contact model: no torsional
                        friction); what `hilo export mjcf` now writes by default
      exported_loose    the `exported` set (MuJoCo's defaults) with a looser solve (tolerance 1e-6,
                        10 iterations and line-search steps)
    The drop / stand / open-loop cross-checks in main() run the export as written (elliptic)."""
    mujoco_defaults = set_options(xml, cone="pyramidal", impratio="1")
    return {
        "exported": mujoco_defaults,
        "menagerie": menagerie_options(xml),
        "elliptic_condim3": set_options(xml, cone="elliptic", impratio="100"),
        "exported_loose": set_options(mujoco_defaults, tolerance="1e-6", iterations="10", ls_iterations="10"),
    }


def print_table(bench):
    names = list(next(iter(bench.values()))["mujoco"]) if bench else []
    print("\n| scenario | hilo 1 t | hilo 2 t (x) | " + " | ".join(f"MuJoCo {n}" for n in names) + " | hilo / fastest same-behaviour MuJoCo |")
    print("|---" * (4 + len(names)) + "|")
    for sc, e in bench.items():
        cells = [f"{e['mujoco'][n]['steps_per_second']:.0f}" + ("" if e["mujoco"][n]["same_behaviour"] else " (differs)") for n in names]
        print(f"| {sc} | {e['hilo_1t_steps_per_second']:.0f} | {e['hilo_2t_steps_per_second']:.0f} ({e['scaling_2t_over_1t']:.2f}) | "
              + " | ".join(cells) + f" | {e['speedup_1t_vs_fastest']:.2f} ({e['mujoco_fastest_same_behaviour']}) |")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--dt", type=float, default=0.002)
    ap.add_argument("--steps", type=int, default=20000)
    ap.add_argument("--json", default=None)
    ap.add_argument("--scenarios", default="stand,trot,pronk,trot_rough")
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--baseline", default=None, help="a second bench_sim binary (e.g. an older commit's) timed in the same run")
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
    sets = option_sets(xml)
    hilo_bins = {"hilo": os.path.join(TARGET, "release", "examples", "bench_sim")}
    if a.baseline:
        hilo_bins["baseline"] = a.baseline
    for scenario in a.scenarios.split(","):
        # interleave MuJoCo and hilo a.repeats times and keep each one's best (the machine may be shared)
        mj = {name: [] for name in sets}
        runs = {(b, t): [] for b in hilo_bins for t in (1, 2)}
        for _ in range(a.repeats):
            for name, x in sets.items():
                mj[name].append(time_mujoco(x, h, scenario, a.steps, a.dt))
            for b, path in hilo_bins.items():
                for threads in (1, 2):
                    runs[(b, threads)].append(json.loads(run([path, scenario, str(threads), str(a.steps)])))
        best = lambda rs: max(rs, key=lambda r: r["steps_per_second"])
        mj = {k: best(v) for k, v in mj.items()}
        # "same behaviour": mean base height over the timed run within 3 mm of the exported set's
        ref_z = mj["exported"]["mean_base_height"]
        same = {k: abs(v["mean_base_height"] - ref_z) < 3e-3 for k, v in mj.items()}
        fastest = max((k for k in mj if same[k]), key=lambda k: mj[k]["steps_per_second"])
        h1, h2 = best(runs[("hilo", 1)]), best(runs[("hilo", 2)])
        entry = {
            "mujoco": {k: {"steps_per_second": v["steps_per_second"], "mean_base_height": v["mean_base_height"],
                           "same_behaviour": same[k]} for k, v in mj.items()},
            "mujoco_fastest_same_behaviour": fastest,
            "hilo_1t_steps_per_second": h1["steps_per_second"], "hilo_2t_steps_per_second": h2["steps_per_second"],
            "hilo_mean_base_height": h1.get("mean_base_height"), "hilo_final_base_height": h1["final_base_height"],
            "hilo_mean_contacts": h1["mean_contacts"], "hilo_mean_sweeps": h1.get("mean_sweeps"),
            "hilo_flight_fraction": h1.get("flight_fraction"),
            "speedup_1t_vs_exported": h1["steps_per_second"] / mj["exported"]["steps_per_second"],
            "speedup_1t_vs_fastest": h1["steps_per_second"] / mj[fastest]["steps_per_second"],
            "speedup_1t_vs_menagerie": h1["steps_per_second"] / mj["menagerie"]["steps_per_second"],
            "scaling_2t_over_1t": h2["steps_per_second"] / h1["steps_per_second"],
        }
        if a.baseline:
            b1, b2 = best(runs[("baseline", 1)]), best(runs[("baseline", 2)])
            entry["baseline_1t_steps_per_second"] = b1["steps_per_second"]
            entry["baseline_2t_steps_per_second"] = b2["steps_per_second"]
            entry["hilo_over_baseline_1t"] = h1["steps_per_second"] / b1["steps_per_second"]
        bench[scenario] = entry
    if "trot_rough" in a.scenarios.split(","):
        out["rough_probe_height_errors_m"] = rough_probe_errors(xml, h["rough"])
    out["bench"] = bench
    text = json.dumps(out, indent=1)
    print(text)
    print_table(bench)
    if a.json:
        with open(a.json, "w") as f:
            f.write(text)


if __name__ == "__main__":
    sys.exit(main())
