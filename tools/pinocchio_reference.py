#!/usr/bin/env python3
"""Pinocchio reference values and timings for hilo's exported URDF.

Loads the URDF that `hilo export urdf` writes into Pinocchio (free-flyer root, armature taken
from hilo's <hilo:motor> elements), then
  * writes M(q), h(q, v) and ABA(q, v, tau) for random states, in hilo's conventions, to
    crates/hilo-model/tests/fixtures/pinocchio_<robot>.json (the Rust test compares to it), and
  * with --bench, times Pinocchio's ABA / RNEA / CRBA / FK+foot Jacobians from Python and runs
    `hilo bench dynamics --json` in the same run, printing both side by side.

Run it through tools/pinocchio_reference.sh, which installs pin into a virtual environment.
Conventions: hilo q = (pos, quat w x y z, joints in hilo order); Pinocchio q = (pos, quat x y z w,
joints in Pinocchio's order); both use base-frame (LOCAL) free-flyer velocities.
"""
import argparse
import json
import os
import subprocess
import sys
import time
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin

HILO_NS = "https://github.com/hilo-robotics/hilo/urdf"
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def load(hilo, robot):
    urdf = subprocess.check_output([hilo, "export", "urdf", "--robot", robot], text=True)
    model = pin.buildModelFromXML(urdf, pin.JointModelFreeFlyer())
    tree = ET.fromstring(urdf)
    hilo_joints = []  # hilo joint order = document order of revolute joints
    armature = {}
    for j in tree.findall("joint"):
        if j.get("type") != "revolute":
            continue
        hilo_joints.append(j.get("name"))
        m = j.find("{%s}motor" % HILO_NS)
        armature[j.get("name")] = float(m.get("armature")) if m is not None else 0.0
    arm = np.zeros(model.nv)
    # velocity index in Pinocchio of each hilo joint
    pin_v = []
    pin_q = []
    for name in hilo_joints:
        jid = model.getJointId(name)
        if jid >= model.njoints:
            sys.exit(f"joint {name} not found in the Pinocchio model")
        pin_v.append(model.joints[jid].idx_v)
        pin_q.append(model.joints[jid].idx_q)
        arm[model.joints[jid].idx_v] = armature[name]
    model.armature = arm
    feet = [f.name for f in model.frames if f.name.endswith("_foot")]
    return urdf, model, hilo_joints, np.array(pin_q), np.array(pin_v), feet


def perm_v(pin_v):
    """Index array p with x_hilo = x_pin[p] for velocity-sized vectors."""
    return np.concatenate([np.arange(6), pin_v])


def hilo_to_pin_q(qh, pin_q, nq):
    q = np.zeros(nq)
    q[:3] = qh[:3]
    w, x, y, z = qh[3:7]
    q[3:7] = [x, y, z, w]
    q[pin_q] = qh[7:]
    return q


def hilo_to_pin_v(vh, pin_v, nv):
    v = np.zeros(nv)
    v[:6] = vh[:6]
    v[pin_v] = vh[6:]
    return v


def fixture(robot, hilo, n, seed):
    urdf, model, names, pin_q, pin_v, _ = load(hilo, robot)
    data = model.createData()
    rng = np.random.default_rng(seed)
    lower = model.lowerPositionLimit
    upper = model.upperPositionLimit
    p = perm_v(pin_v)
    states = []
    for _ in range(n):
        quat = rng.normal(size=4)
        quat /= np.linalg.norm(quat)
        qj = np.array([rng.uniform(max(lower[i], -3.0), min(upper[i], 3.0)) for i in pin_q])
        qh = np.concatenate([rng.uniform(-1, 1, 3), quat, qj])
        vh = rng.uniform(-2, 2, model.nv)
        th = rng.uniform(-5, 5, model.nv)
        q = hilo_to_pin_q(qh, pin_q, model.nq)
        v = hilo_to_pin_v(vh, pin_v, model.nv)
        tau = hilo_to_pin_v(th, pin_v, model.nv)
        M = pin.crba(model, data, q).copy()
        M = np.triu(M) + np.triu(M, 1).T
        h = pin.rnea(model, data, q, v, np.zeros(model.nv)).copy()
        ddq = pin.aba(model, data, q, v, tau).copy()
        states.append({
            "q": qh.tolist(), "v": vh.tolist(), "tau": th.tolist(),
            "mass_matrix": M[np.ix_(p, p)].tolist(),
            "nonlinear_effects": h[p].tolist(),
            "aba": ddq[p].tolist(),
        })
    out = {
        "generator": "tools/pinocchio_reference.py",
        "pinocchio_version": pin.__version__,
        "robot": robot,
        "joint_order": names,
        "states": states,
    }
    path = os.path.join(ROOT, "crates", "hilo-model", "tests", "fixtures", f"pinocchio_{robot}.json")
    with open(path, "w") as f:
        json.dump(out, f, separators=(",", ":"))
    print(f"wrote {path}: {n} states, Pinocchio {pin.__version__}")


def median_us(fn, batches=31, per_batch=2000):
    for _ in range(per_batch):
        fn()
    samples = []
    for _ in range(batches):
        t = time.perf_counter()
        for _ in range(per_batch):
            fn()
        samples.append((time.perf_counter() - t) / per_batch * 1e6)
    return float(np.median(samples))


def bench(robot, hilo):
    _, model, _, _, _, feet = load(hilo, robot)
    data = model.createData()
    q = pin.randomConfiguration(model, -np.ones(model.nq), np.ones(model.nq))
    v = np.random.default_rng(1).uniform(-2, 2, model.nv)
    a = np.random.default_rng(2).uniform(-5, 5, model.nv)
    fids = [model.getFrameId(f) for f in feet]

    def fk_jac():
        pin.forwardKinematics(model, data, q)
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        for fid in fids:
            pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)

    pin_r = {
        "fk_foot_jacobians_us": median_us(fk_jac, per_batch=500),
        "rnea_us": median_us(lambda: pin.rnea(model, data, q, v, a)),
        "crba_us": median_us(lambda: pin.crba(model, data, q)),
        "aba_us": median_us(lambda: pin.aba(model, data, q, v, a)),
        "python_call_overhead_us": median_us(lambda: pin.neutral(model)),
    }
    hilo_r = json.loads(subprocess.check_output([hilo, "bench", "dynamics", "--robot", robot, "--json"], text=True))
    print(f"\n{robot}: median µs per call, same run (Pinocchio {pin.__version__} from Python, hilo {hilo_r['profile']})")
    print(f"  {'':<22}{'Pinocchio':>10}{'hilo':>10}{'hilo/pin':>10}")
    for k in ["fk_foot_jacobians_us", "rnea_us", "crba_us", "aba_us"]:
        print(f"  {k:<22}{pin_r[k]:>10.3f}{hilo_r[k]:>10.3f}{hilo_r[k] / pin_r[k]:>10.2f}")
    print(f"  (Python call overhead, pin.neutral: {pin_r['python_call_overhead_us']:.3f} µs)")
    return {"robot": robot, "pinocchio": pin_r, "hilo": hilo_r}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--hilo", default=os.path.join(ROOT, "target", "release", "hilo"), help="hilo binary")
    ap.add_argument("--robots", default="go1,a1")
    ap.add_argument("--states", type=int, default=24)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--bench", action="store_true", help="also time Pinocchio against hilo")
    ap.add_argument("--no-fixture", action="store_true", help="do not rewrite the fixtures")
    args = ap.parse_args()
    if not os.path.exists(args.hilo):
        sys.exit(f"hilo binary not found at {args.hilo}: run `cargo build --release -p hilo-cli` first")
    for robot in args.robots.split(","):
        if not args.no_fixture:
            fixture(robot, args.hilo, args.states, args.seed)
        if args.bench:
            bench(robot, args.hilo)


if __name__ == "__main__":
    main()
