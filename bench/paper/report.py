#!/usr/bin/python3
"""Reads bench/paper/results/*.tsv, writes gnuplot data files to DATADIR and prints the Markdown
tables for docs/PAPER.md.   report.py RESULTS DATADIR > tables.md

Later rows replace earlier rows with the same key (a re-run overrides)."""
import os, sys, statistics

RES, DAT = sys.argv[1], sys.argv[2]
os.makedirs(DAT, exist_ok=True)

# The paper's Table 1 (Core2Duo laptop, 2 GB RAM): VolCon + Compress seconds; MB as printed.
PAPER_T1 = {"skull": (28.25, 2.5, 2.7), "mandible": (1496, 137.2, 242.5), "toga": (3012, 309.9, 585.8)}
LABEL = {"skull": "skull-sized", "mandible": "mandible-sized", "toga": "Toga-sized", "mri": "MRI head (ch2)"}


def rows(name):
    p = os.path.join(RES, name)
    if not os.path.exists(p):
        return [], []
    hdr, out = [], []
    for line in open(p):
        line = line.rstrip("\n")
        if line.startswith("#"):
            hdr.append(line[1:].strip())
        elif line:
            out.append(line.split("\t"))
    return hdr, out


def dedup(rs, nkey):
    d = {}
    for r in rs:
        d[tuple(r[:nkey])] = r
    return list(d.values())


def f(x, nd=2):
    return f"{float(x):.{nd}f}"


# ---------------------------------------------------------------- Table 1
hdr, t1 = rows("table1.tsv")
t1 = dedup(t1, 5)
print("### Table 1\n")
for h in hdr[-1:]:
    print(f"Machine: {h.split(' ', 1)[1]}\n")
print("| data set | dims | 8-bit MB | paper MB | paper VolCon + Compress s | step | wall s | CPU s | paper / ours (wall) | vs zstd -1 -T0 (wall) | vs zstd (CPU) | peak RSS MB | output % of voxel bytes |")
print("|---|---|---:|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|")
by = {}
for r in t1:
    by.setdefault(r[0], {})[r[4]] = r
plotrows = []
for name in ["skull", "mandible", "toga", "mri"]:
    if name not in by:
        continue
    steps = by[name]
    z = steps.get("zstd-1-T0")
    for step in ["cp", "zstd-1-T0", "convert-d2-l2", "convert-d2-l2-slices", "convert-default"]:
        if step not in steps:
            continue
        n, dims, vox, inb, _, wall, cpu, rss, outb = steps[step]
        pm, pv, pc = PAPER_T1.get(name, ("–", None, None))
        paper = pv + pc if pv else None
        ratio = f"{paper / max(float(wall), 0.01):.0f}×" if paper and step.startswith("convert-d2") else ""
        zw = f"{float(z[5]) / max(float(wall), 0.01):.2f}" if z else ""
        zc = f"{float(z[6]) / max(float(cpu), 0.01):.2f}" if z else ""
        print(f"| {LABEL[name]} | {dims.replace(',', '×')} | {int(vox) / 1e6:.1f} | {pm} | "
              f"{f(paper, 1) if paper else '–'} | {step} | {wall} | {float(cpu):.2f} | {ratio} | {zw} | {zc} | {int(rss) // 1024} | {100 * int(outb) / int(vox):.1f} |")
    if "convert-d2-l2" in steps and name in PAPER_T1:
        pv, pc = PAPER_T1[name][1:]
        plotrows.append((name, pv + pc, float(steps["convert-d2-l2"][5]), float(steps["convert-d2-l2"][6]),
                         float(steps["zstd-1-T0"][5]), float(steps["cp"][5])))
with open(os.path.join(DAT, "table1.dat"), "w") as g:
    g.write("# name paper_s convert_wall convert_cpu zstd_wall cp_wall\n")
    for p in plotrows:
        g.write(f'"{LABEL[p[0]]}" ' + " ".join(f"{max(v, 0.005):g}" for v in p[1:]) + "\n")
print()

# ---------------------------------------------------------------- Fig. 7
hdr, f7 = rows("fig7.tsv")
# Repeated runs (same name, depth, cache): numeric columns averaged, the spread kept.
groups = {}
for r in f7:
    groups.setdefault(tuple(r[:3]), []).append(r)
f7 = []
for key, rs in groups.items():
    avg = list(key) + [r for r in rs[-1][3:8]]
    for i in range(8, 16):
        avg.append(str(sum(float(r[i]) for r in rs) / len(rs)))
    tots = [sum(float(r[i]) for i in range(8, 12)) for r in rs]
    avg += [str(len(rs)), str(min(tots)), str(max(tots))]
    f7.append(avg)
print("### Fig. 7\n")
for h in hdr:
    print(f"- {h}")
print()
print("| data set | depth | cache | bricks stored | tiles with data | average level | % of original voxels | MB read (plan) | clip ms | load ms | upload ms | render ms | clip+load+upload+render ms (sd over tiles) [range over runs] | clip+load ms | total / 50 tiles ms | run wall s | run CPU s | peak RSS MB |")
print("|---|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
order = {"skull": 0, "mandible": 1, "toga": 2, "mri": 3}
f7.sort(key=lambda r: (order[r[0]], r[2] != "warm", int(r[1])))
series = {}
for r in f7:
    name, depth, cache, bricks, twd, lvl, pct, byt, clip, load, up, ren, sd, wall, cpu, rss, nrun, tmin, tmax = r
    tot = float(clip) + float(load) + float(up) + float(ren)
    rng = f" [{float(tmin):.0f}–{float(tmax):.0f}, {nrun} runs]" if int(nrun) > 1 else ""
    print(f"| {LABEL[name]} | {depth} | {cache} | {bricks} | {twd} | {f(lvl, 2)} | {f(pct, 1)} | {int(byt) / 1e6:.1f} | {f(clip, 3)} | {f(load, 1)} | {f(up, 1)} | {f(ren, 1)} | {tot:.1f} ({f(sd, 1)}){rng} | {float(clip) + float(load):.1f} | {tot * int(twd) / 50:.1f} | {float(wall):.1f} | {float(cpu):.1f} | {int(float(rss)) // 1024} |")
    series.setdefault((name, cache), []).append((int(depth), tot, float(clip) + float(load), float(lvl), float(pct), float(load), float(ren), float(sd), float(tmin), float(tmax)))
for (name, cache), pts in series.items():
    with open(os.path.join(DAT, f"fig7-{name}-{cache}.dat"), "w") as g:
        g.write("# depth total_ms clip_load_ms avg_level pct_voxels load_ms render_ms sd_total min_total max_total\n")
        for p in sorted(pts):
            g.write(" ".join(f"{v:g}" for v in p) + "\n")
print()

# ---------------------------------------------------------------- Fig. 8
DIMS = {"skull": (256, 256, 113), "mandible": (1024, 1024, 374), "toga": (1024, 1024, 753)}
BOX = {"mandible": ((256, 256, 94), (768, 768, 281))}


def outvox(name, region, k):
    """Voxels of the region at level k (level-k voxel i covers level-0 [i 2^k, (i+1) 2^k))."""
    lo, hi = ((0, 0, 0), DIMS[name]) if region == "whole" else BOX[name]
    s, n = 1 << k, 1
    for a, b in zip(lo, hi):
        n *= -(-b // s) - a // s
    return n


hdr, f8 = rows("fig8.tsv")
f8 = dedup(f8, 6)
print("### Fig. 8\n")
for h in hdr:
    print(f"- {h}")
print()
print("(a) mandible-sized, octree depth 3: load at each level vs the raw slice files (full resolution only)\n")
print("| region | cache | source | level | wall s | CPU s | vs raw slices (wall) | bricks / files read | MB read | voxels out (M) | peak RSS MB |")
print("|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|")
a = [r for r in f8 if r[0] == "a"]
base = {(r[4], r[5]): float(r[6]) for r in a if r[3] == "raw-slices"}
for region in ["whole", "box"]:
    for cache in ["warm", "cold"]:
        pts = []
        for r in a:
            part, name, depth, level, reg, c, wall, cpu, rss, bricks, byt, vox = r
            if reg != region or c != cache:
                continue
            src = "raw slice files" if level == "raw-slices" else "store"
            vox = outvox(name, reg, 0 if level == "raw-slices" else int(level))
            b = base.get((reg, c))
            ratio = f"{b / float(wall):.2f}×" if b else ""
            print(f"| {reg} | {c} | {src} | {'0' if level == 'raw-slices' else level} | {wall} | {float(cpu):.2f} | {ratio} | {bricks} | "
                  f"{int(byt) / 1e6:.1f} | {int(vox) / 1e6:.2f} | {int(rss) // 1024} |")
            if level != "raw-slices":
                pts.append((int(level), float(wall), float(cpu)))
        with open(os.path.join(DAT, f"fig8a-{region}-{cache}.dat"), "w") as g:
            g.write(f"# level wall cpu  (raw slices: {base.get((region, cache))})\n")
            for p in sorted(pts):
                g.write(" ".join(f"{v:g}" for v in p) + "\n")
        with open(os.path.join(DAT, f"fig8a-{region}-{cache}-raw.dat"), "w") as g:
            g.write(f"-0.3 {base.get((region, cache), 'NaN')}\n3.3 {base.get((region, cache), 'NaN')}\n")
print()
print("(b) load time against octree depth (skull-sized: whole volume; mandible-sized: the box)\n")
print("| data set | region | cache | depth | level 0 s | level 1 s | level 2 s | level 3 s | CPU s, levels 0/1/2/3 | bricks read | MB read (level 0) |")
print("|---|---|---|---:|---:|---:|---:|---:|---|---:|---:|")
b = [r for r in f8 if r[0] == "b"]
tab = {}
for r in b:
    tab.setdefault((r[1], r[4], r[5], int(r[2])), {})[int(r[3])] = r
for key in sorted(tab, key=lambda k: (order[k[0]], k[2] != "warm", k[3])):
    name, reg, cache, depth = key
    L = tab[key]
    cells = " | ".join(L[l][6] if l in L else "–" for l in range(4))
    cpus = " / ".join(f"{float(L[l][7]):.2f}" if l in L else "–" for l in range(4))
    print(f"| {LABEL[name]} | {reg} | {cache} | {depth} | {cells} | {cpus} | {L[0][9] if 0 in L else ''} | {int(L[0][10]) / 1e6:.2f} |")
for name in ["skull", "mandible"]:
    for cache in ["warm", "cold"]:
        with open(os.path.join(DAT, f"fig8b-{name}-{cache}.dat"), "w") as g:
            g.write("# depth level0 level1 level2 level3 (wall s)\n")
            for key in sorted(k for k in tab if k[0] == name and k[2] == cache):
                L = tab[key]
                g.write(f"{key[3]} " + " ".join(L[l][6] if l in L else "NaN" for l in range(4)) + "\n")
print()

# ---------------------------------------------------------------- scale
hdr, sc = rows("scale.tsv")
if sc:
    print("### Scale checks\n")
    for h in hdr[-1:]:
        print(f"Machine: {h.split(' ', 1)[1]}\n")
    print("| step | dims | wall s | CPU s | peak RSS MB | bytes | note |")
    print("|---|---|---:|---:|---:|---:|---|")
    for r in sc:
        rss = f"{int(r[4]) // 1024}" if r[4].isdigit() else "–"
        print(f"| {r[0]} | {r[1].replace(',', '×')} | {r[2] or '–'} | {r[3] or '–'} | {rss} | {int(r[5]) / 1e6:.1f} MB | {r[6]} |")
