#!/usr/bin/env python3
"""Opening a store of millions of bricks (docs/BENCHMARKS.md, "Tera-scale: shards"):

a files-layout store whose manifest lists 1,000,000 bricks (JSON, one record each) vs a sharded
store of 10,000,000 bricks (4096 shards, bricks/index.vxi and one shard's index read at open).
Each is opened with voxwall.open in a fresh process (import excluded), alternating, 3 times;
prints the median open seconds and the process's peak resident memory. Both stores are
4096x4096x2048 uint8, depth 8 (bricks of 16x16x8), 2 levels; every brick the same real brick
file (a constant 7, made by `voxwall convert`); only the files the open reads are written (the
first brick's file, or the table and shard 0).

    PYTHONPATH=build/python /usr/bin/python3 bench/tera_open.py [WORK]
"""

import json
import os
import shutil
import statistics
import struct
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
EXE = os.environ.get("VOXWALL", os.path.join(ROOT, "build", "voxwall"))
DIMS, DEPTH, LEVELS, BRICK = [4096, 4096, 2048], 8, 2, [16, 16, 8]


def octant(x, y, z, depth):
    return "".join(str(((x >> (depth - 1 - k)) & 1) | (((y >> (depth - 1 - k)) & 1) << 1) |
                       (((z >> (depth - 1 - k)) & 1) << 2)) for k in range(depth))


def one_brick(work):
    """A real 16x16x8 brick file of 2 levels and its prefix sizes (from a converted store)."""
    raw = os.path.join(work, "b.raw")
    with open(raw, "wb") as f:
        f.write(bytes([7]) * (16 * 16 * 8))
    store = os.path.join(work, "b.store")
    subprocess.run([EXE, "convert", raw, store, "--dims", "16,16,8", "--type", "uint8",
                    "--depth", "0", "--levels", str(LEVELS), "--no-progress", "--layout",
                    "files"], check=True, stdout=subprocess.DEVNULL)
    m = json.load(open(os.path.join(store, "manifest.json")))
    rec = m["bricks"][0]
    data = open(os.path.join(store, "bricks", rec["path"] + ".vxb"), "rb").read()
    return m, data, rec["prefix_bytes"]


def base_manifest(m):
    out = dict(m)
    out.update(dims=DIMS, depth=DEPTH, levels=LEVELS, brick_size=BRICK)
    out.pop("bricks", None)
    out.pop("upper_levels", None)
    return out


def files_store(work, m, data, prefix, n):
    d = os.path.join(work, "files.store")
    os.makedirs(os.path.join(d, "bricks"))
    g = 1 << DEPTH
    recs = []
    for i in range(n):
        x, y, z = i % g, (i // g) % g, i // (g * g)
        recs.append({"path": octant(x, y, z, DEPTH), "min": 7, "max": 7, "prefix_bytes": prefix})
    recs.sort(key=lambda r: r["path"])
    man = base_manifest(m)
    man["bricks"] = recs
    with open(os.path.join(d, "bricks", recs[0]["path"] + ".vxb"), "wb") as f:
        f.write(data)
    with open(os.path.join(d, "manifest.json"), "w") as f:
        json.dump(man, f)
    return d


def sharded_store(work, m, data, prefix, n):
    d = os.path.join(work, "shards.store")
    os.makedirs(os.path.join(d, "bricks"))
    shards, side, grid = 4096, 16, 16
    record = 24 + 8 * (LEVELS + 1)
    counts = [n // shards + (1 if s < n % shards else 0) for s in range(shards)]
    table = b"VXSI" + struct.pack("<IIIQQ", 1, 4, 32, shards, 0)
    for s, c in enumerate(counts):
        size = c * len(data) + c * record + 32
        table += struct.pack("<QIIIIQ", s, c, 7, 7, 0, size)
    with open(os.path.join(d, "bricks", "index.vxi"), "wb") as f:
        f.write(table)
    body, index = bytearray(), bytearray()
    for i in range(counts[0]):
        index += struct.pack("<IIIIQ", i, 7, 7, 0, len(body)) + struct.pack(
            "<" + "Q" * (LEVELS + 1), *prefix)
        body += data
    footer = b"VXSH" + struct.pack("<IIIQQ", 1, counts[0], record, len(body), 0)
    with open(os.path.join(d, "bricks", "s-0-0-0.vxs"), "wb") as f:
        f.write(body + index + footer)
    man = base_manifest(m)
    man["format_version"] = 4
    man["layout"] = {"kind": "shards", "shard_depth": 4, "shards": shards, "bricks": n,
                     "min": 7, "max": 7, "level_bytes": [n * p for p in prefix]}
    with open(os.path.join(d, "manifest.json"), "w") as f:
        json.dump(man, f)
    return d


OPEN = """
import resource, sys, time, voxwall
t = time.perf_counter()
s = voxwall.open(sys.argv[1])
dt = time.perf_counter() - t
print(dt, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)
"""


def open_once(store):
    out = subprocess.run([sys.executable, "-c", OPEN, store], check=True, capture_output=True,
                         text=True).stdout.split()
    return float(out[0]), int(out[1])


def main():
    work = sys.argv[1] if len(sys.argv) > 1 else tempfile.mkdtemp(prefix="voxwall-tera-open-")
    os.makedirs(work, exist_ok=True)
    try:
        m, data, prefix = one_brick(work)
        files = files_store(work, m, data, prefix, 1_000_000)
        shards = sharded_store(work, m, data, prefix, 10_000_000)
        print(f"files layout: manifest {os.path.getsize(os.path.join(files, 'manifest.json'))} "
              f"bytes for 1,000,000 bricks; shards: manifest "
              f"{os.path.getsize(os.path.join(shards, 'manifest.json'))} bytes, table "
              f"{os.path.getsize(os.path.join(shards, 'bricks', 'index.vxi'))} bytes, shard 0 "
              f"{os.path.getsize(os.path.join(shards, 'bricks', 's-0-0-0.vxs'))} bytes, "
              f"for 10,000,000 bricks")
        base = open_once(os.path.join(work, "b.store"))  # the interpreter and module alone
        t = {"files": [], "shards": []}
        rss = {"files": 0, "shards": 0}
        for _ in range(3):
            for name, store in (("files", files), ("shards", shards)):
                dt, kb = open_once(store)
                t[name].append(dt)
                rss[name] = max(rss[name], kb)
        for name, n in (("files", "1,000,000"), ("shards", "10,000,000")):
            print(f"open {name} ({n} bricks): median {statistics.median(t[name]):.3f} s "
                  f"(runs {', '.join(f'{x:.3f}' for x in t[name])}), peak resident "
                  f"{rss[name] / 1024:.0f} MB (interpreter and module alone: "
                  f"{base[1] / 1024:.0f} MB)")
        print("load:", open("/proc/loadavg").read().strip())
    finally:
        if len(sys.argv) <= 1:
            shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
