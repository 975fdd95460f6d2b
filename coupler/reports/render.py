"""Rendered pictures of a finished run: the deflected belt (or plate) coloured by its
vertical displacement, the particles coloured by speed and the idler rolls (or line
supports), off-screen with VTK, as PNG into the run's results folder.

The only module that imports VTK. It runs in a process of its own (`python -m
coupler.reports.render RESULTS`, started by coupler/reports/run_report.py): an OpenGL stack that fails
can abort a process (Debian 12's VTK 9.1 does without an X display), and the run's own
result must never depend on it. No display is needed: VTK >= 9.4 (the `vtk` wheel
setup.sh installs) opens an EGL window on Mesa's software rasteriser, or OSMesa.

Reads only files the run wrote: belt.xdmf / belt_<cell>.xdmf (+ .h5), particles.vtu,
case.toml, summary.json.
"""
from __future__ import annotations

import json
import math
import os
import sys
import time
import tomllib
from pathlib import Path

import numpy as np

from . import outputs, results
from .results import case_file_as_run

SIZE = (1200, 760)  # pixels
VIEWS = ("oblique", "axial")


class RenderUnavailable(RuntimeError):
    """VTK is missing or cannot render without a display."""



def _vtk():
    if not os.environ.get("DISPLAY") and "VTK_DEFAULT_OPENGL_WINDOW" not in os.environ:
        # No X: go straight to EGL (skips VTK's failed X attempt and its warning).
        os.environ["VTK_DEFAULT_OPENGL_WINDOW"] = "vtkEGLRenderWindow"
    try:
        import vtkmodules.all as vtk
    except ImportError as exc:
        raise RenderUnavailable(f"VTK is not installed ({exc}); ./setup.sh installs it") from None
    version = vtk.vtkVersion.GetVTKVersion()
    rw = vtk.vtkRenderWindow()
    if rw.GetClassName() == "vtkXOpenGLRenderWindow" and not os.environ.get("DISPLAY"):
        # Rendering would abort the process: this VTK build (Debian's python3-vtk9) has no
        # off-screen window class.
        raise RenderUnavailable(f"VTK {version} renders only through an X display and there is none; "
                                "the vtk >= 9.4 wheel (./setup.sh) renders headless through EGL or OSMesa")
    return vtk


def nice_factor(u_max: float, length: float, share: float = 0.08) -> float:
    """Displacement exaggeration: the largest 1, 2, 5 x 10^k (at least 1) that makes the
    largest displacement at most ``share`` of ``length``: visible, not grotesque."""
    if not u_max > 0:
        return 1.0
    target = share * length / u_max
    if target <= 1:
        return 1.0
    k = math.floor(math.log10(target))
    return float(max(m * 10**k for m in (1, 2, 5) if m * 10**k <= target))


def _lut(vtk, cmap: str, lo: float, hi: float):
    """A VTK lookup table sampled from a matplotlib colour map (the plots' maps)."""
    from matplotlib import colormaps

    cm = colormaps[cmap]
    lut = vtk.vtkLookupTable()
    lut.SetNumberOfTableValues(256)
    lut.SetRange(lo, hi if hi > lo else lo + 1e-12)
    for i in range(256):
        lut.SetTableValue(i, *cm(i / 255.0))
    lut.Build()
    return lut


def _scalar_bar(vtk, lut, title, x):
    bar = vtk.vtkScalarBarActor()
    bar.SetLookupTable(lut)
    bar.SetTitle(title)
    bar.SetNumberOfLabels(5)
    bar.SetLabelFormat("%.3g")
    bar.SetOrientationToHorizontal()
    bar.SetPosition(x, 0.02)
    bar.SetWidth(0.36)
    bar.SetHeight(0.11)
    for tp in (bar.GetTitleTextProperty(), bar.GetLabelTextProperty()):
        tp.SetColor(0.1, 0.1, 0.1)
        tp.SetFontSize(15)
        tp.ShadowOff()
        tp.ItalicOff()
        tp.BoldOff()
    bar.UnconstrainedFontSizeOn()
    return bar


def _read_shell(vtk, xdmf: Path):
    """Mid-surface nodes (N, 3), displacement (N, 3) and the surface as linear triangles
    (quadratic cells subdivided), from DOLFINx's XDMF output."""
    vtu = xdmf.with_suffix(".vtu")
    grid = None
    if vtu.exists():  # written beside the XDMF: VTK's XDMF reader crashes on DOLFINx 0.9's files
        r = vtk.vtkXMLUnstructuredGridReader()
        r.SetFileName(str(vtu))
        r.Update()
        grid = r.GetOutput() if r.GetOutput().GetPointData().GetArray("displacement") is not None else None
    else:
        r = vtk.vtkXdmfReader()
        r.SetFileName(str(xdmf))
        r.Update()
        it = r.GetOutputDataObject(0).NewIterator()
        it.InitTraversal()
        while not it.IsDoneWithTraversal():
            ds = it.GetCurrentDataObject()
            if ds.GetPointData().GetArray("displacement") is not None:
                grid = ds
            it.GoToNextItem()
    if grid is None:
        raise ValueError(f"{xdmf}: no 'displacement' field")
    surf = vtk.vtkDataSetSurfaceFilter()
    surf.SetInputData(grid)
    surf.SetNonlinearSubdivisionLevel(2)  # the quadratic cells' curvature, not their corners
    surf.PassThroughPointIdsOn()
    surf.Update()
    from vtkmodules.util.numpy_support import vtk_to_numpy

    poly = surf.GetOutput()
    x = vtk_to_numpy(poly.GetPoints().GetData()).astype(float)
    u = vtk_to_numpy(poly.GetPointData().GetArray("displacement")).astype(float)
    return poly, x, u


def _particles(vtk, vtu: Path):
    """Particle centres (P, 3), radii (P,), speeds (P,) from particles.vtu, or None."""
    if not vtu.exists():
        return None
    from vtkmodules.util.numpy_support import vtk_to_numpy

    r = vtk.vtkXMLUnstructuredGridReader()
    r.SetFileName(str(vtu))
    r.Update()
    g = r.GetOutput()
    pd = g.GetPointData()
    pos = vtk_to_numpy(g.GetPoints().GetData()).astype(float)
    return pos, vtk_to_numpy(pd.GetArray("radius")).astype(float), \
        np.linalg.norm(vtk_to_numpy(pd.GetArray("velocity")), axis=1)


def _carrying_surface(vtk, poly, x, u, f, half_t):
    """The surface the particles touch (mid-surface + t/2 along the normal), displaced by
    f x u, with u_z in mm as its colour field."""
    from vtkmodules.util.numpy_support import numpy_to_vtk

    pts = vtk.vtkPoints()
    pts.SetData(numpy_to_vtk(np.ascontiguousarray(x), deep=True))
    base = vtk.vtkPolyData()
    base.DeepCopy(poly)
    base.SetPoints(pts)
    nf = vtk.vtkPolyDataNormals()
    nf.SetInputData(base)
    nf.ComputePointNormalsOn()
    nf.SplittingOff()
    nf.Update()
    from vtkmodules.util.numpy_support import vtk_to_numpy

    n = vtk_to_numpy(nf.GetOutput().GetPointData().GetNormals()).astype(float)
    n *= np.sign(n[:, 2:3] + 1e-30)  # upward: the carrying side
    out = vtk.vtkPolyData()
    out.DeepCopy(nf.GetOutput())
    p2 = vtk.vtkPoints()
    p2.SetData(numpy_to_vtk(np.ascontiguousarray(x + half_t * n + f * u), deep=True))
    out.SetPoints(p2)
    uz = numpy_to_vtk(np.ascontiguousarray(1e3 * u[:, 2]), deep=True)
    uz.SetName("u_z_mm")
    out.GetPointData().SetScalars(uz)
    return out


def _cylinder(vtk, a, b, radius, color):
    """A cylinder actor from point a to point b (m)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    src = vtk.vtkCylinderSource()
    src.SetResolution(48)
    src.SetRadius(radius)
    src.SetHeight(float(np.linalg.norm(b - a)))
    src.CappingOn()
    # vtkCylinderSource stands along +y at the origin: rotate y onto the axis, move to the middle.
    ax = (b - a) / np.linalg.norm(b - a)
    y = np.array([0.0, 1.0, 0.0])
    rot = np.cross(y, ax)
    ang = math.degrees(math.atan2(np.linalg.norm(rot), float(y @ ax)))
    tr = vtk.vtkTransform()
    tr.Translate(*(0.5 * (a + b)))
    if np.linalg.norm(rot) > 1e-12:
        tr.RotateWXYZ(ang, *rot)
    elif ax[1] < 0:
        tr.RotateWXYZ(180.0, 1.0, 0.0, 0.0)
    m = vtk.vtkPolyDataMapper()
    m.SetInputConnection(src.GetOutputPort())
    act = vtk.vtkActor()
    act.SetMapper(m)
    act.SetUserTransform(tr)
    act.GetProperty().SetColor(*color)
    act.GetProperty().SetSpecular(0.4)
    return act


def _view(ren, view, along_y=False):
    """Fixed camera direction per view, fitted to everything drawn: the same picture for
    every run of a case. The "axial" view looks along the belt axis x (the trough's
    cross-section); for a plate (``along_y``) along its width y (the deflection line)."""
    cam = ren.GetActiveCamera()
    cam.SetFocalPoint(0.0, 0.0, 0.0)
    cam.SetViewUp(0, 0, 1)
    if view == "oblique":
        cam.ParallelProjectionOff()
        cam.SetViewAngle(30)
        cam.SetPosition(-0.5, -0.95, 1.05)
        ren.ResetCamera()
        cam.Zoom(1.75)  # ResetCamera fits the bounding sphere, far wider than a flat scene
    else:  # parallel projection, scaled to the drawn extent across and up
        cam.ParallelProjectionOn()
        cam.SetPosition(*((0.0, -1.0, 0.0) if along_y else (-1.0, 0.0, 0.0)))
        ren.ResetCamera()
        x0, x1, y0, y1, z0, z1 = ren.ComputeVisiblePropBounds()
        across = (x1 - x0) if along_y else (y1 - y0)
        vx0, vy0, vx1, vy1 = ren.GetViewport()
        w, h = ren.GetRenderWindow().GetSize()
        aspect = (vx1 - vx0) * w / ((vy1 - vy0) * h)
        cam.SetParallelScale(0.55 * max(z1 - z0, across / aspect))
    ren.ResetCameraClippingRange()


def render(out: Path) -> list[Path]:
    """Render the views of the run in ``out``; returns the PNG files written."""
    out = Path(out)
    vtk = _vtk()
    summary = json.loads((out / "summary.json").read_text())
    case = tomllib.loads(case_file_as_run(out).read_text())
    from ..scenes import registry

    kind = summary.get("kind")
    scene = registry().get(kind)
    if scene is None or scene.picture is None:
        raise ValueError(f"no picture for scene kind {kind!r}")
    pic = scene.picture(case, summary, out)  # what the scene's plug-in says to draw
    xdmf, label, thickness, length, supports = pic.xdmf, pic.label, pic.thickness, pic.length, pic.supports
    if not xdmf.exists():
        raise FileNotFoundError(f"{xdmf} not written (output.vtk off, or the run stopped before its report)")
    poly, x, u = _read_shell(vtk, xdmf)
    f = nice_factor(float(np.abs(u).max()), length)
    belt = _carrying_surface(vtk, poly, x, u, f, thickness / 2)
    uz = np.round(1e3 * u[:, 2], 9)  # mm; rounding keeps a roll's 1e-13 off the colour bar
    belt_lut = _lut(vtk, "viridis", float(uz.min()), float(uz.max()))
    bm = vtk.vtkPolyDataMapper()
    bm.SetInputData(belt)
    bm.SetLookupTable(belt_lut)
    bm.UseLookupTableScalarRangeOn()
    belt_actor = vtk.vtkActor()
    belt_actor.SetMapper(bm)
    belt_actor.GetProperty().SetInterpolationToGouraud()
    actors = [belt_actor]
    bars = [_scalar_bar(vtk, belt_lut, f"{label}: vertical displacement u_z [mm]", 0.06)]
    parts = _particles(vtk, out / "particles.vtu")
    if parts is not None:
        pos, rad, speed = parts
        # The bed moves with the exaggerated belt below it (nearest mid-surface node in x, y):
        # particles neither float above nor sink into the drawn belt.
        from scipy.spatial import cKDTree

        near = cKDTree(x[:, :2]).query(pos[:, :2])[1]
        pos = pos + (f - 1.0) * u[near]
        actors.append(_particle_actor(vtk, pos, rad, speed))
        sp_lut = actors[-1].GetMapper().GetLookupTable()
        bars.append(_scalar_bar(vtk, sp_lut, "particle speed [m/s]", 0.58))
    for a, b, R in supports:
        actors.append(_cylinder(vtk, a, b, R, (0.62, 0.64, 0.68)))
    # Three renderers side by side (not stacked): title on top, scene, colour bars below,
    # so no bar or text ever covers the scene.
    ren, top, bottom = vtk.vtkRenderer(), vtk.vtkRenderer(), vtk.vtkRenderer()
    for r_, vp in ((top, (0, 0.91, 1, 1)), (ren, (0, 0.15, 1, 0.91)), (bottom, (0, 0, 1, 0.15))):
        r_.SetViewport(*vp)
        r_.SetBackground(1.0, 1.0, 1.0)
    for a in actors:
        ren.AddActor(a)
    for bar in bars:
        bar.SetPosition(bar.GetPosition()[0], 0.12)
        bar.SetHeight(0.75)
        bottom.AddViewProp(bar)
    rw = vtk.vtkRenderWindow()
    rw.SetOffScreenRendering(1)
    rw.SetMultiSamples(8)
    rw.SetSize(*SIZE)
    for r_ in (top, ren, bottom):
        rw.AddRenderer(r_)
    written = []
    name = summary.get("case", out.name)
    for view in VIEWS:
        text = vtk.vtkTextActor()
        what = "oblique view" if view == "oblique" else pic.side_view
        text.SetInput(f"{name}: {what}\n"
                      f"displacements drawn x {f:g} ({label.split(' ')[0]}"
                      + (" and particles" if parts is not None else "") + "); "
                      + f"{pic.supports_word} at their true place" + pic.note)
        text.GetTextProperty().SetFontSize(17)
        text.GetTextProperty().SetColor(0.1, 0.1, 0.1)
        text.SetPosition(12, 10)
        top.AddViewProp(text)
        _view(ren, view, along_y=pic.along_y)
        rw.Render()
        grab = vtk.vtkWindowToImageFilter()
        grab.SetInput(rw)
        grab.ReadFrontBufferOff()
        grab.Update()
        written += results.write(out, [outputs.Image(f"scene_{view}.png", _pixels(grab.GetOutput()))])
        top.RemoveViewProp(text)
    rw.Finalize()
    return written


def _pixels(image) -> np.ndarray:
    """A vtkImageData's pixels as (rows, columns, channels) uint8, the top row first (VTK's is the bottom)."""
    from vtkmodules.util.numpy_support import vtk_to_numpy

    nx, ny, _ = image.GetDimensions()
    return vtk_to_numpy(image.GetPointData().GetScalars()).reshape(ny, nx, -1)[::-1]


def _particle_actor(vtk, pos, rad, speed):
    """Spheres of the particles' radii, coloured by speed."""
    from vtkmodules.util.numpy_support import numpy_to_vtk

    pts = vtk.vtkPoints()
    pts.SetData(numpy_to_vtk(np.ascontiguousarray(pos), deep=True))
    pd = vtk.vtkPolyData()
    pd.SetPoints(pts)
    for name, arr in (("radius", rad), ("speed", speed)):
        a = numpy_to_vtk(np.ascontiguousarray(arr, dtype=float), deep=True)
        a.SetName(name)
        pd.GetPointData().AddArray(a)
    sphere = vtk.vtkSphereSource()
    sphere.SetRadius(1.0)  # scaled by each particle's radius
    sphere.SetThetaResolution(14)
    sphere.SetPhiResolution(10)
    m = vtk.vtkGlyph3DMapper()
    m.SetInputData(pd)
    m.SetSourceConnection(sphere.GetOutputPort())
    m.SetScaleArray("radius")
    m.SetScaleModeToScaleByMagnitude()
    m.SetScalarModeToUsePointFieldData()
    m.SelectColorArray("speed")
    # 1st to 99th percentile: a few particles thrown off the bed would wash out the scale
    lo, hi = np.percentile(speed, [1, 99]) if len(speed) else (0.0, 1.0)
    m.SetLookupTable(_lut(vtk, "plasma", float(lo), float(hi)))
    m.UseLookupTableScalarRangeOn()
    act = vtk.vtkActor()
    act.SetMapper(m)
    return act


def main(argv=None) -> int:
    args = sys.argv[1:] if argv is None else argv
    if len(args) != 1:
        print("usage: python -m coupler.reports.render RESULTS_DIR", file=sys.stderr)
        return 2
    t0 = time.perf_counter()
    try:
        files = render(Path(args[0]))
    except RenderUnavailable as exc:
        print(f"render: {exc}", file=sys.stderr)
        return 3
    print(json.dumps({"files": [str(p) for p in files], "seconds": time.perf_counter() - t0}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
