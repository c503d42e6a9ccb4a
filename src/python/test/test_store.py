"""voxwall.open and Store.read: numpy -> store -> numpy is exact, and reads equal `voxwall
extract` and `voxwall info --json` of the same store."""

import json
import os

import numpy as np
import pytest

import voxwall
from conftest import cli, volume


@pytest.mark.parametrize("dtype", [np.uint8, np.uint16])
@pytest.mark.parametrize("shape", [(13, 17, 19), (9, 11, 7, 3), (10, 5, 12, 4), (6, 7, 5, 1)])
def test_round_trip_is_exact(tmp, dtype, shape):
    a = volume(shape, dtype)
    s = voxwall.convert(a, tmp / "s.store", levels=2)
    back = s.read(level=0)
    want = a.reshape(a.shape[:3]) if a.ndim == 4 and a.shape[3] == 1 else a
    assert back.dtype == dtype and back.shape == want.shape
    assert np.array_equal(back, want)
    assert s.dims == (shape[2], shape[1], shape[0])
    assert s.shape == want.shape
    assert s.levels == 2 and s.dtype == np.dtype(dtype)
    c = 1 if len(shape) == 3 else shape[3]
    assert len(s.channels) == c
    assert s.interpretation == {1: "grey", 3: "rgb" if dtype == np.uint8 else "multichannel",
                                4: "rgba" if dtype == np.uint8 else "multichannel"}[c]
    for k in range(3):
        assert s.level_shape(k) == s.read(level=k).shape
        assert s.level_shape(k)[:3] == tuple(-(-n // 2 ** k) for n in shape[:3])


def test_channels_pick_and_order(tmp):
    a = volume((8, 9, 10, 4), np.uint16)
    s = voxwall.convert(a, tmp / "s.store", levels=1, interpretation="multichannel",
                        channel_names=[("dapi", "#0000ff"), "gfp", ("rfp", "#ff0000"), "x"])
    assert np.array_equal(s.read(channels=2), a[..., 2])
    assert np.array_equal(s.read(channels=[3, 0]), a[..., [3, 0]])
    assert s.channels[0] == ("dapi", "#0000ff") and s.channels[1] == ("gfp", "#ffffff")


def test_channel_axis_moves_to_last(tmp):
    a = volume((7, 8, 9, 3), np.uint8)
    czyx = np.ascontiguousarray(np.moveaxis(a, -1, 0))
    s = voxwall.convert(czyx, tmp / "s.store", channel_axis=0, levels=1)
    assert np.array_equal(s.read(), a)


@pytest.mark.parametrize("level,box", [(0, None), (1, (3, 2, 1, 17, 11, 12)), (2, (0, 0, 0, 5, 6, 7)),
                                       (3, (8, 4, 2, 9, 16, 13))])
def test_read_equals_extract(tmp, level, box):
    a = volume((14, 18, 21), np.uint16, seed=3)
    s = voxwall.convert(a, tmp / "s.store", levels=3, depth=1)
    args = ["extract", tmp / "s.store", tmp / "out.raw", "--level", level]
    if box:
        args += ["--box", ",".join(map(str, box))]
    cli(*args)
    raw = np.fromfile(tmp / "out.raw", dtype=np.uint16)
    got = s.read(level=level, box=box)
    assert np.array_equal(got.ravel(), raw)
    assert s.last_read["bytes_read"] > 0


def test_multichannel_read_equals_extract(tmp):
    a = volume((9, 10, 11, 3), np.uint8, seed=4)
    s = voxwall.convert(a, tmp / "s.store", levels=2)
    cli("extract", tmp / "s.store", tmp / "out.raw", "--level", 1, "--box", "1,2,3,10,9,8")
    raw = np.fromfile(tmp / "out.raw", dtype=np.uint8)
    assert np.array_equal(s.read(level=1, box=(1, 2, 3, 10, 9, 8)).ravel(), raw)


def test_info_equals_cli_json(tmp):
    s = voxwall.convert(volume((12, 10, 8), np.uint8), tmp / "s.store", spacing=(0.5, 1, 2))
    cli_info = json.loads(cli("info", tmp / "s.store", "--json").stdout)
    assert s.info() == cli_info
    assert s.spacing == (0.5, 1.0, 2.0)


def test_progressive_reads_count_only_the_next_chunks(tmp):
    a = volume((32, 32, 32), np.uint8, seed=5)
    s = voxwall.convert(a, tmp / "s.store", levels=3, depth=1)
    info = s.info()
    steps = list(s.read_progressive())
    assert [k for k, _, _ in steps] == [3, 2, 1, 0]
    total = 0
    for k, arr, stats in steps:
        assert np.array_equal(arr, s.read(level=k))
        total += stats["bytes_read"]
        # after reaching level k every brick's level-k prefix has been read, once
        assert total == info["bytes_per_level"][k]
    assert np.array_equal(steps[-1][1], a)


def test_closed_store_and_not_a_store(tmp):
    s = voxwall.convert(volume((4, 5, 6), np.uint8), tmp / "s.store")
    s.close()
    assert s.closed
    with pytest.raises(ValueError, match=r"s\.store: the store is closed"):
        s.read()
    with pytest.raises(ValueError, match="closed"):
        s.dims
    for path, kind in [(tmp / "missing", OSError), (tmp / "empty", voxwall.FormatError)]:
        if kind is voxwall.FormatError:
            os.mkdir(path)
        with pytest.raises(kind) as e:
            voxwall.open(path)
        assert str(e.value).startswith(str(path) + ": ") and "\n" not in str(e.value)
        assert str(e.value) in cli("info", path, ok=False).stderr
    assert sorted(os.listdir(tmp)) == ["empty", "s.store"] and os.listdir(tmp / "empty") == []
    assert issubclass(voxwall.FormatError, ValueError)


def test_bad_reads(tmp):
    s = voxwall.convert(volume((4, 5, 6), np.uint8), tmp / "s.store", levels=2)
    with pytest.raises(ValueError, match=r"^box \[0,0,0\)-\[7,5,4\): must be non-empty and inside the volume \[0,0,0\)-\[6,5,4\)$"):
        s.read(box=(0, 0, 0, 7, 5, 4))
    with pytest.raises(ValueError, match="non-empty"):
        s.read(box=(1, 1, 1, 1, 2, 2))
    with pytest.raises(ValueError, match="six"):
        s.read(box=(1, 2, 3))
    with pytest.raises(ValueError, match=r"^level 3: the store has levels 0\.\.2$"):
        s.read(level=3)
    with pytest.raises(ValueError, match="channel 1: the store has channels 0..0"):
        s.read(channels=1)


def test_levels_above_the_bricks_read_as_extract(tmp):
    a = volume((48, 80, 80), np.uint8, seed=6)  # level 0 holds more than 2^18 voxels
    s = voxwall.convert(a, tmp / "s.store", levels=0)
    assert s.levels == s.info()["levels"] >= 1 and s.info()["brick_levels"] == 0
    cli("extract", tmp / "s.store", tmp / "out.raw", "--level", 1)
    assert np.array_equal(s.read(level=1).ravel(), np.fromfile(tmp / "out.raw", np.uint8))
    assert s.read(level=1).shape == s.level_shape(1) == (24, 40, 40)


def test_read_hands_over_voxwalls_buffer_without_a_copy(tmp):
    """The array of a read of every channel is voxwall's own buffer (numpy allocates nothing:
    tracemalloc traces numpy's allocations); picking channels makes the one array asked for."""
    import tracemalloc
    a = volume((16, 256, 512, 2), np.uint16)
    s = voxwall.convert(a, tmp / "s.store", levels=1)
    tracemalloc.start()
    try:
        r = s.read()
        _, whole_peak = tracemalloc.get_traced_memory()
        tracemalloc.reset_peak()
        one = s.read(channels=1)
        _, one_peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert np.array_equal(r, a) and np.array_equal(one, a[..., 1])
    assert not r.flags.owndata and r.flags.c_contiguous and r.flags.writeable
    assert whole_peak < a.nbytes // 64, whole_peak
    assert one_peak < one.nbytes + a.nbytes // 64, one_peak
