#!/usr/bin/env python3
"""Steps one MuJoCo bench scenario N times through `rollout` (for instruction counts: run under
callgrind for two N and difference, see tools/callgrind_mujoco.sh).
Usage: mujoco_steps.py SCENARIO OPTION_SET N   (option sets: tools/mujoco_compare.py option_sets)"""
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import mujoco_compare as mc  # noqa: E402

scenario, option_set, n = sys.argv[1], sys.argv[2], int(sys.argv[3])
cache = os.path.join(os.environ.get("TMPDIR", "/tmp"), "hilo_mujoco_steps_cache.json")
if os.path.exists(cache):
    with open(cache) as f:
        xml, h = json.load(f)
else:
    xml = mc.export_mjcf(0.002)
    h = json.loads(mc.run([os.path.join(mc.TARGET, "release", "examples", "mujoco_scenarios"), "0.002"]))
    with open(cache, "w") as f:
        json.dump([xml, h], f)
r = mc.time_mujoco(mc.option_sets(xml)[option_set], h, scenario, n, 0.002, warmup=100)
print(json.dumps(r))
