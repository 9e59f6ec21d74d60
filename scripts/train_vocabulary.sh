#!/usr/bin/env bash
# Trains the shipped loop-closure vocabulary, models/vocabulary_superpoint_supervins.bin:
# descriptors of the project's SuperPoint (models/superpoint_supervins.safetensors) on
#  - the photographs of Debian's wallpaper packages (scripts/install_deps.sh), downscaled to
#    752 px wide so their features have the scale of a 752x480 camera image, and
#  - simulator frames: two short sequences (normal light and dark) with their own seeds, so the
#    scenes differ from the benchmark suite's.
# k = 10, L = 5 (up to 100k words). `make vocabulary` runs it; see docs/benchmarks.md.
#
# Environment: SUPERVINS (the binary, default build/bin/supervins), WORK (scratch folder,
# default /tmp/supervins-vocab), OUT (default models/vocabulary_superpoint_supervins.bin).
set -euo pipefail
cd "$(dirname "$0")/.."
SUPERVINS=${SUPERVINS:-build/bin/supervins}
WORK=${WORK:-/tmp/supervins-vocab}
OUT=${OUT:-models/vocabulary_superpoint_supervins.bin}
mkdir -p "$WORK/photos"

# 1. Photographs: every JPEG/PNG of the wallpaper folders (one per KDE wallpaper), grey, 752 px wide.
/usr/bin/python3 - "$WORK/photos" <<'PY'
import glob, os, sys
import cv2
out = sys.argv[1]
files = sorted(glob.glob("/usr/share/backgrounds/**/*.jpg", recursive=True) +
               glob.glob("/usr/share/backgrounds/**/*.png", recursive=True))
# KDE's wallpapers come in several resolutions of one picture: the largest of each.
def area(path):
    w, h = os.path.splitext(os.path.basename(path))[0].split("x")
    return int(w) * int(h)
for folder in sorted(glob.glob("/usr/share/wallpapers/*/contents/images")):
    sizes = [f for f in glob.glob(folder + "/*.*") if os.path.splitext(os.path.basename(f))[0].count("x") == 1]
    if sizes:
        files.append(max(sizes, key=area))
written = 0
for i, f in enumerate(files):
    dst = os.path.join(out, "photo_%04d.png" % i)
    if os.path.exists(dst):
        written += 1
        continue
    img = cv2.imread(f, cv2.IMREAD_GRAYSCALE)
    if img is None or min(img.shape) < 200:
        continue
    scale = 752.0 / img.shape[1]
    img = cv2.resize(img, (752, max(1, round(img.shape[0] * scale))), interpolation=cv2.INTER_AREA)
    if not cv2.imwrite(dst, img):
        sys.exit("cannot write " + dst)
    written += 1
print("photos: %d of %d files" % (written, len(files)))
PY

# 2. Simulator frames (10 s each, 20 Hz).
for spec in "normal 7" "dark 8"; do
  set -- $spec
  dir="$WORK/sim_$1_s$2"
  if [ ! -f "$dir/mav0/cam0/data.csv" ]; then
    "$SUPERVINS" sim --preset "$1" --seed "$2" --duration 10 --out "$dir" --overwrite
  fi
done

# 3. Training.
/usr/bin/time -v "$SUPERVINS" vocab train --images "$WORK/photos/*.png" \
  --dataset "$WORK/sim_normal_s7" --dataset "$WORK/sim_dark_s8" \
  --extractor superpoint --weights models/superpoint_supervins.safetensors --max-features 600 \
  --k 10 --levels 5 --out "$OUT" 2>&1 | tee "$WORK/train.log"
"$SUPERVINS" vocab info "$OUT"
