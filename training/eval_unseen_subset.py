#!/usr/bin/python3
"""Round comparison on the held-out photographs that round 1 never trained on.

    /usr/bin/python3 training/eval_unseen_subset.py SUPERPOINT.safetensors LIGHTGLUE.safetensors OUT.json \
        [METHODS [CONDITIONS]]

METHODS (default ours_superpoint_lightglue,ours_superpoint_mnn) and CONDITIONS (default all four)
restrict a quick check, e.g. `ours_superpoint_mnn blur,dark_blur` for the descriptors alone; the
pairs and degradations stay those of the full run.

Round 1 (the shipped weights) was trained on the old photograph split (commit cd2fc08: 46 pictures,
every fifth held out); 4 of the current 7 held-out photographs were among its training pictures.
This evaluates ours on the pairs of the other 3 (UNSEEN) only, with exactly the pairs and
degradations of eval_features.py (same seeds, same pair indices), and takes the baselines'
per-pair results from eval_features.py's cache (run eval_features.py first). Prints homography
accuracy at 3 px per condition and method.
"""
import glob
import json
import os
import sys

import numpy as np
import torch
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import eval_features as ev  # noqa: E402
from supervins_training import photometric  # noqa: E402
torch.set_num_threads(1)
sp, lg, out = sys.argv[1], sys.argv[2], sys.argv[3]
OURS = sys.argv[4].split(",") if len(sys.argv) > 4 else ["ours_superpoint_lightglue", "ours_superpoint_mnn"]
CONDITIONS = sys.argv[5].split(",") if len(sys.argv) > 5 else ["normal", "dark", "blur", "dark_blur"]
UNSEEN = ("backgrounds/Kleiber_by_Lukas_Baubkus.jpg", "backgrounds/aitzgorri_by_Aitzol_Berasategi.jpg", "backgrounds/life_by_Aitzol_Berasategi.jpg")
pairs = ev.make_pairs(8, 480, 640, 0)
keep = [i for i, p in enumerate(pairs) if p[0] in UNSEEN]
models = {"ours": ev.Ours(sp, lg)}
cache = json.load(open(sorted(glob.glob(os.path.join(ev.common.RUNS_DIR, "eval_baselines_8_480x640_seed0_56_1024_*.json")))[0]))
res = {}
for ci, cond in enumerate(["normal", "dark", "blur", "dark_blur"]):  # ci seeds the degradations
    if cond not in CONDITIONS:
        continue
    res[cond] = {m: [] for m in ev.METHODS if not m.startswith("ours") or m in OURS}
    for m in res[cond]:
        if not m.startswith("ours"):
            res[cond][m] = [cache[cond][m][i] for i in keep]
    for pi in keep:
        _, img0, img1, H = pairs[pi]
        rng = np.random.default_rng([0, ci, pi])
        d0 = np.clip(photometric.apply_condition(img0, cond, rng), 0, 255).astype(np.uint8)
        d1 = np.clip(photometric.apply_condition(img1, cond, rng), 0, 255).astype(np.uint8)
        c = {}
        for m in OURS:
            res[cond][m].append(ev.evaluate_pair(m, models, d0, d1, H, 640, 480, c))
    print(cond, flush=True)
t = ev.summarise(res)
json.dump({"pairs": len(keep), "table": t}, open(out, "w"), indent=1)
for cond in t:
    print(cond, " ".join(f"{m}:{t[cond][m]['h_acc_3px']:.2f}" for m in t[cond]))
