"""VTK's vtkFixedPointVolumeRayCastMapper on the volumes and views of
`make bench-peers` (bench/peers/bench_peers.py), offscreen.

    python vtk_bench.py [--eye L] RAW NX NY NZ SIZE RX RY RZ FRAMES THREADS composite|mip [OUT.png]

RAW: NX*NY*NZ unsigned bytes, x fastest. RX RY RZ: cube3's rotation in
degrees (world = Rz*Ry*Rx*object). The scene is cube3's bench scene: opacity
0 below 80, a ramp to 0.75 at 100, 0.75 above; white; Phong ambient 0.2,
diffuse 0.7, specular 0.3, power 16, one light in eye space at (0.4, 0.5, 1)
(composite only); the diagonal fits the image; sample distance 1 voxel,
image sample distance 1 pixel, no automatic adjustment. With --eye L, a
perspective camera L voxels from the centre whose view angle fits the
bounding sphere (half angle asin(R / L), R half the diagonal), as cube3's
`eye_distance = L` does at zoom 1.

Prints one JSON line: {"mode", "prep_ms", "frame_ms": [...]}: the first
render (which builds VTK's gradient and normal encodings of the volume, once
per volume) counts as preparation beyond a frame: prep_ms = first render -
median of the frames after it.
"""
import json
import math
import os
import statistics
import sys
import time

os.environ.pop("DISPLAY", None)

import numpy as np  # noqa: E402
import vtk  # noqa: E402
from vtk.util import numpy_support  # noqa: E402


def main() -> int:
    eye = None
    if len(sys.argv) > 2 and sys.argv[1] == "--eye":
        eye = float(sys.argv[2])
        del sys.argv[1:3]
        if not (eye > 0 and math.isfinite(eye)):
            print(f"vtk_bench: --eye {eye}: a positive distance", file=sys.stderr)
            return 2
    if len(sys.argv) < 12:
        print(__doc__, file=sys.stderr)
        return 2
    raw = sys.argv[1]
    nx, ny, nz, size = (int(a) for a in sys.argv[2:6])
    rx, ry, rz = (float(a) for a in sys.argv[6:9])
    frames, threads = int(sys.argv[9]), int(sys.argv[10])
    blend = sys.argv[11]
    if blend not in ("composite", "mip"):
        print(f"vtk_bench: blend {blend}: allowed composite, mip", file=sys.stderr)
        return 2
    data = np.fromfile(raw, dtype=np.uint8)
    if data.size != nx * ny * nz:
        print(f"vtk_bench: {raw}: {data.size} bytes, dims need {nx * ny * nz}", file=sys.stderr)
        return 1
    img = vtk.vtkImageData()
    img.SetDimensions(nx, ny, nz)
    img.SetSpacing(1.0, 1.0, 1.0)
    img.SetOrigin(-(nx - 1) / 2.0, -(ny - 1) / 2.0, -(nz - 1) / 2.0)
    arr = numpy_support.numpy_to_vtk(data, deep=True, array_type=vtk.VTK_UNSIGNED_CHAR)
    img.GetPointData().SetScalars(arr)

    mapper = vtk.vtkFixedPointVolumeRayCastMapper()
    mapper.SetInputData(img)
    mapper.SetNumberOfThreads(threads)
    mapper.AutoAdjustSampleDistancesOff()
    mapper.SetSampleDistance(1.0)
    mapper.SetImageSampleDistance(1.0)
    if blend == "mip":
        mapper.SetBlendModeToMaximumIntensity()
    else:
        mapper.SetBlendModeToComposite()

    prop = vtk.vtkVolumeProperty()
    op = vtk.vtkPiecewiseFunction()
    if blend == "mip":
        op.AddPoint(0, 1.0)
        op.AddPoint(255, 1.0)
    else:
        for x, a in ((0, 0.0), (80, 0.0), (100, 0.75), (255, 0.75)):
            op.AddPoint(x, a)
    col = vtk.vtkColorTransferFunction()
    if blend == "mip":
        col.AddRGBPoint(0, 0.0, 0.0, 0.0)
        col.AddRGBPoint(255, 1.0, 1.0, 1.0)
    else:
        col.AddRGBPoint(0, 1.0, 1.0, 1.0)
        col.AddRGBPoint(255, 1.0, 1.0, 1.0)
    prop.SetScalarOpacity(op)
    prop.SetColor(col)
    prop.SetInterpolationTypeToLinear()
    if blend == "composite":
        prop.ShadeOn()
        prop.SetAmbient(0.2)
        prop.SetDiffuse(0.7)
        prop.SetSpecular(0.3)
        prop.SetSpecularPower(16.0)

    volume = vtk.vtkVolume()
    volume.SetMapper(mapper)
    volume.SetProperty(prop)
    # Post-multiplied, as VolPack's: z, y, x gives Rz*Ry*Rx.
    volume.RotateZ(rz)
    volume.RotateY(ry)
    volume.RotateX(rx)

    ren = vtk.vtkRenderer()
    ren.AddVolume(volume)
    ren.SetBackground(0, 0, 0)
    cam = ren.GetActiveCamera()
    cam.SetFocalPoint(0, 0, 0)
    cam.SetViewUp(0, 1, 0)
    diag = (nx * nx + ny * ny + nz * nz) ** 0.5
    if eye is None:
        cam.ParallelProjectionOn()
        cam.SetPosition(0, 0, -1000.0)
        cam.SetParallelScale(diag / 2.0)
    else:
        if eye <= diag / 2.0:
            print(f"vtk_bench: --eye {eye}: inside the bounding sphere (radius {diag / 2.0:.1f})",
                  file=sys.stderr)
            return 2
        cam.ParallelProjectionOff()
        cam.SetPosition(0, 0, -eye)
        cam.SetViewAngle(2.0 * math.degrees(math.asin(diag / 2.0 / eye)))
    ren.ResetCameraClippingRange()
    light = vtk.vtkLight()
    light.SetLightTypeToCameraLight()
    light.SetPosition(0.4, 0.5, 1.0)
    light.SetFocalPoint(0, 0, 0)
    ren.RemoveAllLights()
    ren.AddLight(light)
    win = vtk.vtkRenderWindow()
    win.SetOffScreenRendering(1)
    win.AddRenderer(ren)
    win.SetSize(size, size)

    t = time.perf_counter()
    win.Render()
    first = (time.perf_counter() - t) * 1e3
    ms = []
    for _ in range(frames):
        volume.Modified()
        t = time.perf_counter()
        win.Render()
        ms.append((time.perf_counter() - t) * 1e3)
    prep = max(0.0, first - statistics.median(ms))
    print(json.dumps({"mode": f"vtk-{blend}", "prep_ms": round(prep, 3), "frame_ms": [round(m, 3) for m in ms]}))
    if len(sys.argv) > 12:
        w2i = vtk.vtkWindowToImageFilter()
        w2i.SetInput(win)
        w2i.Update()
        png = vtk.vtkPNGWriter()
        png.SetFileName(sys.argv[12])
        png.SetInputConnection(w2i.GetOutputPort())
        png.Write()
    return 0


if __name__ == "__main__":
    sys.exit(main())
