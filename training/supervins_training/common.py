"""What every training stage shares: device and precision, resumable checkpoints, progress."""

import argparse
import contextlib
import json
import os
import sys
import time
from typing import Dict, Optional

import torch

TRAINING_DIR = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
REPO_DIR = os.path.dirname(TRAINING_DIR)
DATA_DIR = os.path.join(TRAINING_DIR, "data")
RUNS_DIR = os.path.join(TRAINING_DIR, "runs")

# The project's SuperPoint variant: a quarter of the official width in stage 1, half elsewhere,
# 128-d descriptors (see models/MODEL_CARD.md for the speed that motivates it).
SUPERPOINT_WIDTHS = (16, 32, 64, 64, 128)
SUPERPOINT_DESCRIPTOR_DIM = 128


def add_common_args(parser: argparse.ArgumentParser, default_run: str) -> None:
    parser.add_argument("--device", default="cpu", help="cpu (default) or cuda")
    parser.add_argument("--run-dir", default=os.path.join(RUNS_DIR, default_run),
                        help="checkpoints and logs (resumed from when present)")
    parser.add_argument("--fresh", action="store_true", help="ignore an existing checkpoint")
    parser.add_argument("--no-bf16", action="store_true", help="train in fp32 (bf16 autocast is ~2x faster on CPU)")
    parser.add_argument("--threads", type=int, default=0, help="torch threads (0: torch's default)")
    parser.add_argument("--seed", type=int, default=0)


def setup(args) -> torch.device:
    if args.threads > 0:
        torch.set_num_threads(args.threads)
    if args.device.startswith("cuda") and not torch.cuda.is_available():
        sys.exit("--device cuda: no CUDA device (this torch build: %s)" % torch.__version__)
    os.makedirs(args.run_dir, exist_ok=True)
    torch.manual_seed(args.seed)
    return torch.device(args.device)


def autocast(device: torch.device, enabled: bool):
    """bf16 autocast on CPU (AVX512-BF16 here), bf16 on CUDA; a no-op when disabled."""
    if not enabled:
        return contextlib.nullcontext()
    return torch.autocast(device.type, dtype=torch.bfloat16)


def write_json_atomically(path: str, data) -> None:
    """A reader never sees half a file, and an interrupted write keeps the previous one."""
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        json.dump(data, f, indent=1)
    os.replace(tmp, path)


def load_weights(path: str) -> Dict[str, torch.Tensor]:
    """A state dict from a torch file (.pt) or a safetensors file (e.g. the shipped models/*.safetensors)."""
    if not os.path.exists(path):
        sys.exit(f"{path}: no such weights file")
    if path.endswith(".safetensors"):
        from supervins_models.safetensors_io import load_file
        return {k: torch.from_numpy(v.copy()) for k, v in load_file(path).items()}
    return torch.load(path, map_location="cpu")


def save_checkpoint(path: str, state: Dict) -> None:
    """Atomic: a run killed while saving keeps the previous checkpoint."""
    tmp = path + ".tmp"
    torch.save(state, tmp)
    os.replace(tmp, path)


def load_checkpoint(path: str, fresh: bool) -> Optional[Dict]:
    if fresh or not os.path.exists(path):
        return None
    return torch.load(path, map_location="cpu")


class Progress:
    """One line per report: step, smoothed losses, elapsed time and time left, to stdout and a log."""

    def __init__(self, total_steps: int, start_step: int, log_path: str, every: int = 20):
        self.total = total_steps
        self.start_step = start_step
        self.every = every
        self.t0 = time.time()
        self.avg: Dict[str, float] = {}
        self.log = open(log_path, "a", buffering=1)

    def update(self, step: int, losses: Dict[str, float]) -> None:
        for k, v in losses.items():
            self.avg[k] = v if k not in self.avg else 0.95 * self.avg[k] + 0.05 * v
        done = step + 1
        if done % self.every == 0 or done == self.total:
            elapsed = time.time() - self.t0
            rate = (done - self.start_step) / max(elapsed, 1e-9)
            left = (self.total - done) / max(rate, 1e-9)
            text = " ".join(f"{k} {v:.4f}" for k, v in self.avg.items())
            self.message(f"step {done}/{self.total} {text} | {elapsed / 60:.1f} min, {left / 60:.1f} min left")

    def message(self, text: str) -> None:
        line = time.strftime("%H:%M:%S ") + text
        print(line, flush=True)
        self.log.write(line + "\n")
