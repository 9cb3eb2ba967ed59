#!/usr/bin/env python3
"""Times DAQP, proxsuite (dense), OSQP and Clarabel on the QPs hilo dumps
(`hilo bench control --dump-qp DIR`) beside hilo's own solve times from the same run, and
checks that every solver reaches hilo's optimum.

Run through tools/qp_reference.sh (creates .venv-tools, builds hilo). Directly:

    .venv-tools/bin/python tools/qp_reference.py --hilo target/release/hilo [--json out.json]

Problem form (hilo-qp-dump/1, crates/hilo-control/BENCH.md):
    min 1/2 x'Hx + g'x   s.t.   lb <= A_in x <= ub   (null lb = -inf, null ub = +inf)
(no equalities and no separate variable bounds in these problems; A_eq rows, if present, are
passed as equalities). Each solver gets that form as directly as its API allows:
  - DAQP:      daqp.solve(H, g, A_in, ub, lb, sense)          (blower <= A x <= bupper, +-inf kept)
  - proxsuite: proxqp.dense.solve(H, g, A_eq, b_eq, A_in, lb, ub)  (l <= C x <= u, dense backend)
  - OSQP:      OSQP.setup(triu(H), g, A_in, lb, ub)            (l <= A x <= u, CSC)
  - Clarabel:  [A_in; -A_in] x + s = [ub; -lb], s >= 0          (infinite sides dropped)

Timed call = everything from the prepared arrays to the solution: setup (factorisation) and
solve, as hilo's QpSolver::solve (Cholesky of H + active set). Cold: no initial guess. Warm:
the solver's own previous optimal active set / primal-dual point of the same problem, where the
API allows it (DAQP: dual_start; proxsuite: x, y, z with WARM_START; OSQP: warm_start(x, y)
after setup; Clarabel: no warm start). hilo's warm start is the active set its controller passes
(the previous solve's), see the dump.

Python call overhead: for each solver and mode, the same call on a 1-variable, 1-row QP
(min 1/2 x^2 s.t. -1 <= x <= 1, optimum inside, no iteration) is timed in batches alternating
with those of each measurement (so both see the same machine load); its median is subtracted
("net"). This removes the binding, argument conversion and fixed set-up cost of a call, and also
the solver's own work on a trivial problem (well under a microsecond for DAQP). Raw medians are
in the JSON too, and DAQP's own clock (info setup_time + solve_time, median of 201 calls) is
printed as a cross-check.

Timing: median over batches of the per-call mean (batch sized to ~2 ms, up to --budget seconds
per measurement, 21 to 201 batches), garbage collector off. hilo's own bench uses batches of at
least ~2 ms too, and runs before and after the Python timings; the mean of the two medians is
reported (both are in the JSON).
"""

import argparse
import gc
import glob
import json
import os
import platform
import subprocess
import sys
import tempfile
import time

import numpy as np
import scipy.sparse as sp

import clarabel
import daqp
import osqp
from proxsuite import proxqp

from machine_info import cpu_model as cpu_name

# Tolerances chosen for comparable accuracy: hilo's primal tolerance is 1e-9 (row-scaled) and its
# active-set solution is exact up to rounding; each solver is asked for the accuracy at which its
# x agrees with hilo's (the agreement table shows what each reached).
TOL = {
    # active-set solvers: exact active set, primal tolerance as hilo's (1e-9)
    "daqp": dict(primal_tol=1e-9),  # dual_tol 1e-12 (default)
    # proxsuite and Clarabel: asked for 1e-12, where their x agrees with hilo's to <= 1e-7 on
    # these ill-conditioned Hessians (force weight 1e-5); at 1e-9 it was 1e-5 off (10-20 % faster)
    "proxsuite": dict(eps_abs=1e-12, eps_rel=0.0),
    # OSQP: 1e-9 with solution polishing (polishing recovers the active-set solution)
    "osqp": dict(eps_abs=1e-9, eps_rel=1e-9, polishing=True, max_iter=200000, verbose=False),
    "clarabel": dict(tol_gap_abs=1e-12, tol_gap_rel=1e-12, tol_feas=1e-12, tol_ktratio=1e-10),
}


def load(path):
    with open(path) as f:
        d = json.load(f)
    assert d["schema"] == "hilo-qp-dump/1", d["schema"]
    n = d["n"]
    H = np.array(d["H"], dtype=np.float64).reshape(n, n)
    A = np.array(d["A_in"], dtype=np.float64).reshape(-1, n)
    lb = np.array([-np.inf if v is None else v for v in d["lb"]], dtype=np.float64)
    ub = np.array([np.inf if v is None else v for v in d["ub"]], dtype=np.float64)
    Aeq = np.array(d["A_eq"], dtype=np.float64).reshape(-1, n)
    beq = np.array(d["b_eq"], dtype=np.float64)
    return dict(
        name=d["name"], n=n, H=H, g=np.array(d["g"], dtype=np.float64), A=A, lb=lb, ub=ub, Aeq=Aeq, beq=beq,
        x=np.array(d["solution"]["x"]), obj=d["solution"]["objective"], lam=np.array(d["solution"]["lambda_in"]),
        lam_eq=np.array(d["solution"]["lambda_eq"]), active=len(d["solution"]["active_set"]), timing=d["timing"],
    )


def objective(p, x):
    return 0.5 * x @ p["H"] @ x + p["g"] @ x


def kkt(p, x, lam, lam_eq=None):
    """Max scaled KKT residual of (x, lam) in hilo's convention: Hx + g = A_eq'l_eq + A_in'lam,
    lam >= 0 where the lower bound is active, <= 0 where the upper is. Stationarity and
    complementarity are divided by 1 + |g|_inf."""
    H, g, A, lb, ub = p["H"], p["g"], p["A"], p["lb"], p["ub"]
    scale = 1.0 + np.abs(g).max()
    r = H @ x + g - A.T @ lam
    if p["Aeq"].shape[0]:
        r -= p["Aeq"].T @ lam_eq
    stat = np.abs(r).max() / scale
    ax = A @ x
    prim = max(0.0, np.max(lb - ax), np.max(ax - ub))
    if p["Aeq"].shape[0]:
        prim = max(prim, np.abs(p["Aeq"] @ x - p["beq"]).max())
    lp, lm = np.maximum(lam, 0.0), np.maximum(-lam, 0.0)
    fl, fu = np.isfinite(lb), np.isfinite(ub)
    # complementarity on finite sides; a multiplier on an infinite side is a dual infeasibility
    cl = np.where(fl, lp * np.abs(ax - np.where(fl, lb, 0.0)), 0.0)
    cu = np.where(fu, lm * np.abs(np.where(fu, ub, 0.0) - ax), 0.0)
    comp = max(cl.max(initial=0.0), cu.max(initial=0.0)) / scale
    dual = max(np.where(fl, 0.0, lp).max(initial=0.0), np.where(fu, 0.0, lm).max(initial=0.0)) / scale
    return dict(stationarity=float(stat), primal=float(prim), complementarity=float(comp), dual=float(dual), kkt=float(max(stat, prim, comp, dual)))


def _per_call(fn):
    fn()
    t0 = time.perf_counter()
    k = 0
    while time.perf_counter() - t0 < 0.01 or k < 3:
        fn()
        k += 1
    return (time.perf_counter() - t0) / k


def timeit(fn, budget, base=None):
    """Median over batches of the mean time per call, µs. With `base` (the 1-variable call of the
    same solver and mode), its batches alternate with those of `fn`, so both medians see the
    same machine load, and `net_us` = median(fn) − median(base)."""
    one = _per_call(fn)
    batch = max(1, int(round(2e-3 / one)))
    samples = int(min(201, max(21, budget / (batch * one))))
    bbatch = max(1, int(round(2e-3 / _per_call(base)))) if base else 0
    means, bmeans = [], []
    gc.disable()
    try:
        for _ in range(samples):
            t = time.perf_counter_ns()
            for _ in range(batch):
                fn()
            means.append((time.perf_counter_ns() - t) / batch / 1e3)
            if base:
                t = time.perf_counter_ns()
                for _ in range(bbatch):
                    base()
                bmeans.append((time.perf_counter_ns() - t) / bbatch / 1e3)
    finally:
        gc.enable()
    means.sort()
    out = dict(median_us=means[len(means) // 2], min_us=means[0], batch=batch, samples=samples, calls=batch * samples)
    if base:
        bmeans.sort()
        out["overhead_us"] = bmeans[len(bmeans) // 2]
        out["net_us"] = out["median_us"] - out["overhead_us"]
        out["net_min_us"] = out["min_us"] - bmeans[0]
    return out


# ----------------------------------------------------------------------------------------------
# one adapter per solver: prepare(p) -> state; cold(state) -> result; warm(state, prev) -> result
# result = (x, lam in hilo's convention, iterations, status ok)


class Daqp:
    name = "DAQP"

    def prepare(self, p):
        A = p["A"]
        bu, bl = p["ub"].copy(), p["lb"].copy()
        sense = np.zeros(A.shape[0], dtype=np.intc)
        if p["Aeq"].shape[0]:
            A = np.vstack([p["Aeq"], A])
            bu = np.concatenate([p["beq"], bu])
            bl = np.concatenate([p["beq"], bl])
            sense = np.concatenate([np.full(p["Aeq"].shape[0], 5, dtype=np.intc), sense])
        return dict(H=np.ascontiguousarray(p["H"]), f=np.ascontiguousarray(p["g"]), A=np.ascontiguousarray(A), bu=bu, bl=bl, sense=sense, meq=p["Aeq"].shape[0])

    def cold(self, s):
        return daqp.solve(s["H"], s["f"], s["A"], s["bu"], s["bl"], s["sense"], **TOL["daqp"])

    def warm(self, s, prev):
        return daqp.solve(s["H"], s["f"], s["A"], s["bu"], s["bl"], s["sense"], dual_start=prev[3]["lam"], **TOL["daqp"])

    def result(self, s, r):
        x, _, flag, info = r
        lam = -np.asarray(info["lam"])  # DAQP: Hx + f + A'lam = 0
        return np.asarray(x), lam[s["meq"]:], lam[: s["meq"]], info["iterations"], flag == 1

    def internal_us(self, fn, calls=201):
        """Median of DAQP's own clock (info setup_time + solve_time) over `calls` calls, µs."""
        ts = []
        for _ in range(calls):
            info = fn()[3]
            ts.append((info["setup_time"] + info["solve_time"]) * 1e6)
        ts.sort()
        return ts[len(ts) // 2]


class Proxsuite:
    name = "proxsuite"

    def prepare(self, p):
        n = p["n"]
        Aeq = p["Aeq"] if p["Aeq"].shape[0] else None
        beq = p["beq"] if p["Aeq"].shape[0] else None
        return dict(H=np.ascontiguousarray(p["H"]), g=p["g"], Aeq=Aeq, beq=beq, C=np.ascontiguousarray(p["A"]), l=p["lb"], u=p["ub"], n=n)

    def cold(self, s):
        return proxqp.dense.solve(s["H"], s["g"], s["Aeq"], s["beq"], s["C"], s["l"], s["u"], **TOL["proxsuite"])

    def warm(self, s, prev):
        return proxqp.dense.solve(
            s["H"], s["g"], s["Aeq"], s["beq"], s["C"], s["l"], s["u"], x=prev.x, y=prev.y, z=prev.z,
            initial_guess=proxqp.InitialGuess.WARM_START, **TOL["proxsuite"],
        )

    def result(self, s, r):
        ok = r.info.status == proxqp.QPSolverOutput.PROXQP_SOLVED
        return np.array(r.x), -np.array(r.z), -np.array(r.y), r.info.iter, ok


class Osqp:
    name = "OSQP"

    def prepare(self, p):
        A = p["A"]
        l, u = p["lb"], p["ub"]
        if p["Aeq"].shape[0]:
            A = np.vstack([p["Aeq"], A])
            l = np.concatenate([p["beq"], l])
            u = np.concatenate([p["beq"], u])
        return dict(P=sp.triu(sp.csc_matrix(p["H"]), format="csc"), q=p["g"], A=sp.csc_matrix(A), l=l, u=u, meq=p["Aeq"].shape[0])

    def cold(self, s):
        o = osqp.OSQP()
        o.setup(s["P"], s["q"], s["A"], s["l"], s["u"], **TOL["osqp"])
        return o.solve()

    def warm(self, s, prev):
        o = osqp.OSQP()
        o.setup(s["P"], s["q"], s["A"], s["l"], s["u"], **TOL["osqp"])
        o.warm_start(x=prev.x, y=prev.y)
        return o.solve()

    def result(self, s, r):
        ok = r.info.status_val == osqp.SolverStatus.OSQP_SOLVED if hasattr(osqp, "SolverStatus") else r.info.status == "solved"
        y = -np.array(r.y)  # OSQP: Px + q + A'y = 0
        return np.array(r.x), y[s["meq"]:], y[: s["meq"]], r.info.iter, ok


class Clarabel:
    name = "Clarabel"

    def prepare(self, p):
        n = p["n"]
        A, lb, ub = p["A"], p["lb"], p["ub"]
        iu, il = np.where(np.isfinite(ub))[0], np.where(np.isfinite(lb))[0]
        blocks, rhs, cones = [], [], []
        meq = p["Aeq"].shape[0]
        if meq:
            blocks.append(p["Aeq"])
            rhs.append(p["beq"])
            cones.append(clarabel.ZeroConeT(meq))
        blocks += [A[iu], -A[il]]
        rhs += [ub[iu], -lb[il]]
        cones.append(clarabel.NonnegativeConeT(len(iu) + len(il)))
        st = clarabel.DefaultSettings()
        st.verbose = False
        for k, v in TOL["clarabel"].items():
            setattr(st, k, v)
        return dict(
            P=sp.triu(sp.csc_matrix(p["H"]), format="csc"), q=p["g"], A=sp.csc_matrix(np.vstack(blocks).reshape(-1, n)), b=np.concatenate(rhs),
            cones=cones, settings=st, iu=iu, il=il, m=A.shape[0], meq=meq,
        )

    def cold(self, s):
        return clarabel.DefaultSolver(s["P"], s["q"], s["A"], s["b"], s["cones"], s["settings"]).solve()

    warm = None

    def result(self, s, r):
        z = np.array(r.z)
        meq = s["meq"]
        lam = np.zeros(s["m"])
        nu = len(s["iu"])
        lam[s["iu"]] -= z[meq : meq + nu]
        lam[s["il"]] += z[meq + nu :]
        ok = str(r.status) == "Solved"
        return np.array(r.x), lam, -z[:meq], r.iterations, ok


SOLVERS = [Daqp(), Proxsuite(), Osqp(), Clarabel()]


def trivial_problem():
    return dict(name="trivial", n=1, H=np.eye(1), g=np.zeros(1), A=np.ones((1, 1)), lb=-np.ones(1), ub=np.ones(1), Aeq=np.zeros((0, 1)), beq=np.zeros(0))


def run_hilo(hilo, dump_dir, args):
    cmd = [hilo, "bench", "control", "--dump-qp", dump_dir, "--json"]
    if args.hilo_samples:
        cmd += ["--samples", str(args.hilo_samples)]
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    return json.loads(out)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--hilo", default="target/release/hilo", help="hilo binary")
    ap.add_argument("--dump-dir", help="keep the dumped QPs here (default: a temporary folder)")
    ap.add_argument("--json", help="write the results here")
    ap.add_argument("--budget", type=float, default=1.0, help="seconds per timed measurement (default 1.0)")
    ap.add_argument("--hilo-samples", type=int, default=0, help="--samples for hilo bench control (default: its own)")
    ap.add_argument("--problems", nargs="*", help="only these problem names")
    args = ap.parse_args()

    load_before = os.getloadavg()
    dump_dir = args.dump_dir or tempfile.mkdtemp(prefix="hilo-qp-")
    report = run_hilo(args.hilo, dump_dir, args)
    # OSQP prints its polishing note from C even with verbose off: send fd 1 to /dev/null while
    # solving, restore it for the table
    sys.stdout.flush()
    saved_stdout = os.dup(1)
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, 1)
    try:
        out = measure(args, report, dump_dir, load_before)
    finally:
        sys.stdout.flush()
        os.dup2(saved_stdout, 1)
        os.close(devnull)
    print_table(out)
    if args.json:
        with open(args.json, "w") as f:
            json.dump(out, f, indent=1)


def measure(args, report, dump_dir, load_before):
    files = {f["name"]: f["file"] for f in report["qp_dumps"]}
    names = [n for n in files if not args.problems or n in args.problems]

    # Python call overhead: the same call on a 1-variable QP, timed interleaved with each
    # measurement (trivial state and result per solver)
    triv = trivial_problem()
    tstate, tres = {}, {}
    for s in SOLVERS:
        tstate[s.name] = s.prepare(triv)
        tres[s.name] = s.cold(tstate[s.name])
    overhead = {s.name: {"cold": [], "warm": []} for s in SOLVERS}

    results = []
    for name in names:
        p = load(files[name])
        row = dict(name=name, n=p["n"], m_in=int(p["A"].shape[0]), active=p["active"], hilo=dict(p["timing"]))
        row["hilo"]["kkt"] = kkt(p, p["x"], p["lam"], p["lam_eq"])
        row["hilo"]["objective"] = p["obj"]
        f_ref = objective(p, p["x"])
        row["hilo"]["objective_evaluated"] = float(f_ref)
        row["hilo"]["reported_obj_rel_diff"] = float(abs(p["obj"] - f_ref) / max(1.0, abs(f_ref)))
        row["solvers"] = {}
        for s in SOLVERS:
            st = s.prepare(p)
            rc = s.cold(st)
            x, lam, lam_eq, it, ok = s.result(st, rc)
            entry = dict(ok=bool(ok), iterations_cold=int(it))
            entry["objective"] = float(objective(p, x))
            f_ref = objective(p, p["x"])  # hilo's x, evaluated like every other solver's
            entry["obj_rel_diff"] = float(abs(entry["objective"] - f_ref) / max(1.0, abs(f_ref)))
            entry["max_abs_dx"] = float(np.abs(x - p["x"]).max())
            entry["max_rel_dx"] = float(entry["max_abs_dx"] / max(1.0, np.abs(p["x"]).max()))
            entry["kkt"] = kkt(p, x, lam, lam_eq)
            ts, tr = tstate[s.name], tres[s.name]

            def record(mode, call, base):
                """Times `call` net of `base` (the trivial QP) into entry[mode + "_..."]."""
                t = timeit(call, args.budget, base=base)
                entry[f"{mode}_raw_us"] = t["median_us"]
                entry[f"{mode}_overhead_us"] = t["overhead_us"]
                entry[f"{mode}_us"] = t["net_us"]
                entry[f"{mode}_min_us"] = t["net_min_us"]
                entry[f"{mode}_calls"] = t["calls"]
                overhead[s.name][mode].append(t["overhead_us"])
                if isinstance(s, Daqp):
                    entry[f"{mode}_internal_us"] = s.internal_us(call)

            record("cold", lambda: s.cold(st), lambda: s.cold(ts))
            if s.warm is not None:
                rw = s.warm(st, rc)
                xw, lamw, lamw_eq, itw, okw = s.result(st, rw)
                entry["iterations_warm"] = int(itw)
                entry["warm_ok"] = bool(okw)
                entry["warm_max_abs_dx"] = float(np.abs(xw - p["x"]).max())
                entry["warm_kkt"] = kkt(p, xw, lamw, lamw_eq)["kkt"]
                record("warm", lambda: s.warm(st, rc), lambda: s.warm(ts, tr))
            row["solvers"][s.name] = entry
        results.append(row)
        print(f"  {name}: done", file=sys.stderr)

    # hilo again after the Python timings: the figure used is the mean of the medians before and
    # after, so a change of machine load during the run shows up instead of biasing one side
    after = run_hilo(args.hilo, os.path.join(dump_dir, "after"), args)
    after_files = {f["name"]: f["file"] for f in after["qp_dumps"]}
    for row in results:
        q = load(after_files[row["name"]])
        assert np.array_equal(q["x"], load(files[row["name"]])["x"]), "hilo's solution changed between runs"
        h = row["hilo"]
        h["cold_before_us"], h["warm_before_us"] = h["cold_median_us"], h["warm_median_us"]
        h["cold_after_us"], h["warm_after_us"] = q["timing"]["cold_median_us"], q["timing"]["warm_median_us"]
        h["cold_us"] = 0.5 * (h["cold_before_us"] + h["cold_after_us"])
        h["warm_us"] = 0.5 * (h["warm_before_us"] + h["warm_after_us"])
        h["cold_fastest_us"] = min(h["cold_min_us"], q["timing"]["cold_min_us"])
        h["warm_fastest_us"] = min(h["warm_min_us"], q["timing"]["warm_min_us"])
        d = row["solvers"]["DAQP"]
        row["ratio_hilo_daqp_cold"] = h["cold_us"] / d["cold_us"]
        row["ratio_hilo_daqp_warm"] = h["warm_us"] / d["warm_us"]
        row["ratio_hilo_daqp_cold_fastest"] = h["cold_fastest_us"] / d["cold_min_us"]
        row["ratio_hilo_daqp_warm_fastest"] = h["warm_fastest_us"] / d["warm_min_us"]
    out = dict(
        cpu=cpu_name(), load_average_before=load_before, load_average_after=os.getloadavg(), python=platform.python_version(),
        versions=dict(daqp=_ver("daqp"), proxsuite=_ver("proxsuite"), osqp=_ver("osqp"), clarabel=_ver("clarabel"), numpy=np.__version__),
        tolerances=TOL, python_overhead_us=overhead, budget_s=args.budget, problems=results,
        hilo_bench=report, dump_dir=dump_dir,
    )
    return out


def _ver(pkg):
    try:
        from importlib.metadata import version

        return version(pkg)
    except Exception:
        return "?"


def print_table(out):
    print(f"CPU: {out['cpu']}; load average before {out['load_average_before'][0]:.2f}, after {out['load_average_after'][0]:.2f}")
    print("versions: " + ", ".join(f"{k} {v}" for k, v in out["versions"].items()))
    med = lambda v: sorted(v)[len(v) // 2] if v else float("nan")
    print("Python call overhead subtracted (µs, 1-variable call timed interleaved; median over problems, cold/warm): " + ", ".join(f"{k} {med(v['cold']):.2f}" + (f"/{med(v['warm']):.2f}" if v["warm"] else "") for k, v in out["python_overhead_us"].items()))
    print()
    print("median µs per solve (cold / warm); hilo: mean of its medians before and after the Python timings; Python solvers: net of the call overhead")
    print("DAQP by its own clock (setup + solve, median of 201 calls): " + ", ".join(f"{r['name']} {r['solvers']['DAQP']['cold_internal_us']:.1f}/{r['solvers']['DAQP']['warm_internal_us']:.1f}" for r in out["problems"]))
    hdr = f"{'problem':<24} {'n':>4} {'rows':>4} {'act':>4} | {'hilo':>15} | {'DAQP':>15} | {'proxsuite':>15} | {'OSQP':>17} | {'Clarabel':>8} | {'hilo/DAQP':>11}"
    print(hdr)
    print("-" * len(hdr))
    for r in out["problems"]:
        h = r["hilo"]
        s = r["solvers"]

        def cw(e, w=15):
            txt = f"{e['cold_us']:.1f} / {e['warm_us']:.1f}" if "warm_us" in e else f"{e['cold_us']:.1f}"
            return f"{txt:>{w}}"

        print(
            f"{r['name']:<24} {r['n']:>4} {r['m_in']:>4} {r['active']:>4} | {h['cold_us']:>6.1f} / {h['warm_us']:<6.1f} | {cw(s['DAQP'])} | {cw(s['proxsuite'])} | {cw(s['OSQP'], 17)} | {cw(s['Clarabel'], 8)} | {r['ratio_hilo_daqp_cold']:.2f} / {r['ratio_hilo_daqp_warm']:.2f}"
        )
    print()
    print("fastest batch mean, µs (cold / warm; less sensitive to other load on the machine): hilo | DAQP | proxsuite | OSQP | Clarabel | hilo/DAQP")
    for r in out["problems"]:
        h, sv = r["hilo"], r["solvers"]
        cells = [f"{h['cold_fastest_us']:.1f} / {h['warm_fastest_us']:.1f}"]
        for k in ("DAQP", "proxsuite", "OSQP", "Clarabel"):
            e = sv[k]
            cells.append(f"{e['cold_min_us']:.1f}" + (f" / {e['warm_min_us']:.1f}" if "warm_min_us" in e else ""))
        cells.append(f"{r['ratio_hilo_daqp_cold_fastest']:.2f} / {r['ratio_hilo_daqp_warm_fastest']:.2f}")
        print(f"{r['name']:<24} " + " | ".join(cells))
    print()
    print("agreement with hilo's optimum: objective relative difference, max |x - x_hilo|, KKT residual (scaled), iterations cold/warm")
    for r in out["problems"]:
        h = r["hilo"]
        print(f"{r['name']:<24} hilo KKT {h['kkt']['kkt']:.1e} (reported objective vs ½x'Hx+g'x {h['reported_obj_rel_diff']:.1e}; iterations {h['cold_iterations']}/{h['warm_iterations']}; µs before/after cold {h['cold_before_us']:.1f}/{h['cold_after_us']:.1f}, warm {h['warm_before_us']:.1f}/{h['warm_after_us']:.1f})")
        for k, e in r["solvers"].items():
            warm = f", warm dx {e['warm_max_abs_dx']:.1e} KKT {e['warm_kkt']:.1e}" if "warm_kkt" in e else ""
            its = f"{e['iterations_cold']}" + (f"/{e['iterations_warm']}" if "iterations_warm" in e else "")
            print(f"    {k:<10} {'ok ' if e['ok'] else 'NOT SOLVED'} obj {e['obj_rel_diff']:.1e}  dx {e['max_abs_dx']:.1e}  KKT {e['kkt']['kkt']:.1e}  it {its}{warm}")


if __name__ == "__main__":
    main()
