"""Real photographs from Debian packages: the training set and the held-out evaluation set.

Sources (installed by scripts/install_deps.sh; licences in models/MODEL_CARD.md):
* plasma-workspace-wallpapers  /usr/share/wallpapers/<Name>/contents/images/<largest>
* mate-backgrounds             /usr/share/backgrounds/mate/{nature,desktop,abstract}/*.jpg|png
* lomiri-wallpapers, ukui-wallpapers  /usr/share/backgrounds/*.jpg|png (photographs)
Duplicates at several resolutions are collapsed (one file per wallpaper / picture name).

Many desktop wallpapers are smooth gradients or out-of-focus bokeh: on such an image no method
can estimate a homography, and a detector trained on it learns nothing. So every crop (training
and evaluation alike) must be textured: at least MIN_TEXTURED_BLOCKS of its 32x32 blocks must have
a mean gradient magnitude of MIN_BLOCK_GRADIENT DN/px or more (`textured_fraction`), and only
photographs that give such crops are used at all (`textured_photos`).

The split is by photograph, never by crop: every third textured photograph in name order is held
out for the evaluation, so no pixel of an evaluation image was seen in training.
"""

import glob
import hashlib
import json
import os
import re
from typing import List, Tuple

import cv2
import numpy as np

WALLPAPERS = "/usr/share/wallpapers"
MATE = "/usr/share/backgrounds/mate"
BACKGROUNDS = "/usr/share/backgrounds"

# Texture criterion (see the module docstring). 4 DN/px over a 32x32 block is a weak edge or a
# fine texture; smooth gradients and bokeh stay below 1 DN/px.
MIN_BLOCK_GRADIENT = 4.0
MIN_TEXTURED_BLOCKS = 0.5
CACHE = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "data", "textured_photos.json")


def list_photos() -> List[str]:
    photos = []
    for d in sorted(glob.glob(os.path.join(WALLPAPERS, "*", ""))):
        files = [f for f in glob.glob(os.path.join(d, "**", "*"), recursive=True)
                 if f.lower().endswith((".jpg", ".png")) and "screenshot" not in f.lower()]
        if files:
            photos.append(max(files, key=os.path.getsize))
    by_name = {}
    for f in sorted(glob.glob(os.path.join(MATE, "*", "*"))):
        if not f.lower().endswith((".jpg", ".png")):
            continue
        name = re.sub(r"_\d+x\d+$", "", os.path.splitext(os.path.basename(f))[0])
        if name not in by_name or os.path.getsize(f) < os.path.getsize(by_name[name]):
            by_name[name] = f  # the smallest copy of a picture is enough (we downscale anyway)
    photos += sorted(by_name.values())
    photos += sorted(f for f in glob.glob(os.path.join(BACKGROUNDS, "*")) if f.lower().endswith((".jpg", ".png")))
    return photos


def textured_fraction(img: np.ndarray, block: int = 32) -> float:
    """Share of the block x block tiles of a grey image whose mean gradient magnitude (Sobel, in
    DN per pixel) is at least MIN_BLOCK_GRADIENT."""
    f = img.astype(np.float32)
    gx = cv2.Sobel(f, cv2.CV_32F, 1, 0, ksize=3) / 8.0
    gy = cv2.Sobel(f, cv2.CV_32F, 0, 1, ksize=3) / 8.0
    m = np.sqrt(gx * gx + gy * gy)
    h, w = (m.shape[0] // block) * block, (m.shape[1] // block) * block
    tiles = m[:h, :w].reshape(h // block, block, w // block, block).mean(axis=(1, 3))
    return float((tiles >= MIN_BLOCK_GRADIENT).mean())


def textured_photos(paths: List[str] = None) -> List[str]:
    """The photographs that give textured crops: at least 3 of 30 random 480x640 crops pass the
    criterion. Cached in training/data/ (keyed by the photo set's fingerprint)."""
    paths = list_photos() if paths is None else paths
    key = photo_fingerprint(paths) + f"_{MIN_BLOCK_GRADIENT}_{MIN_TEXTURED_BLOCKS}"
    if os.path.exists(CACHE):
        with open(CACHE) as f:
            cached = json.load(f)
        if cached.get("key") == key:
            return cached["photos"]
    keep = []
    for i, p in enumerate(paths):
        crops = random_crops(load_grey(p), 30, 480, 640, np.random.default_rng([7, i]))
        if sum(textured_fraction(c) >= MIN_TEXTURED_BLOCKS for c in crops) >= 3:
            keep.append(p)
    os.makedirs(os.path.dirname(CACHE), exist_ok=True)
    with open(CACHE + ".tmp", "w") as f:
        json.dump({"key": key, "photos": keep}, f, indent=0)
    os.replace(CACHE + ".tmp", CACHE)
    return keep


def split_photos() -> Tuple[List[str], List[str]]:
    """(training, held_out) photographs, both textured (textured_photos)."""
    photos = textured_photos()
    train = [p for i, p in enumerate(photos) if i % 3 != 1]
    held = [p for i, p in enumerate(photos) if i % 3 == 1]
    return train, held


def load_grey(path: str, max_side: int = 1600) -> np.ndarray:
    img = cv2.imread(path, cv2.IMREAD_GRAYSCALE)
    if img is None:
        raise FileNotFoundError(f"{path}: not a readable image")
    s = max_side / max(img.shape)
    if s < 1:
        img = cv2.resize(img, None, fx=s, fy=s, interpolation=cv2.INTER_AREA)
    return img


def random_crops(img: np.ndarray, n: int, height: int, width: int, rng: np.random.Generator,
                 min_fraction: float = 0.25, max_fraction: float = 0.9, min_texture: float = 0.0,
                 max_tries: int = 20) -> List[np.ndarray]:
    """n crops of the photograph resized to (height, width); each crop covers a random fraction of
    the photograph's width (so the scale of the content varies). With min_texture > 0 a crop is
    kept only when its textured_fraction reaches it (up to max_tries draws per crop; the best
    draw is kept when none does, so that n crops always come back)."""
    ph, pw = img.shape
    out = []
    for _ in range(n):
        best, best_t = None, -1.0
        for _ in range(max_tries if min_texture > 0 else 1):
            crop = _random_crop(img, ph, pw, height, width, rng, min_fraction, max_fraction)
            t = textured_fraction(crop) if min_texture > 0 else 1.0
            if t > best_t:
                best, best_t = crop, t
            if t >= min_texture:
                break
        out.append(best)
    return out


def _random_crop(img, ph, pw, height, width, rng, min_fraction, max_fraction):
    frac = rng.uniform(min_fraction, max_fraction)
    cw = int(min(pw, frac * pw))
    ch = int(cw * height / width)
    if ch > ph:
        ch = ph
        cw = int(ch * width / height)
    x0 = int(rng.integers(0, pw - cw + 1))
    y0 = int(rng.integers(0, ph - ch + 1))
    crop = img[y0:y0 + ch, x0:x0 + cw]
    return cv2.resize(crop, (width, height), interpolation=cv2.INTER_AREA)


def photo_fingerprint(paths: List[str]) -> str:
    """Identifies the photo set (names and sizes) so that caches are rebuilt when it changes."""
    h = hashlib.sha256()
    for p in paths:
        h.update(f"{p}:{os.path.getsize(p)}\n".encode())
    return h.hexdigest()[:16]
