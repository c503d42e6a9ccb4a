"""voxwall from Python: open a store and read it at any level into numpy, convert numpy arrays,
slabs or files into stores, and plan or render a store on a wall into an RGBA array.

    import voxwall
    store = voxwall.convert(volume, "head.store", spacing=(1, 1, 1))   # numpy z, y, x[, c]
    half = store.read(level=1)                                         # numpy, z, y, x[, c]
    image = voxwall.render(store, tf="mri", rotate=(0, 30, 0))         # (h, w, 4) uint8

Arrays are C order z, y, x (and c, the channel, last), the order `voxwall extract` writes them
in; dims, spacing and boxes are x, y, z as on the command line. Errors are ValueError (bad
arguments, bad content: voxwall.FormatError), OSError (missing or existing files) and
RuntimeError, with the command line's one-line message. Long calls release the GIL; Ctrl-C stops
a convert and leaves nothing behind. See docs/PYTHON.md.
"""

import json as _json
import os as _os

import numpy as _np

from . import _voxwall
from ._voxwall import FormatError, Store, TF_PRESETS, WALL_PRESETS, __version__, set_verbosity

__all__ = ["open", "convert", "render", "plan", "read_png", "Store", "FormatError",
           "TF_PRESETS", "WALL_PRESETS", "set_verbosity", "__version__"]

_WINDOWED = ("int8", "int16", "int32", "uint32", "float32", "float64")

# An installed package holds the DICOM (GDCM) module beside it (the build tree's module is found
# by its build path): the reader is pointed at it for a path's convert, unless the user named one.
_GDCM_MODULE = _os.path.join(_os.path.dirname(_os.path.abspath(__file__)), "libvoxwall_gdcm.so")


def _convert_path(source, store_path, options, callback):
    if "VOXWALL_GDCM_MODULE" in _os.environ or not _os.path.isfile(_GDCM_MODULE):
        return _voxwall._convert_path(source, store_path, options, callback)
    _os.environ["VOXWALL_GDCM_MODULE"] = _GDCM_MODULE
    try:
        return _voxwall._convert_path(source, store_path, options, callback)
    finally:
        del _os.environ["VOXWALL_GDCM_MODULE"]


def _store_info(self):
    """What `voxwall info --json` prints, as a dict."""
    return _json.loads(self.info_json())


def _store_repr(self):
    if self.closed:
        return f"<voxwall.Store {self.path!r} (closed)>"
    return (f"<voxwall.Store {self.path!r} dims {self.dims} {self.dtype} "
            f"{len(self.channels)} channel(s) {self.interpretation}, levels 0..{self.levels}>")


Store.info = _store_info
Store.__repr__ = _store_repr
Store.__enter__ = lambda self: self
Store.__exit__ = lambda self, *exc: self.close()


def open(path):  # noqa: A001 (voxwall.open, as the command line's STORE argument)
    """Opens a store made by `voxwall convert` or voxwall.convert (OSError if it is none)."""
    return Store(_os.fspath(path))


def read_png(path):
    """A PNG (e.g. one `voxwall render` wrote) as an (h, w, 4) uint8 array."""
    return _voxwall._read_png(_os.fspath(path))


# --- convert ----------------------------------------------------------------------------------

def _progress_fn(progress):
    """(callback, close, text): a callable(done, total) in bytes, a tqdm bar for True where
    tqdm is installed (voxwall's own progress lines on stderr where it is not), or nothing."""
    if progress is None or progress is False:
        return None, None, False
    if progress is True:
        try:
            from tqdm.auto import tqdm
        except ImportError:
            return None, None, True
        bar = tqdm(total=None, unit="B", unit_scale=True, desc="convert")

        def update(done, total):
            bar.total = total
            bar.update(done - bar.n)
        return update, bar.close, False
    if not callable(progress):
        raise ValueError("progress: must be None, True or a callable(done, total)")
    return progress, None, False


def _check_dtype(dtype, what):
    dtype = _np.dtype(dtype)
    if dtype.kind not in "uif" or dtype.name not in ("uint8", "uint16") + _WINDOWED:
        raise ValueError(f"{what}: {dtype.name} samples are not supported (uint8, uint16; "
                         "int8, int16, int32, uint32, float32, float64 through a window)")
    if dtype.byteorder == ">" or (dtype.byteorder == "=" and _np.little_endian is False):
        raise ValueError(f"{what}: big-endian samples; convert with astype('=' + dtype)")
    return dtype


def _volume_shape(shape, what, channel_axis):
    shape = tuple(int(n) for n in shape)
    if len(shape) not in (3, 4) or (len(shape) == 3 and channel_axis is not None):
        raise ValueError(f"{what}: {len(shape)} dimensions (shape {shape}); a volume is z, y, x "
                         "or z, y, x, c (channel_axis names another channel axis of 4)")
    if any(n < 1 for n in shape):
        raise ValueError(f"{what}: shape {shape} has an empty axis")
    return shape


def _options(kw, shape, dtype, what):
    o = dict(kw)
    o["shape"] = list(shape)
    o["dtype"] = dtype.name
    o["what"] = what
    levels = o.get("levels", 3)
    if not isinstance(levels, int) or not 0 <= levels <= 8:
        raise ValueError(f"levels: {levels!r} is not in 0..8")
    threads = o.get("threads", 0)
    if not isinstance(threads, int) or not 0 <= threads <= 1024:
        raise ValueError(f"threads: {threads!r} is not in 0..1024")
    if o.get("spacing") is not None:
        sp = [float(s) for s in o["spacing"]]
        if len(sp) != 3 or not all(s > 0 and _np.isfinite(s) for s in sp):
            raise ValueError(f"spacing: {o['spacing']!r} is not three positive sizes x, y, z")
        o["spacing"] = sp
    if o.get("channel_names") is not None:
        names = []
        for entry in o["channel_names"]:
            if isinstance(entry, str):
                names.append((entry, "#ffffff"))
            else:
                names.append((str(entry[0]), str(entry[1])))
        o["channel_names"] = names
    return o


class _SlabStream:
    """read(z0, n) over an iterable of z-slabs of any thickness, each (n, y, x[, c]) or one
    slice (y, x[, c]), in order: the converter asks for brick layers, which need not be the
    slabs' boundaries. Holds at most one slab beyond what was asked."""

    def __init__(self, iterable, shape, dtype, what, channel_axis):
        self.it = iter(iterable)
        self.tail = shape[1:]
        self.dtype = dtype
        self.what = what
        self.channel_axis = channel_axis
        self.pending = []
        self.have = 0
        self.z = 0

    def _next_slab(self):
        slab = _np.asarray(next(self.it))
        if self.channel_axis is not None:
            slab = _np.moveaxis(slab, self.channel_axis, -1)
        if slab.shape == self.tail:
            slab = slab[None]
        if slab.shape[1:] != self.tail or slab.dtype != self.dtype:
            raise ValueError(f"{self.what}: slab at z {self.z + self.have} is {slab.dtype} "
                             f"{slab.shape}, not {self.dtype} (n,) + {self.tail}")
        return slab

    def __call__(self, z0, n):
        if z0 != self.z:
            raise ValueError(f"{self.what}: slabs are read in order (z {z0} after {self.z})")
        while self.have < n:
            try:
                slab = self._next_slab()
            except StopIteration:
                raise ValueError(f"{self.what}: the slabs ended at z {self.z + self.have}, "
                                 f"the shape says {self.z + n} or more") from None
            self.pending.append(slab)
            self.have += slab.shape[0]
        joined = self.pending[0] if len(self.pending) == 1 else _np.concatenate(self.pending)
        out, rest = joined[:n], joined[n:]
        self.pending = [rest] if rest.shape[0] else []
        self.have = rest.shape[0]
        self.z += n
        return _np.ascontiguousarray(out)


def convert(source, store_path, *, spacing=None, levels=3, depth=None, channel_axis=None,
            interpretation=None, channel_names=None, window=None, out_dtype=None, dtype=None,
            shape=None,
            background=0, threshold=0, threads=0, zstd_level=1, colour_transform="none",
            layout=None, memory_mb=1024, force=False, progress=None, **reader_options):
    """Converts `source` into a new store at `store_path` and opens it.

    source: a numpy array z, y, x[, c] (uint8 or uint16 as they are; int8, int16, int32, uint32,
    float32, float64 mapped to uint16, or `out_dtype` 'uint8', through `window` (lo, hi), by default
    the 0.1 and 99.9 percentiles, as `voxwall convert` maps a file's); an array-like with
    .shape, .dtype and z-slicing (dask, zarr, h5py, memmap: read one brick layer at a time); an
    iterable of z-slabs (a generator; `shape` and `dtype` of the whole volume needed); or a path
    the command line reads (then `reader_options` are its flags: format, dims, type, big_endian,
    header_bytes, volume, channel, time, series, scale_level).

    channel_axis: the channel axis of a 4-D source (default: the last). spacing: x, y, z.
    interpretation: grey, rgb, rgba or multichannel (default: from the channel count).
    channel_names: names, or (name, '#rrggbb') pairs, one per channel.
    progress: a callable(done, total) in input bytes, or True (tqdm if installed).
    layout: 'files' (one file a brick) or 'shards' (default from depth 6 on), as --layout.
    memory_mb: the bound on the memory the convert holds, MiB (--memory-mb): slabs are read in
    regions to stay under it (arrays, array-likes and files that can be read in parts); an
    iterable of slabs, or a file that cannot be read in parts, must fit two slabs.
    The same bricks and manifest as `voxwall convert` for the same samples and options (the
    manifest's "source" says where they came from).
    """
    store_path = _os.fspath(store_path)
    if layout not in (None, "files", "shards"):
        raise ValueError(f"layout: {layout!r} is not 'files' or 'shards'")
    if isinstance(memory_mb, bool) or not isinstance(memory_mb, int) or not 1 <= memory_mb <= 1 << 30:
        raise ValueError(f"memory_mb: {memory_mb!r} is not a whole number of MiB, 1..2^30")
    kw = dict(spacing=spacing, levels=levels, depth=depth, interpretation=interpretation,
              channel_names=channel_names, window=window, background=background,
              threshold=threshold, threads=threads, zstd_level=zstd_level,
              colour_transform=colour_transform, layout=layout, memory_mb=memory_mb, force=force)
    callback, close, text = _progress_fn(progress)
    kw["text_progress"] = text
    try:
        if isinstance(source, (str, bytes, _os.PathLike)):
            for key in ("channel_names", "interpretation", "spacing"):
                if kw[key] is not None:
                    raise ValueError(f"{key}: comes from the file for a path source")
            if dtype is not None or shape is not None or channel_axis is not None:
                raise ValueError("dtype, shape, channel_axis: for arrays and slabs, not paths")
            if out_dtype is not None:
                reader_options["type"] = out_dtype
            o = dict(kw, what=_os.fspath(source), **reader_options)
            if isinstance(o.get("channel"), int):
                o["channel"] = [o["channel"]]
            _convert_path(_os.fsdecode(source), store_path, o, callback)
            return open(store_path)
        if reader_options:
            raise TypeError(f"convert() got unexpected keyword arguments "
                            f"{sorted(reader_options)} (reader options are for paths)")
        if dtype is not None and hasattr(source, "shape"):
            raise ValueError("dtype: for an iterable of slabs (out_dtype picks the stored type)")
        _convert_samples(source, store_path, kw, dtype, out_dtype, shape, channel_axis, callback)
        return open(store_path)
    finally:
        if close is not None:
            close()


def _convert_samples(source, store_path, kw, dtype, out_dtype, shape, channel_axis, callback):
    if isinstance(source, _np.ndarray) or (hasattr(source, "__array_interface__")
                                           and not hasattr(source, "__getitem__")):
        a = _np.asarray(source)
        what = f"array {a.dtype} {a.shape}"
        dt = _check_dtype(a.dtype, what)
        _volume_shape(a.shape, what, channel_axis)
        if a.ndim == 4 and channel_axis is not None:
            a = _np.moveaxis(a, channel_axis, -1)
        a = _np.ascontiguousarray(a)  # a copy only where the layout needs one
        if a.ndim == 4 and a.shape[3] == 1:
            a = a.reshape(a.shape[:3])
        o = _options(kw, a.shape, dt, what)
        o["out_dtype"] = out_dtype
        _voxwall._convert_array(a, store_path, o, callback)
        return
    if hasattr(source, "shape") and hasattr(source, "dtype") and hasattr(source, "__getitem__"):
        what = f"{type(source).__name__} {_np.dtype(source.dtype).name} {tuple(source.shape)}"
        dt = _check_dtype(source.dtype, what)
        full = _volume_shape(source.shape, what, channel_axis)
        ax = None if channel_axis is None else channel_axis % 4

        def read(z0, n):
            if ax is None or ax == 3:
                slab = _np.asarray(source[z0:z0 + n])
            else:  # z must stay the first axis for slicing: the channel axis is 1 or 2
                slab = _np.moveaxis(_np.asarray(source[z0:z0 + n]), ax, -1)
            if slab.ndim == 4 and slab.shape[3] == 1:
                slab = slab.reshape(slab.shape[:3])
            return _np.ascontiguousarray(slab, dtype=dt)

        def read_region(z0, z1, y0, y1, x0, x1):
            if ax is None or ax == 3:
                part = _np.asarray(source[z0:z1, y0:y1, x0:x1])
            else:  # the channel axis (1 or 2) stays whole, the others are cut
                cut = [slice(z0, z1), slice(y0, y1), slice(x0, x1)]
                cut.insert(ax, slice(None))
                part = _np.moveaxis(_np.asarray(source[tuple(cut)]), ax, -1)
            if part.ndim == 4 and part.shape[3] == 1:
                part = part.reshape(part.shape[:3])
            return _np.ascontiguousarray(part, dtype=dt)
        if ax not in (None, 1, 2, 3):
            raise ValueError(f"channel_axis: {channel_axis} of an array-like must not be z (0)")
        vshape = full if ax in (None, 3) else tuple(
            n for i, n in enumerate(full) if i != ax) + (full[ax],)
        if len(vshape) == 4 and vshape[3] == 1:
            vshape = vshape[:3]
        o = _options(kw, vshape, dt, what)
        o["out_dtype"] = out_dtype
        _voxwall._convert_slabs(read, read_region, True, store_path, o, callback)
        return
    if hasattr(source, "__iter__"):
        if shape is None:
            raise ValueError("slabs: an iterable of slabs needs shape= (z, y, x[, c]) and "
                             "dtype= of the whole volume")
        what = "slabs"
        if dtype is None:
            raise ValueError("slabs: an iterable of slabs needs dtype= (its samples' type)")
        in_dtype = _check_dtype(dtype, what)
        vshape = _volume_shape(shape, what, None)
        if len(vshape) == 4 and vshape[3] == 1:
            vshape = vshape[:3]
        stream = _SlabStream(source, vshape, in_dtype, what, channel_axis)
        o = _options(kw, vshape, in_dtype, what)
        o["out_dtype"] = out_dtype
        _voxwall._convert_slabs(stream, None, False, store_path, o, callback)
        return
    raise ValueError(f"source: a {type(source).__name__} is not an array, an iterable of "
                     "slabs or a path")


# --- plan and render --------------------------------------------------------------------------

def _as_store(store):
    if isinstance(store, Store):
        return store
    return open(store)


_VIEW_FILE_MAX = 16 << 20  # the command's bound on a view file


def _view_json(view, rotate, zoom, pan, projection):
    """(text, where, overrides): the view as JSON text (a --view file's, read as the command
    reads it, comments allowed; or a dict's), and the flags to put over it."""
    where = "view"
    if view is None:
        text = "{}"
    elif isinstance(view, dict):
        text = _json.dumps(view)
    elif isinstance(view, (str, _os.PathLike)):
        where = _os.fspath(view)
        try:
            with _os.fdopen(_os.open(where, _os.O_RDONLY), "rb") as f:
                data = f.read(_VIEW_FILE_MAX + 1)
        except OSError as e:
            raise OSError(f"{where}: cannot read the view file: {e.strerror}") from None
        if len(data) > _VIEW_FILE_MAX:
            raise FormatError(f"{where}: larger than {_VIEW_FILE_MAX} bytes")
        text = data.decode("utf-8", errors="replace")
    else:
        raise ValueError("view: must be a dict (a --view file's keys) or a view file's path")
    over = {}
    if rotate is not None:
        over["rotate"] = [float(r) for r in rotate]
    if zoom is not None:
        over["zoom"] = float(zoom)
    if pan is not None:
        over["pan"] = [float(p) for p in pan]
    if projection is not None:
        over["projection"] = projection
    return text, where, _json.dumps(over)


def _view_options(wall, view, rotate, zoom, pan, projection, budget, lod, size):
    text, where, over = _view_json(view, rotate, zoom, pan, projection)
    return dict(wall=_os.fspath(wall), view_json=text, view_where=where, view_overrides=over,
                budget=None if budget is None else int(budget), lod=lod,
                size=None if size is None else [int(s) for s in size])


def plan(store, *, wall="desktop", view=None, rotate=None, zoom=None, pan=None,
         projection=None, budget=None, lod=None, size=None):
    """`voxwall plan --json` as a dict: per tile its frustum-clipped box and level."""
    s = _as_store(store)
    o = _view_options(wall, view, rotate, zoom, pan, projection, budget, lod, size)
    return _json.loads(_voxwall._plan(s, o))


def render(store, *, wall="desktop", view=None, tf="mri", method="raycast", mode="composite",
           renderer="cpu", size=None, channels=None, rotate=None, zoom=None, pan=None,
           projection=None, budget=None, lod=None, window=None, opacity=None, iso=None,
           samples=None, background=None, scale=None, blend=None, channel_windows=None,
           tiles=None, fallback=False, per_tile=False):
    """Renders the store on a wall: an (h, w, 4) uint8 RGBA array, the pixels `voxwall render`
    writes for the same arguments (a one-tile wall: its tile PNG; more tiles: wall.png; or with
    per_tile=True a dict {(col, row): image}).

    tf: a preset (voxwall.TF_PRESETS), a ParaView .json or ImageVis3D .1dt file, or an N x 4
    array of RGBA in [0, 1] spread over `window` (lo, hi) in stored values (default: the data
    range). view: a dict of a --view file's keys or its path; rotate, zoom, pan, projection
    override it as the flags do. size: (width, height) pixels of a one-tile wall.
    """
    s = _as_store(store)
    o = _view_options(wall, view, rotate, zoom, pan, projection, budget, lod, size)
    if isinstance(tf, (str, _os.PathLike)):
        o["tf"] = _os.fspath(tf)
    else:
        o["tf_table"] = _np.asarray(tf, dtype=float)
    if isinstance(channels, int):
        channels = [channels]
    o.update(method=method, mode=mode, renderer=renderer, channels=channels, window=window,
             opacity=opacity, iso=iso, samples=samples, background=background, scale=scale,
             blend=blend, channel_windows=channel_windows, fallback=fallback,
             per_tile=per_tile, tiles=None if tiles is None else [tuple(t) for t in tiles])
    return _voxwall._render(s, o)
