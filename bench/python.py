#!/usr/bin/env python3
"""Benchmark of the Python module (docs/BENCHMARKS.md, "Python"):

1. store.read(level=0) of the real MRI head (ch2.nii.gz) vs nibabel.load(...).get_fdata() and
   vs np.asanyarray(img.dataobj) (its uint8 samples without the float conversion) of the NIfTI;
2. voxwall.convert from a numpy array vs `voxwall convert` of the same bytes as a raw file, and
   two voxwall.render calls in two threads vs one call and vs two one after the other;
3. (`big`) a 17 GB volume (4096x4096x1024 uint8, the MRI head tiled through it) converted by
   voxwall.convert from an array-like read in regions, then store.read(level=2), levels 3 and 4
   and a 512^3 box at level 0 vs `voxwall extract` of the same (into /dev/shm) and `cat` of the store's
   files to /dev/null (the I/O floor), from the page cache and with the store's files evicted
   from it (posix_fadvise DONTNEED) before each run. The store is deleted at the end unless
   VOXWALL_KEEP=1; an existing WORK/big.store is reused (not converted again).

Runs alternate (A, B, A, B, ...) and the median of each is reported, with the machine's load.

    PYTHONPATH=build/python python3 bench/python.py [runs] [synthetic X,Y,Z]
    PYTHONPATH=build/python python3 bench/python.py big [WORK] [runs] [convert threads]
"""

import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import threading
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


class TiledHead:
    """An array-like (shape, dtype, slicing in z, y and x, as a zarr or dask array) of
    shape z, y, x: the MRI head (181x217x181, padded with zeros to a period of 192x224x192)
    repeated through the volume; each region is made when the converter asks for it."""

    def __init__(self, head_zyx, shape, period=(192, 224, 192)):
        self.shape, self.dtype = shape, np.dtype(np.uint8)
        self.tile = np.zeros(period, np.uint8)
        self.tile[:head_zyx.shape[0], :head_zyx.shape[1], :head_zyx.shape[2]] = head_zyx

    def __getitem__(self, key):
        key = key if isinstance(key, tuple) else (key,)
        key = key + (slice(None),) * (3 - len(key))
        out = self.tile
        for axis, (k, n) in enumerate(zip(key, self.shape)):
            idx = np.arange(*k.indices(n)) % self.tile.shape[axis]
            out = out.take(idx, axis=axis)
        return out


def store_files(path):
    return sorted(os.path.join(r, f) for r, _, fs in os.walk(path) for f in fs)


def evict(files):
    """Drops the files' pages from the page cache (clean pages only: the store is synced)."""
    for f in files:
        fd = os.open(f, os.O_RDONLY)
        os.posix_fadvise(fd, 0, 0, os.POSIX_FADV_DONTNEED)
        os.close(fd)


def big(work, runs, threads, shape=(1024, 4096, 4096)):
    import nibabel as nib
    os.makedirs(work, exist_ok=True)
    path = os.path.join(work, "big.store")
    shm = tempfile.mkdtemp(prefix="voxwall-bench-big-", dir="/dev/shm")
    print(f"machine: {os.cpu_count()} cores, load {os.getloadavg()}")
    try:
        if not os.path.exists(path):
            head = np.asanyarray(nib.load(HEAD).dataobj).transpose(2, 1, 0)
            src = TiledHead(np.ascontiguousarray(head), shape)
            r0, t0 = resource.getrusage(resource.RUSAGE_SELF), time.perf_counter()
            voxwall.convert(src, path, threads=threads)
            wall = time.perf_counter() - t0
            r1 = resource.getrusage(resource.RUSAGE_SELF)
            print(f"convert {shape[::-1]} uint8 ({np.prod(shape) / 1e9:.1f} GB) from an array-like, "
                  f"threads={threads}: "
                  f"{wall:.1f} s wall, {r1.ru_utime - r0.ru_utime:.1f} s user, "
                  f"{r1.ru_stime - r0.ru_stime:.1f} s sys, peak RSS {r1.ru_maxrss / 1024:.0f} MiB, "
                  f"load {os.getloadavg()}")
        os.sync()
        s = voxwall.open(path)
        info = s.info()
        files = store_files(path)
        size = sum(os.path.getsize(f) for f in files)
        print(f"store {s.dims} {s.dtype}, levels 0..{s.levels}, {len(files)} files, {size} bytes; "
              f"bytes_per_level {info['bytes_per_level']}")
        side = [min(512, n // 2) for n in s.dims]  # a 512^3 box at the centre
        box = tuple((n - k) // 2 for n, k in zip(s.dims, side)) + tuple(
            (n + k) // 2 for n, k in zip(s.dims, side))
        out = os.path.join(shm, "out.raw")

        def extract(level, b=None):
            args = [EXE, "extract", path, out, "--level", str(level), "--force"]
            if b:
                args += ["--box", ",".join(map(str, b))]
            return lambda: subprocess.run(args, check=True, capture_output=True)

        def cat():
            subprocess.run(["cat", *files], check=True, stdout=subprocess.DEVNULL)

        def pyread(level, b=None):
            return lambda: s.read(level=level, box=b)
        # the same samples as extract, and the bytes each read takes
        for level, b in [(2, None), (3, None), (4, None), (0, box)]:
            extract(level, b)()
            got = s.read(level=level, box=b)
            assert np.array_equal(got.ravel(), np.fromfile(out, np.uint8)), (level, b)
            print(f"read(level={level}, box={b}): {got.shape}, {got.nbytes} bytes out, "
                  f"{s.last_read['bytes_read']} bytes read, {s.last_read['bricks_read']} bricks")
            del got
        cases = {
            "store.read(level=2)": pyread(2), "voxwall extract --level 2": extract(2),
            "store.read(level=3)": pyread(3), "voxwall extract --level 3": extract(3),
            "store.read(level=4)": pyread(4), "voxwall extract --level 4": extract(4),
            "store.read(level=0, box 512^3)": pyread(0, box),
            "voxwall extract --level 0 --box (512^3)": extract(0, box),
            "cat store files > /dev/null": cat,
            "voxwall info (CLI start-up only)": lambda: subprocess.run(
                [EXE, "info", path], check=True, capture_output=True),
        }
        for cold in (False, True):
            if cold:
                runs = max(1, runs // 2)
            times = {name: [] for name in cases}
            for _ in range(runs):
                for name, fn in cases.items():
                    if cold:
                        evict(files)
                    times[name].append(timed(fn))
            med = {name: statistics.median(t) for name, t in times.items()}
            base = med["store.read(level=2)"]
            print(f"\n{'cold (files evicted before each run)' if cold else 'page cache'}, "
                  f"{runs} alternating runs, load {os.getloadavg()}")
            print("| read | median s | vs store.read(level=2) |\n| --- | ---: | ---: |")
            for name, t in med.items():
                print(f"| {name} | {t:.3f} | {t / base:.2f}x |")
    finally:
        shutil.rmtree(shm)
        if os.environ.get("VOXWALL_KEEP") != "1":
            shutil.rmtree(path, ignore_errors=True)


def main():
    if len(sys.argv) > 1 and sys.argv[1] == "big":
        work = sys.argv[2] if len(sys.argv) > 2 else "/tmp/voxwall-bench-big"
        runs = int(sys.argv[3]) if len(sys.argv) > 3 else 4
        threads = int(sys.argv[4]) if len(sys.argv) > 4 else 0
        return big(work, runs, threads)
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

        # Two renders of the head in two Python threads against one, and against the two one
        # after the other: the CPU ray caster draws each on every core already.
        kw = dict(size=(960, 600), tf="mri", rotate=(20, 40, 0))
        voxwall.render(s, **kw)

        def two_threads():
            ts = [threading.Thread(target=voxwall.render, args=(s,), kwargs=kw) for _ in range(2)]
            for t in ts:
                t.start()
            for t in ts:
                t.join()
        med = alternate(runs, {"one render": lambda: voxwall.render(s, **kw),
                               "two renders, one after the other": lambda: [
                                   voxwall.render(s, **kw) for _ in range(2)],
                               "two renders in two threads": two_threads})
        base = med["one render"]
        print(f"\nrender of the head, 960x600, CPU ray caster ({os.cpu_count()} cores)")
        print("| render | median s | vs one render |\n| --- | ---: | ---: |")
        for name, t in med.items():
            print(f"| {name} | {t:.3f} | {t / base:.2f}x |")
        print(f"\nload at the end {os.getloadavg()[0]:.1f}")
    finally:
        shutil.rmtree(work)


if __name__ == "__main__":
    main()
