#!/usr/bin/python3
"""VTK's GPU ray caster (--mapper gpu) or its CPU fixed-point ray caster (--mapper fixed,
vtkFixedPointVolumeRayCastMapper, every core) on the same volume, image size, view and transfer function as
`voxwall render` (the comparison half of bench/render.sh).

Reads a raw volume (what `voxwall extract` writes) and the tf.json that `voxwall render` wrote
(ParaView colour-map JSON in stored values). The view matches voxwall's default: orthographic,
looking down -z, the longest physical edge spanning the image height. The TF's alpha is the
opacity per voxwall opacity unit (1/256 of the longest edge), which is VTK's scalar opacity unit
distance. Prints one JSON line: the fastest of --repeat frames in ms, and writes a PNG.
Run under Xvfb (VTK 9.1 from Debian renders offscreen through GLX).
"""
import argparse
import json
import os
import sys
import time

import vtkmodules.all as vtk


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--raw", required=True)
    ap.add_argument("--dims", required=True)
    ap.add_argument("--spacing", default="1,1,1")
    ap.add_argument("--type", default="uint8", choices=["uint8", "uint16"])
    ap.add_argument("--tf", default="")
    ap.add_argument("--width", type=int, default=640)
    ap.add_argument("--height", type=int, default=400)
    ap.add_argument("--samples", type=float, default=2.0, help="samples per voxel edge")
    ap.add_argument("--opacity-unit", type=float, default=1.0 / 256)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--mapper", default="gpu", choices=["gpu", "fixed"])
    ap.add_argument("--threads", type=int, default=os.cpu_count() or 1, help="fixed-point mapper threads")
    ap.add_argument("--mode", default="composite", choices=["composite", "mip"])
    ap.add_argument("--png", default="")
    ap.add_argument("--compare", default="", help="voxwall's PNG of the same view: report PSNR")
    ap.add_argument("--components", type=int, default=1, choices=[1, 4],
                    help="4: an RGBA uint8 volume drawn as 4 dependent components "
                         "(IndependentComponentsOff: colour from R, G, B, scalar opacity over A "
                         "through A / 255, voxwall's rgba with window [0, 255]); --tf unused")
    a = ap.parse_args()
    dims = [int(v) for v in a.dims.split(",")]
    spacing = [float(v) for v in a.spacing.split(",")]

    reader = vtk.vtkImageReader2()
    reader.SetFileName(a.raw)
    reader.SetFileDimensionality(3)
    reader.SetDataExtent(0, dims[0] - 1, 0, dims[1] - 1, 0, dims[2] - 1)
    reader.SetDataSpacing(*spacing)
    # voxwall puts voxel i's centre at (i + 0.5) * spacing: the volume spans [0, dims * spacing].
    reader.SetDataOrigin(*[s / 2 for s in spacing])
    if a.type == "uint8":
        reader.SetDataScalarTypeToUnsignedChar()
    else:
        reader.SetDataScalarTypeToUnsignedShort()
    reader.SetDataByteOrderToLittleEndian()
    reader.SetNumberOfScalarComponents(a.components)
    reader.Update()

    color = vtk.vtkColorTransferFunction()
    opacity = vtk.vtkPiecewiseFunction()
    if a.components == 4:
        opacity.AddPoint(0, 0.0)
        opacity.AddPoint(255, 1.0)
    else:
        cmap = json.load(open(a.tf))[0]
        rgb = cmap["RGBPoints"]
        for i in range(0, len(rgb), 4):
            color.AddRGBPoint(rgb[i], rgb[i + 1], rgb[i + 2], rgb[i + 3])
        pts = cmap["Points"]
        for i in range(0, len(pts), 4):
            opacity.AddPoint(pts[i], pts[i + 1])

    extent = [d * s for d, s in zip(dims, spacing)]
    longest = max(extent)
    prop = vtk.vtkVolumeProperty()
    if a.components == 4:
        prop.IndependentComponentsOff()
    prop.SetColor(color)
    prop.SetScalarOpacity(opacity)
    prop.SetScalarOpacityUnitDistance(longest * a.opacity_unit)
    prop.SetInterpolationTypeToLinear()
    prop.ShadeOff()

    if a.mapper == "gpu":
        mapper = vtk.vtkGPUVolumeRayCastMapper()
    else:
        mapper = vtk.vtkFixedPointVolumeRayCastMapper()
        mapper.SetImageSampleDistance(1.0)  # one ray per pixel, as voxwall
        mapper.SetAutoAdjustSampleDistances(0)
        mapper.SetNumberOfThreads(a.threads)
    mapper.SetInputConnection(reader.GetOutputPort())
    mapper.SetAutoAdjustSampleDistances(0)
    mapper.SetSampleDistance(min(spacing) / a.samples)
    if a.mode == "mip":
        mapper.SetBlendModeToMaximumIntensity()
    else:
        mapper.SetBlendModeToComposite()

    volume = vtk.vtkVolume()
    volume.SetMapper(mapper)
    volume.SetProperty(prop)

    ren = vtk.vtkRenderer()
    ren.SetBackground(0, 0, 0)
    ren.AddVolume(volume)
    win = vtk.vtkRenderWindow()
    win.SetOffScreenRendering(1)
    win.SetSize(a.width, a.height)
    win.AddRenderer(ren)

    cam = ren.GetActiveCamera()
    centre = [e / 2 for e in extent]
    cam.SetFocalPoint(*centre)
    cam.SetPosition(centre[0], centre[1], centre[2] + 4 * longest)
    cam.SetViewUp(0, 1, 0)
    cam.ParallelProjectionOn()
    cam.SetParallelScale(longest / 2)  # voxwall zoom 1: the longest edge spans the height
    ren.ResetCameraClippingRange()

    times, cpu = [], []
    for _ in range(a.repeat + 1):  # the first frame compiles shaders and uploads the texture
        t0 = time.perf_counter()
        c0 = time.process_time()  # every thread of this process: the figure that holds under load
        win.Render()
        if hasattr(win, "WaitForCompletion"):
            win.WaitForCompletion()
        times.append((time.perf_counter() - t0) * 1000.0)
        cpu.append((time.process_time() - c0) * 1000.0)
    result = {"ms": round(min(times[1:]), 1), "first_ms": round(times[0], 1),
              "frames_ms": [round(t, 1) for t in times[1:]],
              "cpu_ms": round(sorted(cpu[1:])[len(cpu[1:]) // 2], 1)}
    if a.png:
        grab = vtk.vtkWindowToImageFilter()
        grab.SetInput(win)
        grab.ReadFrontBufferOff()
        w = vtk.vtkPNGWriter()
        w.SetFileName(a.png)
        w.SetInputConnection(grab.GetOutputPort())
        w.Write()
        if a.compare:
            result["psnr_vs_voxwall"] = round(psnr(a.png, a.compare), 2)
    print(json.dumps(result), flush=True)
    # VTK 9.1's offscreen GLX teardown corrupts the heap on exit here; the work is done.
    os._exit(0)


def rgb(png):
    from vtkmodules.util.numpy_support import vtk_to_numpy
    r = vtk.vtkPNGReader()
    r.SetFileName(png)
    r.Update()
    image = r.GetOutput()
    d = image.GetDimensions()
    arr = vtk_to_numpy(image.GetPointData().GetScalars()).reshape(d[1], d[0], -1)
    return arr[:, :, :3].astype("float64")


def psnr(vtkPng, voxwallPng):
    # Both readers give rows bottom-up; the offscreen grab is itself upside down relative to
    # the screen (checked with a volume bright only top-left), hence the flip.
    import numpy as np
    a, b = rgb(vtkPng)[::-1], rgb(voxwallPng)
    if a.shape != b.shape:
        return float("nan")
    mse = np.mean((a - b) ** 2)
    return float("inf") if mse == 0 else 10 * np.log10(255.0 ** 2 / mse)


def psnr_only(a_png, b_png):
    """--psnr-only A B: the PSNR in dB of two voxwall PNGs (same orientation)."""
    import numpy as np
    a, b = rgb(a_png), rgb(b_png)
    mse = np.mean((a - b) ** 2) if a.shape == b.shape else float("nan")
    print(round(float("inf") if mse == 0 else 10 * np.log10(255.0 ** 2 / mse), 2))
    return 0


if __name__ == "__main__":
    if len(sys.argv) == 4 and sys.argv[1] == "--psnr-only":
        sys.exit(psnr_only(sys.argv[2], sys.argv[3]))
    sys.exit(main())
