"""Real photographs from Debian packages: the training set and the held-out evaluation set.

Sources (installed by scripts/install_deps.sh; licences in models/MODEL_CARD.md):
* plasma-workspace-wallpapers  /usr/share/wallpapers/<Name>/contents/images/<largest>
* mate-backgrounds             /usr/share/backgrounds/mate/{nature,desktop,abstract}/*.jpg|png
Duplicates at several resolutions are collapsed (one file per wallpaper / picture name).

The split is by photograph, never by crop: every fifth photograph in name order is held out for
the evaluation, so no pixel of an evaluation image was seen in training.
"""

import glob
import hashlib
import os
import re
from typing import List, Tuple

import cv2
import numpy as np

WALLPAPERS = "/usr/share/wallpapers"
MATE = "/usr/share/backgrounds/mate"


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
    return photos


def split_photos() -> Tuple[List[str], List[str]]:
    """(training, held_out) photographs."""
    photos = list_photos()
    train = [p for i, p in enumerate(photos) if i % 5 != 2]
    held = [p for i, p in enumerate(photos) if i % 5 == 2]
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
                 min_fraction: float = 0.25, max_fraction: float = 0.9) -> List[np.ndarray]:
    """n crops of the photograph resized to (height, width); each crop covers a random fraction of
    the photograph's width (so the scale of the content varies)."""
    ph, pw = img.shape
    out = []
    for _ in range(n):
        frac = rng.uniform(min_fraction, max_fraction)
        cw = int(min(pw, frac * pw))
        ch = int(cw * height / width)
        if ch > ph:
            ch = ph
            cw = int(ch * width / height)
        x0 = int(rng.integers(0, pw - cw + 1))
        y0 = int(rng.integers(0, ph - ch + 1))
        crop = img[y0:y0 + ch, x0:x0 + cw]
        out.append(cv2.resize(crop, (width, height), interpolation=cv2.INTER_AREA))
    return out


def photo_fingerprint(paths: List[str]) -> str:
    """Identifies the photo set (names and sizes) so that caches are rebuilt when it changes."""
    h = hashlib.sha256()
    for p in paths:
        h.update(f"{p}:{os.path.getsize(p)}\n".encode())
    return h.hexdigest()[:16]
