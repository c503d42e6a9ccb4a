#!/usr/bin/env python3
"""Benchmark of the Python module (docs/BENCHMARKS.md, "Python"):

1. store.read(level=0) of the real MRI head (ch2.nii.gz) vs nibabel.load(...).get_fdata() and
   vs np.asanyarray(img.dataobj) (its uint8 samples without the float conversion) of the NIfTI;
2. voxwall.convert from a numpy array vs `voxwall convert` of the same bytes as a raw file.

Runs alternate (A, B, A, B, ...) and the median of each is reported, with the machine's load.

    PYTHONPATH=build/python python3 bench/python.py [runs] [synthetic X,Y,Z]
"""

import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

import voxwall

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
EXE = os.environ.get("VOXWALL", os.path.join(ROOT, "build", "voxwall"))
HEAD = os.environ.get("VOXWALL_MRI_HEAD", "/usr/share/mricron/templates/ch2.nii.gz")


def timed(fn):
    t = time.perf_counter()
    fn()
    return time.perf_counter() - t


def alternate(runs, cases):
    times = {name: [] for name in cases}
    for _ in range(runs):
        for name, fn in cases.items():
            times[name].append(timed(fn))
    return {name: statistics.median(t) for name, t in times.items()}


def main():
    runs = int(sys.argv[1]) if len(sys.argv) > 1 else 7
    dims = [int(v) for v in (sys.argv[2] if len(sys.argv) > 2 else "256,256,256").split(",")]
    import nibabel as nib
    work = tempfile.mkdtemp(prefix="voxwall-bench-python-")
    try:
        print(f"load {os.getloadavg()[0]:.1f}, {os.cpu_count()} cores, {runs} alternating runs")
        s = voxwall.convert(HEAD, os.path.join(work, "head.store"))
        ref = np.asanyarray(nib.load(HEAD).dataobj)
        assert np.array_equal(s.read().transpose(2, 1, 0), ref), "the same samples"
        med = alternate(runs, {
            "store.read(level=0)": lambda: s.read(level=0),
            "nibabel get_fdata()": lambda: nib.load(HEAD).get_fdata(),
            "nibabel dataobj": lambda: np.asanyarray(nib.load(HEAD).dataobj),
            "store.read(level=2)": lambda: s.read(level=2),
        })
        base = med["store.read(level=0)"]
        print(f"\nMRI head {s.dims} {s.dtype}, store {s.info()['bytes_stored']} bytes")
        print("| read | median ms | vs store.read(level=0) |\n| --- | ---: | ---: |")
        for name, t in med.items():
            print(f"| {name} | {t * 1e3:.1f} | {t / base:.2f}x |")

        z, y, x = dims[2], dims[1], dims[0]
        raw = os.path.join(work, "vol.raw")
        subprocess.run([EXE, "synth", raw, "--dims", ",".join(map(str, dims)), "--force",
                        "--no-progress"], check=True, capture_output=True)
        a = np.fromfile(raw, dtype=np.uint8).reshape(z, y, x)

        def cli():
            subprocess.run([EXE, "convert", raw, os.path.join(work, "cli.store"), "--dims",
                            ",".join(map(str, dims)), "--force", "--no-progress"], check=True,
                           capture_output=True)

        def py():
            voxwall.convert(a, os.path.join(work, "py.store"), force=True)
        def start():  # the command's start-up alone (it loads Open MPI, GL, ...)
            subprocess.run([EXE, "info", os.path.join(work, "head.store")], check=True,
                           capture_output=True)
        med = alternate(runs, {"voxwall convert (CLI, raw file)": cli,
                               "voxwall.convert(numpy)": py,
                               "voxwall info (CLI start-up only)": start})
        base = med["voxwall convert (CLI, raw file)"]
        print(f"\nconvert {x}x{y}x{z} uint8 synthetic ({a.nbytes / 1e6:.0f} MB)")
        print("| convert | median s | vs CLI |\n| --- | ---: | ---: |")
        for name, t in med.items():
            print(f"| {name} | {t:.3f} | {t / base:.2f}x |")
        print(f"\nload at the end {os.getloadavg()[0]:.1f}")
    finally:
        shutil.rmtree(work)


if __name__ == "__main__":
    main()
