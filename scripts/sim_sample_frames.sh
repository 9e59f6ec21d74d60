#!/usr/bin/env bash
# Regenerates the sample frames of docs/simulator.md: one cam0 frame per preset, the same
# instant (OFFSET s into the default EuRoC V1_01 motion, same scene), cropped to the central
# 376x240 pixels at full resolution -> docs/images/sim_<preset>.png, and a 3x enlargement of one
# detailed patch in normal | blur | dark_blur -> docs/images/sim_blur_zoom.png (at full
# resolution a few pixels of blur are hard to see).
#   scripts/sim_sample_frames.sh [BUILD_DIR] [OFFSET]
set -euo pipefail
BUILD="${1:-build}"
OFFSET="${2:-45}"
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
SIM="$ROOT/$BUILD/bin/supervins"
WORK="$(mktemp -d)"
trap 'rm -rf "$WORK"' EXIT
for preset in normal dark blur dark_blur fast; do
  printf 'preset: %s\nduration_s: 0.05\nmotion: {start_offset_s: %s}\n' "$preset" "$OFFSET" > "$WORK/$preset.yaml"
  "$SIM" sim --config "$WORK/$preset.yaml" --out "$WORK/$preset" > "$WORK/$preset.log" 2>&1
  grep -o 'in [0-9:]* (.*)' "$WORK/$preset.log" | sed "s/^/$preset: /" || true
  first="$(ls "$WORK/$preset/mav0/cam0/data" | sort | head -1)"
  cp "$WORK/$preset/mav0/cam0/data/$first" "$WORK/$preset.png"
done
/usr/bin/python3 - "$WORK" "$ROOT/docs/images" <<'PY'
import sys
import cv2
import numpy as np
work, out = sys.argv[1], sys.argv[2]
images = {}
for preset in ["normal", "dark", "blur", "dark_blur", "fast"]:
    image = cv2.imread(f"{work}/{preset}.png", cv2.IMREAD_GRAYSCALE)
    images[preset] = image
    h, w = image.shape
    crop = image[h // 4: h // 4 + h // 2, w // 4: w // 4 + w // 2]
    cv2.imwrite(f"{out}/sim_{preset}.png", crop, [cv2.IMWRITE_PNG_COMPRESSION, 9])
# The 96x64 patch of the normal frame with the most gradient energy (where blur shows best).
normal = images["normal"].astype(np.float32)
energy = np.abs(cv2.Sobel(normal, cv2.CV_32F, 1, 0)) + np.abs(cv2.Sobel(normal, cv2.CV_32F, 0, 1))
box = cv2.boxFilter(energy, -1, (96, 64), normalize=False)
h, w = normal.shape
box[:32, :], box[h - 32:, :], box[:, :48], box[:, w - 48:] = 0, 0, 0, 0
cy, cx = np.unravel_index(np.argmax(box), box.shape)
patches = [images[p][cy - 32: cy + 32, cx - 48: cx + 48] for p in ["normal", "blur", "dark_blur"]]
separator = np.full((64, 2), 255, np.uint8)
strip = np.hstack([patches[0], separator, patches[1], separator, patches[2]])
strip = cv2.resize(strip, None, fx=3, fy=3, interpolation=cv2.INTER_NEAREST)
cv2.imwrite(f"{out}/sim_blur_zoom.png", strip, [cv2.IMWRITE_PNG_COMPRESSION, 9])
print(f"zoom patch centred at pixel ({cx}, {cy})")
PY
for f in "$ROOT"/docs/images/sim_*.png; do echo "$f ($(stat -c %s "$f") bytes)"; done
