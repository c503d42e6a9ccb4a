"""Fixtures of the voxwall Python tests: the voxwall command (to compare with) and small
deterministic volumes."""

import json
import os
import subprocess

import numpy as np
import pytest

EXE = os.environ.get("VOXWALL_EXE", "voxwall")
MRI_HEAD = os.environ.get("VOXWALL_MRI_HEAD", "/usr/share/mricron/templates/ch2.nii.gz")


def cli(*args, ok=True):
    """Runs the voxwall command; its CompletedProcess (asserting exit 0 unless ok=False)."""
    r = subprocess.run([EXE, *map(str, args)], capture_output=True, text=True)
    if ok:
        assert r.returncode == 0, r.stderr
    return r


def volume(shape, dtype, seed=1):
    """A deterministic volume with structure (a ball and a gradient) and noise: bricks differ,
    some are empty (0), and every level has detail."""
    rng = np.random.default_rng(seed)
    z, y, x = np.indices(shape[:3], dtype=float)
    c = [(n - 1) / 2 for n in shape[:3]]
    r = np.sqrt((z - c[0]) ** 2 + (y - c[1]) ** 2 + (x - c[2]) ** 2)
    top = np.iinfo(dtype).max
    base = np.where(r < min(shape[:3]) / 2.5, 0.6 * top * (1 - r / max(shape[:3])), 0)
    if len(shape) == 4:
        base = np.stack([base * (k + 1) / shape[3] for k in range(shape[3])], axis=-1)
    noise = rng.integers(0, max(2, top // 16), size=shape)
    return np.clip(base + noise * (base > 0), 0, top).astype(dtype)


def store_files(path):
    """{relative path: bytes} of a store's files, manifest.json without its "source"."""
    out = {}
    for root, _, files in os.walk(path):
        for f in files:
            full = os.path.join(root, f)
            rel = os.path.relpath(full, path)
            with open(full, "rb") as fh:
                data = fh.read()
            if rel == "manifest.json":
                m = json.loads(data)
                m.pop("source")
                data = json.dumps(m, sort_keys=True).encode()
            out[rel] = data
    return out


@pytest.fixture
def tmp(tmp_path):
    return tmp_path
