"""Image degradations of the conditions this project is built for: low light, blur, noise.

The sensor model follows the project's simulator (src/supervins/sim/image_formation.h): the
image's grey levels are turned into electrons (15 e-/DN at gain 1), scaled by the light level,
then Poisson shot noise and Gaussian read noise (8 e-) are added and the gain converts back to
8-bit grey levels. Low light is therefore noisy the way a real sensor is (relative shot noise
~1/sqrt(electrons), amplified by the gain), not merely darker. Blur (motion along a line, and
defocus as a disc) is applied before the noise, where the optics put it.

Two entry points:
* `random_degradation` draws a random mixture for training (photometric augmentation);
* `CONDITIONS` / `apply_condition` are the four fixed evaluation conditions (normal, dark, blur,
  dark_blur), mirroring the simulator's presets of the same names.

Hard conditions (round 5, issue 15; `random_degradation(rng, hard=True)` and `exposure_step`), all
applied to the scene radiance before the optics and the sensor, as a camera sees them:
* shadows: a random polygon with soft (Gaussian) edges darkened to 25-75 % of the light;
* flicker bands: a rolling shutter under mains-powered light, horizontal sinusoidal bands of
  period 24-240 rows and depth 5-35 %;
* an auto-exposure brightness step between the two images of a pair (`exposure_step`: the light
  of the second view x 0.4-2.5, both directions equally likely in log scale);
* low light with shot and read noise, and motion blur: as before, with the same draws.
`hard=False` (the default) draws exactly what earlier rounds drew, so their recipes reproduce.
"""

from dataclasses import dataclass
from typing import Dict

import cv2
import numpy as np

ELECTRONS_PER_DN = 15.0  # simulator SensorConfig.electrons_per_dn
READ_NOISE_E = 8.0  # simulator SensorConfig.read_noise_electrons


@dataclass
class Degradation:
    light: float = 1.0  # scene light relative to the source photograph (0.1 = 10 %)
    gain: float = 1.0  # analog gain applied to the electrons (restores some brightness)
    motion_blur_px: float = 0.0  # length of a linear motion-blur kernel
    motion_angle_deg: float = 0.0
    defocus_radius_px: float = 0.0  # radius of a disc (defocus) kernel
    gamma: float = 1.0  # output = 255 (v / 255) ^ (1 / gamma)
    contrast: float = 1.0  # about mid-grey, before the sensor
    brightness: float = 0.0  # DN offset, before the sensor
    noise: bool = True
    shadow: float = 0.0  # 0: none; else the light inside the shadow is (1 - shadow)
    shadow_seed: int = 0  # the shadow polygon's geometry
    flicker_depth: float = 0.0  # 0: none; relative amplitude of rolling-shutter flicker bands
    flicker_period_px: float = 100.0
    flicker_phase: float = 0.0


def motion_kernel(length: float, angle_deg: float) -> np.ndarray:
    """Normalised line kernel of the given length (px) and direction, anti-aliased by drawing at 4x."""
    size = int(np.ceil(length)) | 1
    s = 4
    big = np.zeros((size * s, size * s), np.float32)
    c = (size * s - 1) / 2
    dx, dy = np.cos(np.radians(angle_deg)) * length * s / 2, np.sin(np.radians(angle_deg)) * length * s / 2
    cv2.line(big, (int(round(c - dx)), int(round(c - dy))), (int(round(c + dx)), int(round(c + dy))), 1.0, s)
    k = cv2.resize(big, (size, size), interpolation=cv2.INTER_AREA)
    return k / max(k.sum(), 1e-9)


def disc_kernel(radius: float) -> np.ndarray:
    size = 2 * int(np.ceil(radius)) + 1
    s = 4
    big = np.zeros((size * s, size * s), np.float32)
    cv2.circle(big, ((size * s) // 2, (size * s) // 2), int(round(radius * s)), 1.0, -1)
    k = cv2.resize(big, (size, size), interpolation=cv2.INTER_AREA)
    return k / max(k.sum(), 1e-9)


def shadow_mask(h: int, w: int, strength: float, seed: int) -> np.ndarray:
    """Multiplicative light map [h,w]: 1 outside, 1 - strength inside a random polygon (3-7
    vertices spanning 30-100 % of the image) whose edge is blurred by 2-25 px (soft shadows)."""
    r = np.random.default_rng(seed)
    n = int(r.integers(3, 8))
    cx, cy = r.uniform(0, w), r.uniform(0, h)
    size = r.uniform(0.3, 1.0) * max(h, w)
    ang = np.sort(r.uniform(0, 2 * np.pi, n))
    rad = r.uniform(0.3, 1.0, n) * size
    pts = np.stack([cx + rad * np.cos(ang), cy + rad * np.sin(ang)], 1).round().astype(np.int32)
    m = np.zeros((h, w), np.float32)
    cv2.fillPoly(m, [pts], 1.0)
    sigma = float(r.uniform(2, 25))
    m = cv2.GaussianBlur(m, (0, 0), sigma)
    return 1.0 - strength * m


def flicker_bands(h: int, w: int, depth: float, period_px: float, phase: float) -> np.ndarray:
    """Multiplicative light map [h,w] of rolling-shutter flicker: 1 + depth sin(2 pi y / period + phase)."""
    y = np.arange(h, dtype=np.float32)[:, None]
    return np.broadcast_to(1.0 + depth * np.sin(2 * np.pi * y / period_px + phase), (h, w)).astype(np.float32)


def degrade(image: np.ndarray, d: Degradation, rng: np.random.Generator) -> np.ndarray:
    """Applies `d` to a grey image (uint8 or float in DN, 0..255); returns float32 DN in 0..255."""
    img = image.astype(np.float32)
    img = np.clip((img - 127.5) * d.contrast + 127.5 + d.brightness, 0, 255)
    h, w = img.shape
    if d.shadow > 0:
        img = img * shadow_mask(h, w, d.shadow, d.shadow_seed)
    if d.flicker_depth > 0:
        img = np.clip(img * flicker_bands(h, w, d.flicker_depth, d.flicker_period_px, d.flicker_phase), 0, 255)
    if d.motion_blur_px >= 1.5:
        img = cv2.filter2D(img, -1, motion_kernel(d.motion_blur_px, d.motion_angle_deg), borderType=cv2.BORDER_REFLECT)
    if d.defocus_radius_px >= 0.75:
        img = cv2.filter2D(img, -1, disc_kernel(d.defocus_radius_px), borderType=cv2.BORDER_REFLECT)
    electrons = img * ELECTRONS_PER_DN * d.light
    if d.noise:
        electrons = rng.poisson(np.maximum(electrons, 0)).astype(np.float32)
        electrons += rng.normal(0, READ_NOISE_E, electrons.shape).astype(np.float32)
    dn = np.clip(electrons * d.gain / ELECTRONS_PER_DN, 0, 255)
    if d.gamma != 1.0:
        dn = 255.0 * (dn / 255.0) ** (1.0 / d.gamma)
    return np.round(dn).astype(np.float32)


def random_degradation(rng: np.random.Generator, hard: bool = False) -> Degradation:
    """Training augmentation: about a third of the samples clean-ish, the rest dark and/or blurred,
    with random gamma and contrast. Ranges cover and exceed the evaluation conditions. With
    `hard`, also shadows (40 % of the samples) and flicker bands (25 %), drawn after the others."""
    d = Degradation()
    d.contrast = float(rng.uniform(0.6, 1.3))
    d.brightness = float(rng.uniform(-25, 25))
    d.gamma = float(np.exp(rng.uniform(np.log(0.7), np.log(1.5))))
    r = rng.uniform()
    if r < 0.55:  # low light: 3 % .. 60 % of the light, gain restores part of the brightness
        d.light = float(np.exp(rng.uniform(np.log(0.03), np.log(0.6))))
        d.gain = float(np.clip(rng.uniform(0.5, 1.2) / d.light, 1.0, 12.0))
    if rng.uniform() < 0.5:
        d.motion_blur_px = float(rng.uniform(2, 14))
        d.motion_angle_deg = float(rng.uniform(0, 180))
    if rng.uniform() < 0.25:
        d.defocus_radius_px = float(rng.uniform(0.8, 2.5))
    if hard:
        if rng.uniform() < 0.4:
            d.shadow = float(rng.uniform(0.25, 0.75))
            d.shadow_seed = int(rng.integers(0, 2**31))
        if rng.uniform() < 0.25:
            d.flicker_depth = float(rng.uniform(0.05, 0.35))
            d.flicker_period_px = float(np.exp(rng.uniform(np.log(24), np.log(240))))
            d.flicker_phase = float(rng.uniform(0, 2 * np.pi))
    return d


def exposure_step(rng: np.random.Generator, d: Degradation) -> Degradation:
    """The second view of a pair after an auto-exposure change: d's light x 0.4-2.5 (log-uniform);
    the gain is kept, so the image gets brighter or darker and its noise changes with the light."""
    out = Degradation(**vars(d))
    out.light = float(d.light * np.exp(rng.uniform(np.log(0.4), np.log(2.5))))
    return out


# The four evaluation conditions, after the simulator's presets (sim_config.cpp):
#   dark      10 % light, gain 4 (40 % of the brightness, shot + read noise amplified 4x);
#   blur      same brightness as normal, a 9 px motion blur (random direction per image) and a
#             slight defocus (the simulator's 20 ms exposure at walking speed gives ~5-15 px);
#   dark_blur both.
CONDITIONS: Dict[str, Degradation] = {
    "normal": Degradation(),
    "dark": Degradation(light=0.1, gain=4.0),
    "blur": Degradation(motion_blur_px=9.0, defocus_radius_px=1.0),
    "dark_blur": Degradation(light=0.1, gain=4.0, motion_blur_px=9.0, defocus_radius_px=1.0),
}


def apply_condition(image: np.ndarray, condition: str, rng: np.random.Generator) -> np.ndarray:
    base = CONDITIONS[condition]
    d = Degradation(**vars(base))
    d.motion_angle_deg = float(rng.uniform(0, 180))
    return degrade(image, d, rng)
