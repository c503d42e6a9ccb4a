"""voxwall.render and voxwall.plan: the pixels and the plan `voxwall render` and `voxwall plan`
give for the same arguments; two renders in two threads run at the same time (the GIL is
released)."""

import json
import os
import threading
import time

import numpy as np
import pytest

import voxwall
from conftest import cli, volume

WALLS = os.path.join(os.path.dirname(__file__), "..", "..", "..", "walls")


@pytest.fixture(scope="module")
def head(tmp_path_factory):
    d = tmp_path_factory.mktemp("render")
    a = volume((40, 48, 56), np.uint8, seed=11)
    voxwall.convert(a, d / "s.store", levels=2)
    return d


def test_render_equals_the_cli_tile_png(head):
    s = voxwall.open(head / "s.store")
    cli("render", head / "s.store", "--scale", "0.2", "--renderer", "cpu", "--tf", "mri",
        "--rotate", "10,30,0", "--out", head / "cli")
    want = voxwall.read_png(head / "cli" / "tile_0_0.png")
    got = voxwall.render(s, scale=0.2, tf="mri", rotate=(10, 30, 0))
    assert got.shape == (216, 384, 4) and got.dtype == np.uint8
    assert np.array_equal(got, want)
    assert got[..., :3].max() > 0  # it shows something


def test_render_mip_and_a_table_tf_equal_the_cli(head):
    cli("render", head / "s.store", "--scale", "0.1", "--renderer", "cpu", "--mode", "mip",
        "--tf", "mri", "--out", head / "mip")
    got = voxwall.render(head / "s.store", scale=0.1, mode="mip")
    assert np.array_equal(got, voxwall.read_png(head / "mip" / "tile_0_0.png"))
    # an N x 4 table over stored values 0..N-1 is the ImageVis3D .1dt file of the same rows
    u = np.linspace(0, 1, 256)
    table = np.stack([u, u ** 2, 1 - u, np.clip(2 * u - 0.4, 0, 1) * 0.3], axis=1)
    with open(head / "tf.1dt", "w") as f:
        f.write("256\n" + "".join(" ".join(f"{v:.6f}" for v in row) + "\n" for row in table))
    table = np.loadtxt(head / "tf.1dt", skiprows=1)  # the same rounding
    cli("render", head / "s.store", "--scale", "0.1", "--renderer", "cpu", "--tf",
        head / "tf.1dt", "--out", head / "table")
    got = voxwall.render(head / "s.store", scale=0.1, tf=table, window=(0, 255))
    assert np.array_equal(got, voxwall.read_png(head / "table" / "tile_0_0.png"))


def test_mosaic_and_tiles_of_a_two_tile_wall(head):
    wall = os.path.join(WALLS, "example-irregular.json")
    cli("render", head / "s.store", "--wall", wall, "--scale", "0.1", "--renderer", "cpu",
        "--tf", "mri", "--out", head / "two")
    got = voxwall.render(head / "s.store", wall=wall, scale=0.1)
    assert np.array_equal(got, voxwall.read_png(head / "two" / "wall.png"))
    tiles = voxwall.render(head / "s.store", wall=wall, scale=0.1, per_tile=True)
    assert sorted(tiles) == [(0, 0), (1, 0)]
    for (c, r), img in tiles.items():
        assert np.array_equal(img, voxwall.read_png(head / "two" / f"tile_{c}_{r}.png"))


def test_plan_equals_the_cli(head):
    p = voxwall.plan(voxwall.open(head / "s.store"), rotate=(0, 45, 0), budget=4096)
    want = json.loads(cli("plan", head / "s.store", "--rotate", "0,45,0", "--budget", 4096,
                          "--json").stdout)
    assert p == want
    assert p["tiles"][0]["level"] >= 1


def test_bad_render_arguments(head):
    s = voxwall.open(head / "s.store")
    with pytest.raises(ValueError, match="^method: 'x' is not slice or raycast$"):
        voxwall.render(s, method="x")
    with pytest.raises(ValueError, match="tf: a table must be N x 4"):
        voxwall.render(s, tf=np.zeros((5, 3)))
    with pytest.raises(ValueError, match="picks channels of a multichannel store"):
        voxwall.render(s, channels=[0])
    with pytest.raises(ValueError, match="size: the example-irregular wall has 2 tiles"):
        voxwall.render(s, wall=os.path.join(WALLS, "example-irregular.json"), size=(10, 10))


def test_two_renders_in_two_threads_overlap(head):
    """Two renders started together in two threads run at the same time, and neither holds the
    GIL while it draws: the main thread keeps running Python inside the middle 80 % of each
    call's interval. A call holding the GIL would leave no tick there (the other render thread
    and the main thread would wait), whatever the machine's load: ticks are counted, not timed.

    The two calls' wall time against one call is not asserted: the CPU ray caster draws each
    frame on every core (one shared worker pool), so two renders in two threads take about twice
    one render with the GIL released or not, and a wall-clock ratio under other builds' load is
    not stable (bench/python.py measures it)."""
    s = voxwall.open(head / "s.store")
    kw = dict(size=(480, 300), tf="mri", rotate=(20, 40, 0), samples=4)
    voxwall.render(s, **kw)  # warm
    spans = {}
    barrier = threading.Barrier(3)

    def run(k):
        barrier.wait()
        a = time.perf_counter()
        voxwall.render(s, **kw)
        spans[k] = (a, time.perf_counter())
    threads = [threading.Thread(target=run, args=(k,)) for k in range(2)]
    for t in threads:
        t.start()
    barrier.wait()
    ticks = []
    while any(t.is_alive() for t in threads):
        ticks.append(time.perf_counter())
        time.sleep(0.002)
    for t in threads:
        t.join()
    (a0, b0), (a1, b1) = spans[0], spans[1]
    for a, b in spans.values():
        lo, hi = a + 0.1 * (b - a), b - 0.1 * (b - a)
        inside = sum(lo < t < hi for t in ticks)
        assert inside >= 2, (inside, spans, len(ticks))
    overlap = min(b0, b1) - max(a0, a1)
    assert overlap > 0.5 * min(b0 - a0, b1 - a1), spans


def test_a_view_file_with_the_flags_over_it_equals_the_cli(head):
    with open(head / "v.json", "w") as f:
        f.write('{ // a hand-written view file\n "zoom": 1.4, "rotate": [5, 5, 5] }\n')
    cli("render", head / "s.store", "--scale", "0.1", "--renderer", "cpu", "--tf", "mri",
        "--view", head / "v.json", "--rotate", "0,60,0", "--out", head / "view")
    got = voxwall.render(head / "s.store", scale=0.1, view=head / "v.json", rotate=(0, 60, 0))
    assert np.array_equal(got, voxwall.read_png(head / "view" / "tile_0_0.png"))
    assert voxwall.plan(head / "s.store", view=head / "v.json")["view"]["zoom"] == 1.4


def test_channels_blend_and_windows_of_a_multichannel_store_equal_the_cli(tmp_path):
    a = volume((24, 28, 32, 3), np.uint16, seed=12)
    s = voxwall.convert(a, tmp_path / "m.store", levels=1, interpretation="multichannel",
                        channel_names=[("dapi", "#0000ff"), ("gfp", "#00ff00"), ("rfp", "#ff0000")])
    cli("render", tmp_path / "m.store", "--scale", "0.1", "--renderer", "cpu", "--channels", "0",
        "2", "--blend", "max", "--channel-window", "2:100,30000", "--rotate", "0,30,0", "--out",
        tmp_path / "cli")
    got = voxwall.render(s, scale=0.1, channels=[0, 2], blend="max",
                         channel_windows={2: (100, 30000)}, rotate=(0, 30, 0))
    assert np.array_equal(got, voxwall.read_png(tmp_path / "cli" / "tile_0_0.png"))
    every = voxwall.render(s, scale=0.1, rotate=(0, 30, 0))
    assert got[..., :3].max() > 0 and not np.array_equal(got, every)  # the picked channels show
