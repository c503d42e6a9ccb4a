"""voxwall.convert: from an array, an array-like, a generator of slabs and a path, the same
store bytes as `voxwall convert`; bad input raises with one line and writes nothing; Ctrl-C
leaves nothing behind."""

import os
import signal
import subprocess
import sys
import threading

import numpy as np
import pytest

import voxwall
from conftest import MRI_HEAD, cli, store_files, volume


def cli_store(tmp, a, name="cli.store", *flags):
    """`voxwall convert` of the array written as raw."""
    raw = tmp / (name + ".raw")
    a.tofile(raw)
    z, y, x = a.shape
    cli("convert", raw, tmp / name, "--dims", f"{x},{y},{z}", "--type", a.dtype.name,
        "--no-progress", *flags)
    return tmp / name


class Sliceable:
    """An array-like with shape, dtype and z-slicing only (as dask and zarr arrays are)."""

    def __init__(self, a):
        self.a, self.shape, self.dtype, self.reads = a, a.shape, a.dtype, []

    def __getitem__(self, key):
        self.reads.append((key.start, key.stop))
        return self.a[key]


@pytest.mark.parametrize("dtype", [np.uint8, np.uint16])
def test_array_generator_and_arraylike_give_the_cli_bytes(tmp, dtype):
    a = volume((37, 30, 45), dtype, seed=7)
    want = store_files(cli_store(tmp, a, "cli.store", "--levels", "2", "--depth", "2"))
    voxwall.convert(a, tmp / "array.store", levels=2, depth=2)
    assert store_files(tmp / "array.store") == want
    # slabs of 5 slices (not the 12-slice brick layers), then single slices at the end
    slabs = (a[z:z + 5] for z in range(0, 35, 5))
    tail = (a[z] for z in range(35, 37))
    voxwall.convert(_chain(slabs, tail), tmp / "gen.store", levels=2, depth=2,
                    shape=a.shape, dtype=dtype)
    assert store_files(tmp / "gen.store") == want
    src = Sliceable(a)
    voxwall.convert(src, tmp / "like.store", levels=2, depth=2)
    assert store_files(tmp / "like.store") == want
    assert src.reads[0] == (0, 12)  # one brick layer at a time


def _chain(*its):
    for it in its:
        yield from it


def test_path_source_and_the_default_window_equal_the_cli(tmp):
    s = voxwall.convert(MRI_HEAD, tmp / "py.store", levels=2)
    cli("convert", MRI_HEAD, tmp / "cli.store", "--levels", 2, "--no-progress")
    assert store_files(tmp / "py.store") == store_files(tmp / "cli.store")
    assert s.info()["source"]["input"] == MRI_HEAD


def test_float_array_is_windowed_as_the_cli_windows_a_file(tmp):
    nib = pytest.importorskip("nibabel")
    a = (volume((20, 24, 28), np.uint16, seed=8).astype(np.float32) - 3000.5) / 7
    img = nib.Nifti1Image(np.ascontiguousarray(a.transpose(2, 1, 0)), np.eye(4))
    nib.save(img, str(tmp / "f.nii"))
    cli("convert", tmp / "f.nii", tmp / "cli.store", "--levels", 1, "--no-progress")
    voxwall.convert(a, tmp / "py.store", levels=1)
    assert store_files(tmp / "py.store") == store_files(tmp / "cli.store")
    cli("convert", tmp / "f.nii", tmp / "cli8.store", "--levels", 1, "--no-progress",
        "--window", "-400,100", "--type", "uint8")
    voxwall.convert(a, tmp / "py8.store", levels=1, window=(-400, 100), out_dtype="uint8")
    assert store_files(tmp / "py8.store") == store_files(tmp / "cli8.store")


def test_progress_callback_counts_bytes(tmp):
    a = volume((40, 16, 16), np.uint8)
    seen = []
    voxwall.convert(a, tmp / "s.store", depth=1, progress=lambda d, t: seen.append((d, t)))
    assert seen[-1] == (a.nbytes, a.nbytes)
    assert [d for d, _ in seen] == sorted(d for d, _ in seen) and len(seen) == 2


@pytest.mark.parametrize("bad,message", [
    (np.zeros((4, 5, 6), np.complex128), r"^array complex128 \(4, 5, 6\): complex128 samples are not supported"),
    (np.empty((4, 5, 6), object), r"^array object \(4, 5, 6\): object samples are not supported"),
    (np.zeros((4, 5), np.uint8), r"^array uint8 \(4, 5\): 2 dimensions \(shape \(4, 5\)\); a volume is z, y, x"),
    (np.zeros((4, 5, 6, 17), np.uint8), r"17 channels; a store holds 1\.\.16$"),
])
def test_bad_arrays_raise_and_write_nothing(tmp, bad, message):
    with pytest.raises(ValueError, match=message) as e:
        voxwall.convert(bad, tmp / "s.store")
    assert "\n" not in str(e.value)
    assert os.listdir(tmp) == []


def test_bad_options_and_existing_store(tmp):
    a = volume((4, 5, 6), np.uint8)
    with pytest.raises(ValueError, match=r"^levels: 9 is not in 0\.\.8$"):
        voxwall.convert(a, tmp / "s.store", levels=9)
    with pytest.raises(ValueError, match="interpretation rgb: needs 3 channels"):
        voxwall.convert(a, tmp / "s.store", interpretation="rgb")
    with pytest.raises(ValueError, match="needs shape="):
        voxwall.convert(iter([a]), tmp / "s.store")
    assert os.listdir(tmp) == []
    voxwall.convert(a, tmp / "s.store")
    with pytest.raises(OSError, match="already exists"):
        voxwall.convert(a, tmp / "s.store")
    voxwall.convert(a + 1, tmp / "s.store", force=True)
    assert np.array_equal(voxwall.open(tmp / "s.store").read(), a + 1)
    with pytest.raises(OSError):
        voxwall.convert(tmp / "missing.nii", tmp / "t.store")


def test_a_short_generator_raises_and_leaves_nothing(tmp):
    a = volume((30, 8, 8), np.uint8)
    with pytest.raises(ValueError, match="the slabs ended at z 20"):
        voxwall.convert(iter([a[:20]]), tmp / "s.store", shape=a.shape, dtype=np.uint8, depth=1)
    assert os.listdir(tmp) == []


def test_ctrl_c_stops_the_convert_and_leaves_no_store(tmp):
    """SIGINT while the converter runs without the GIL (the slab reader sends it to the main
    thread at z >= 16): KeyboardInterrupt after the layer, no STORE, no STORE.partial."""
    a = volume((64, 16, 16), np.uint8)
    main = threading.main_thread().ident

    def slabs():
        for z in range(64):
            if z == 16:
                signal.pthread_kill(main, signal.SIGINT)
            yield a[z]
    with pytest.raises(KeyboardInterrupt):
        voxwall.convert(slabs(), tmp / "s.store", shape=a.shape, dtype=np.uint8, depth=2)
    assert os.listdir(tmp) == []
    # and a callback's own exception abandons it the same way
    def stop(done, total):
        raise RuntimeError("stop here")
    with pytest.raises(RuntimeError, match="stop here"):
        voxwall.convert(a, tmp / "s.store", depth=2, progress=stop)
    assert os.listdir(tmp) == []


class Cuttable(Sliceable):
    """An array-like cut in z, y and x (as dask, zarr and h5py arrays are)."""

    def __getitem__(self, key):
        self.reads.append(key)
        return self.a[key]


@pytest.mark.parametrize("layout", ["files", "shards"])
def test_memory_mb_reads_regions_and_keeps_the_bytes(tmp, layout):
    # 1024 x 1024 x 16, bricks of 64 x 64 x 8: a slab is 8 MiB, and a bound of 64 MiB leaves
    # room for regions of some rows of bricks only.
    a = volume((16, 1024, 1024), np.uint8, seed=3)
    want = store_files(cli_store(tmp, a, "cli.store", "--layout", layout, "--depth", "4"))
    voxwall.convert(a, tmp / "array.store", depth=4, layout=layout, memory_mb=64)
    assert store_files(tmp / "array.store") == want
    cut = Cuttable(a)
    voxwall.convert(cut, tmp / "cut.store", depth=4, layout=layout, memory_mb=64)
    assert store_files(tmp / "cut.store") == want
    regions = [k for k in cut.reads if isinstance(k, tuple)]
    assert regions and all(k[1].stop - k[1].start < 1024 for k in regions)
    whole = Cuttable(a)
    voxwall.convert(whole, tmp / "whole.store", depth=4, layout=layout)
    assert not any(isinstance(k, tuple) for k in whole.reads)  # slabs fit the default bound


def test_layout_and_memory_mb_are_checked(tmp):
    a = volume((8, 16, 16), np.uint8)
    with pytest.raises(ValueError, match="layout: 'tiles' is not"):
        voxwall.convert(a, tmp / "s", layout="tiles")
    with pytest.raises(ValueError, match="memory_mb: 0 is not"):
        voxwall.convert(a, tmp / "s", memory_mb=0)
    slabs = (a[z:z + 1] for z in range(8))
    big = volume((8, 1024, 1024), np.uint8)
    with pytest.raises(ValueError, match="cannot be read in parts"):
        voxwall.convert((big[z:z + 8] for z in range(0, 8, 8)), tmp / "s", shape=big.shape,
                        dtype=np.uint8, memory_mb=50)
    assert not os.path.exists(tmp / "s")
    voxwall.convert(slabs, tmp / "s", shape=a.shape, dtype=np.uint8, layout="shards")
    assert any(f.endswith(".vxs") for f in os.listdir(tmp / "s" / "bricks"))
    voxwall.convert(a, tmp / "f", layout="files")
    assert not any(f.endswith(".vxs") for f in os.listdir(tmp / "f" / "bricks"))


def test_regions_of_an_arraylike_with_its_channel_axis_inside(tmp):
    # z, c, y, x: a region cuts z, y and x and keeps both channels.
    a = np.stack([volume((16, 1024, 1024), np.uint8, seed=s) for s in (4, 5)], axis=1)
    voxwall.convert(np.ascontiguousarray(np.moveaxis(a, 1, -1)), tmp / "want.store", depth=4)
    want = store_files(tmp / "want.store")
    cut = Cuttable(a)
    voxwall.convert(cut, tmp / "cut.store", depth=4, channel_axis=1, memory_mb=80)
    assert any(isinstance(k, tuple) and k[1] == slice(None) for k in cut.reads)
    assert store_files(tmp / "cut.store") == want


PROGRESS = """
import sys
if sys.argv[1] == "no-tqdm":
    sys.modules["tqdm"] = None  # as if tqdm were not installed
import numpy as np
import voxwall
a = (np.arange(40 * 64 * 64) % 251).astype(np.uint8).reshape(40, 64, 64)
voxwall.convert(a, sys.argv[2], depth=1, progress=True)
assert (voxwall.open(sys.argv[2]).read() == a).all()
"""


@pytest.mark.parametrize("tqdm", ["tqdm", "no-tqdm"])
def test_progress_true_is_a_tqdm_bar_where_installed_and_text_lines_where_not(tmp, tqdm):
    import tqdm as _  # noqa: F401 (installed here: Debian python3-tqdm)
    r = subprocess.run([sys.executable, "-c", PROGRESS, tqdm, str(tmp / "s.store")],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    if tqdm == "tqdm":
        assert "convert: 100%|" in r.stderr and "164k/164k" in r.stderr, r.stderr
    else:
        lines = r.stderr.splitlines()
        assert lines and lines[-1].startswith("convert: 100% ("), r.stderr
        assert "|" not in r.stderr, r.stderr


def test_a_c_contiguous_array_is_not_copied(tmp):
    """numpy's allocations are traced by tracemalloc: converting a 16 MiB C-contiguous array
    allocates no copy of it on the Python side, a Fortran-ordered one needs exactly one."""
    import tracemalloc
    a = volume((16, 512, 2048), np.uint8)
    f = np.asfortranarray(a)
    tracemalloc.start()
    try:
        voxwall.convert(a, tmp / "c.store", depth=3)
        _, c_peak = tracemalloc.get_traced_memory()
        tracemalloc.reset_peak()
        voxwall.convert(f, tmp / "f.store", depth=3)
        _, f_peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert c_peak < a.nbytes // 16, c_peak
    assert a.nbytes <= f_peak < a.nbytes + a.nbytes // 16, f_peak
    assert store_files(tmp / "c.store") == store_files(tmp / "f.store")


def test_a_zarr_array_and_one_thread_give_the_cli_bytes(tmp):
    """A real zarr array (Debian python3-zarr) as the source, read in brick layers, and a
    one-thread convert: the bytes of `voxwall convert`."""
    import zarr
    a = volume((21, 40, 33), np.uint16, seed=9)
    want = store_files(cli_store(tmp, a, "cli.store", "--depth", "2"))
    z = zarr.array(a, chunks=(5, 16, 16), store=zarr.DirectoryStore(str(tmp / "a.zarr")))
    voxwall.convert(z, tmp / "zarr.store", depth=2)
    assert store_files(tmp / "zarr.store") == want
    voxwall.convert(a, tmp / "one.store", depth=2, threads=1)
    assert store_files(tmp / "one.store") == want
