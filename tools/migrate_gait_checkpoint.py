"""One-off migration of checkpoints/gait_transition from the pre-platform format (policy.safetensors
with tensor `params` + policy.toml) to the platform's ES checkpoint (model_latest.safetensors with
`es.params` + model_latest.toml = EsCheckpointMeta with the run config as [env_config])."""
import json, struct, sys, re
src, meta_template, dst = sys.argv[1], sys.argv[2], sys.argv[3]
raw = open(f"{src}/policy.safetensors", "rb").read()
n = struct.unpack("<Q", raw[:8])[0]
header = json.loads(raw[8:8 + n])
body = raw[8 + n:]
assert set(k for k in header if k != "__metadata__") == {"params"}, header.keys()
header["es.params"] = header.pop("params")
h = json.dumps(header, separators=(",", ":")).encode()
h += b" " * ((8 - len(h) % 8) % 8)
open(f"{dst}/model_latest.safetensors", "wb").write(struct.pack("<Q", len(h)) + h + body)
metrics = [json.loads(l) for l in open(f"{src}/train_metrics.jsonl")]
last = metrics[-1]
toml = open(meta_template).read()
toml = re.sub(r"^iteration = \d+", f"iteration = {last['iteration']}", toml, flags=re.M)
toml = re.sub(r"^total_steps = \d+", f"total_steps = {last['total_steps']}", toml, flags=re.M)
toml = re.sub(r"^best_return = .*", f"best_return = {max(m['max_return'] for m in metrics)!r}", toml, flags=re.M)
toml = re.sub(r"^iterations = \d+", f"iterations = {last['iteration']}", toml, flags=re.M)
open(f"{dst}/model_latest.toml", "w").write(toml)
