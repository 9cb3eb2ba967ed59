#!/usr/bin/env python3
"""Checks `hilo export onnx` against onnxruntime for every pretrained checkpoint.

For each checkpoint folder under checkpoints/ (every `model_latest.toml`, or the ones named on
the command line) it runs

    hilo export onnx --checkpoint DIR -o DIR.onnx --reference-out DIR.json \
        --reference-samples N --reference-seed S

which writes the ONNX model and N seeded random observations (unit-normal rows and x10 and
x1000 rows that drive a normalised policy into its +-10 clamp) with the actions hilo's own
inference (`PolicyRunner::act`) gives for them. The model is validated with `onnx.checker`
(full check, shape inference included), its metadata checked against the reference file, and
run in onnxruntime (CPU) on all rows in one batch and on single rows (the batch dimension is
symbolic). Prints the max abs error per checkpoint; exits 1 if the error on the x1 rows exceeds --tol (1e-5) or any error exceeds
--tol x max(1, |action|).

Run through tools/onnx_check.sh, which installs onnxruntime, onnx and numpy into .venv-tools
and builds the release `hilo`.
"""

import argparse
import json
import pathlib
import subprocess
import sys
import tempfile

import numpy as np
import onnx
import onnx.numpy_helper
import onnxruntime as ort

ROOT = pathlib.Path(__file__).resolve().parent.parent


def pretrained() -> list[pathlib.Path]:
    return sorted(p.parent for p in (ROOT / "checkpoints").rglob("model_latest.toml"))


def clamped_entries(model: onnx.ModelProto, obs: np.ndarray) -> int | None:
    """Entries of `obs` that the folded normaliser clamps (None: the model has none)."""
    inits = {t.name: onnx.numpy_helper.to_array(t) for t in model.graph.initializer}
    if "obs_mean" not in inits:
        return None
    z = (obs - inits["obs_mean"]) * inits["obs_inv_std"]
    return int(np.count_nonzero(np.abs(z) > inits["obs_clip_max"]))


def check(hilo: str, ckpt: pathlib.Path, out: pathlib.Path, samples: int, seed: int) -> dict:
    name = str(ckpt.relative_to(ROOT)) if ckpt.is_relative_to(ROOT) else str(ckpt)
    stem = out / name.replace("/", "_")
    onnx_path, ref_path = stem.with_suffix(".onnx"), stem.with_suffix(".json")
    subprocess.run(
        [hilo, "export", "onnx", "--checkpoint", str(ckpt), "-o", str(onnx_path), "--reference-out", str(ref_path),
         "--reference-samples", str(samples), "--reference-seed", str(seed)],
        check=True, stderr=subprocess.DEVNULL)
    model = onnx.load(str(onnx_path))
    onnx.checker.check_model(model, full_check=True)
    meta = {p.key: p.value for p in model.metadata_props}
    ref = json.loads(ref_path.read_text())
    obs = np.asarray(ref["obs"], dtype=np.float32)  # the JSON holds the f32 values exactly
    want = np.asarray(ref["actions"], dtype=np.float64)
    od, ad = ref["obs_dim"], ref["act_dim"]
    groups = json.loads(meta["obs_groups"])
    problems = []
    if meta["task"] != ref["task"] or int(meta["obs_dim"]) != od or int(meta["act_dim"]) != ad:
        problems.append(f"metadata task/obs_dim/act_dim {meta['task']}/{meta['obs_dim']}/{meta['act_dim']} != reference {ref['task']}/{od}/{ad}")
    if sum(int(np.prod(g["shape"])) for g in groups) != od or len(json.loads(meta["action_names"])) != ad:
        problems.append("obs_groups or action_names do not add up to obs_dim/act_dim")
    sess = ort.InferenceSession(str(onnx_path), providers=["CPUExecutionProvider"])
    (i,), (o,) = sess.get_inputs(), sess.get_outputs()
    if (i.name, i.shape, o.name, o.shape) != ("obs", ["batch", od], "actions", ["batch", ad]):
        problems.append(f"signature {i.name}{i.shape} -> {o.name}{o.shape}")
    got = sess.run(["actions"], {"obs": obs})[0]
    abs_err = np.abs(got.astype(np.float64) - want)
    err = float(np.max(abs_err))
    # per observation scale (rows cycle through ref["scales"]): where the error comes from
    scale = np.asarray(ref["scales"])[np.arange(len(obs)) % len(ref["scales"])]
    by_scale = {f"x{s:g}": float(np.max(abs_err[scale == s])) for s in sorted(set(ref["scales"])) if np.any(scale == s)}
    # one row at a time: a batch of 1 through the same model
    single = np.concatenate([sess.run(["actions"], {"obs": obs[r:r + 1]})[0] for r in range(min(8, len(obs)))])
    err_single = float(np.max(np.abs(single.astype(np.float64) - want[:len(single)])))
    # what passes: |error| <= tol for actions of magnitude <= 1, relative beyond (f32 rounds
    # relative to the value; the x10/x1000 rows drive PPO actions to ~100, where one f32 step is
    # ~8e-6 and onnxruntime's kernel choice per CPU decides which way it rounds)
    scaled = float(np.max(abs_err / np.maximum(1.0, np.abs(want))))
    return {
        "checkpoint": name, "task": meta["task"], "algorithm": meta["algorithm"], "rows": len(obs), "obs_dim": od,
        "act_dim": ad, "max_abs_error": max(err, err_single), "max_scaled_error": scaled, "max_abs_error_by_scale": by_scale,
        "max_abs_action": float(np.max(np.abs(want))),
        "clamped_entries": clamped_entries(model, obs), "problems": problems,
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("checkpoints", nargs="*", type=pathlib.Path, help="checkpoint folders (default: all under checkpoints/)")
    ap.add_argument("--hilo", default=str(ROOT / "target/release/hilo"), help="the hilo binary")
    ap.add_argument("--samples", type=int, default=256, help="observation rows per checkpoint (default 256)")
    ap.add_argument("--seed", type=int, default=0, help="seed of the observations")
    ap.add_argument("--tol", type=float, default=1e-5, help="largest error that passes, absolute up to |action| 1 and relative beyond (default 1e-5)")
    ap.add_argument("--keep", type=pathlib.Path, help="write the .onnx and .json files here (default: a temporary folder)")
    ap.add_argument("--json", type=pathlib.Path, help="also write the results as JSON to this file")
    a = ap.parse_args()
    ckpts = [c.resolve() for c in a.checkpoints] or pretrained()
    if not ckpts:
        print("no checkpoints found under checkpoints/", file=sys.stderr)
        return 1
    print(f"onnxruntime {ort.__version__}, onnx {onnx.__version__}; {a.samples} rows per checkpoint, seed {a.seed}, tolerance {a.tol:g}")
    print(f"{'checkpoint':<41} {'task':<17} {'algo':<4} {'obs':>4} {'act':>4} {'clamped':>7} {'max|a|':>8} "
          f"{'err x1':>9} {'err x10':>9} {'err x1000':>9} {'max abs err':>11} {'scaled err':>10}")
    results, failed = [], 0
    with tempfile.TemporaryDirectory() as tmp:
        out = a.keep or pathlib.Path(tmp)
        out.mkdir(parents=True, exist_ok=True)
        for c in ckpts:
            r = check(a.hilo, c, out, a.samples, a.seed)
            bad = r["max_scaled_error"] > a.tol or r["max_abs_error_by_scale"].get("x1", 0.0) > a.tol or r["problems"]
            failed += bool(bad)
            clamped = "-" if r["clamped_entries"] is None else str(r["clamped_entries"])
            scales = " ".join(f"{r['max_abs_error_by_scale'].get(k, float('nan')):>9.2e}" for k in ("x1", "x10", "x1000"))
            print(f"{r['checkpoint']:<41} {r['task']:<17} {r['algorithm']:<4} {r['obs_dim']:>4} {r['act_dim']:>4} {clamped:>7} "
                  f"{r['max_abs_action']:>8.3g} {scales} {r['max_abs_error']:>11.3e} {r['max_scaled_error']:>10.2e}{'  FAIL' if bad else ''}")
            for p in r["problems"]:
                print(f"  {p}")
            results.append(r)
    if a.json:
        a.json.write_text(json.dumps({"tolerance": a.tol, "samples": a.samples, "seed": a.seed, "results": results}, indent=2))
    print(f"{len(results) - failed} passed, {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
