#!/usr/bin/env bash
# Regenerates the hard presets' sample frames of docs/simulator.md ("Hard presets"): one cam0
# frame per preset at the same instant (OFFSET s into EuRoC MH_04's motion, machine hall, seed
# 304 as in the hard suite), cropped to the central 376x240 pixels -> docs/images/sim_hard_<preset>.png;
# a strip of frames around a light switch (every lamp off 0.1 s in; the AEC recovering) ->
# sim_hard_lights_off_strip.png; five consecutive frames of the flicker preset (25 Hz camera,
# 120 Hz flicker) -> sim_hard_flicker_strip.png. Each strip frame is labelled with its mean DN,
# exposure and gain from cam0/exposure.csv.
#   scripts/sim_hard_sample_frames.sh [BUILD_DIR] [OFFSET]
set -euo pipefail
BUILD="${1:-build}"
OFFSET="${2:-30}"
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
SIM="$ROOT/$BUILD/bin/supervins"
WORK="$(mktemp -d)"
trap 'rm -rf "$WORK"' EXIT
motion="motion: {trajectory: \"euroc:MH_04_difficult.csv\", start_offset_s: $OFFSET}"
run() {  # name, preset, duration, extra yaml
  printf 'preset: %s\nduration_s: %s\nseed: 304\nrig: {stereo: false}\n%s\n%s\n' "$2" "$3" "$motion" "$4" \
    > "$WORK/$1.yaml"
  "$SIM" sim --config "$WORK/$1.yaml" --out "$WORK/$1" > "$WORK/$1.log" 2>&1
  grep -o 'in [0-9:]* (.*)' "$WORK/$1.log" | sed "s/^/$1: /" || true
}
for preset in normal aec shadows night low_texture; do run "$preset" "$preset" 0.05 ""; done
# The hard preset's light switch is at 15 s: a 0.05 s sample has none.
run hard hard 0.05 "lighting: {events: []}"
run lights_off lights_off 0.6 "lighting: {events: [{time_s: 0.1, light: all, level: 0}]}"
run flicker flicker 0.2 ""
/usr/bin/python3 - "$WORK" "$ROOT/docs/images" <<'PY'
import csv
import os
import sys
import cv2
import numpy as np
work, out = sys.argv[1], sys.argv[2]

def frames(name):
    folder = f"{work}/{name}/mav0/cam0"
    with open(f"{folder}/exposure.csv") as f:
        rows = [r for r in csv.reader(f) if r and not r[0].startswith("#")]
    return [(cv2.imread(f"{folder}/data/{r[0]}.png", cv2.IMREAD_GRAYSCALE), int(r[1]) * 1e-6, float(r[2])) for r in rows]

def crop(image):
    h, w = image.shape
    return image[h // 4: h // 4 + h // 2, w // 4: w // 4 + w // 2]

for preset in ["normal", "aec", "shadows", "night", "low_texture", "hard"]:
    image, exposure, gain = frames(preset)[0]
    cv2.imwrite(f"{out}/sim_hard_{preset}.png", crop(image), [cv2.IMWRITE_PNG_COMPRESSION, 9])
    print(f"{preset}: mean {image.mean():.1f} DN, exposure {exposure:.2f} ms, gain {gain:.2f}")

def strip(name, picks, path):
    f = frames(name)
    tiles = []
    for k in picks:
        image, exposure, gain = f[k]
        tile = cv2.resize(image, (250, 160), interpolation=cv2.INTER_AREA)
        cv2.rectangle(tile, (0, 0), (250, 18), 0, cv2.FILLED)
        cv2.putText(tile, f"#{k} {image.mean():.0f} DN {exposure:.1f} ms x{gain:.1f}", (3, 13),
                    cv2.FONT_HERSHEY_SIMPLEX, 0.4, 255, 1, cv2.LINE_AA)
        tiles.append(tile)
        print(f"{name} frame {k}: mean {image.mean():.1f} DN, exposure {exposure:.2f} ms, gain {gain:.2f}")
    separator = np.full((160, 2), 255, np.uint8)
    row = tiles[0]
    for t in tiles[1:]:
        row = np.hstack([row, separator, t])
    cv2.imwrite(path, row, [cv2.IMWRITE_PNG_COMPRESSION, 9])

strip("lights_off", [1, 2, 3, 5, 8, 12], f"{out}/sim_hard_lights_off_strip.png")
strip("flicker", [0, 1, 2, 3, 4], f"{out}/sim_hard_flicker_strip.png")
PY
for f in "$ROOT"/docs/images/sim_hard_*.png; do echo "$f ($(stat -c %s "$f") bytes)"; done
