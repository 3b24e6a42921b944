"""The ParaView screenshot of docs/visualisation.md: what its "ParaView" steps give, made with
ParaView's own Python (pvbatch, Debian paraview + python3-paraview) under xvfb-run:

  shearcell run CONFIG --set run.duration=0.5 --set output.snapshot_dt=0.25 --set bottom.mode=oscillating --out R
  shearcell-analyze export R/run.h5 --format xdmf --out V/run.xdmf
  shearcell-analyze export R/run.h5 --format walls --out V/walls.vtk.series
  xvfb-run -a pvbatch docs/img/render_paraview.py V/run.xdmf V/walls.vtk.series docs/img/visualisation-paraview.png

The Xdmf3 Reader S at t = 0.5 s, Glyph filter (spheres scaled by `diameter`, coloured by
|velocity|), clipped to z < 0; the walls but the top (Threshold on `wall`) at 30 % opacity.
"""
import sys

from paraview.simple import (Clip, ColorBy, CreateView, GetColorTransferFunction, GetScalarBar, Glyph, Render,
                             SaveScreenshot, Show, Threshold, Xdmf3ReaderS, OpenDataFile)

xdmf, walls, png = sys.argv[1:4]
view = CreateView("RenderView")
view.ViewSize = [900, 700]
view.Background = [1, 1, 1]
view.OrientationAxesVisibility = 0
try:
    view.UseColorPaletteForBackground = 0
except AttributeError:
    pass
t = 0.5
particles = Xdmf3ReaderS(FileName=[xdmf])
particles.UpdatePipeline(t)
half = Clip(Input=particles, ClipType="Plane")
half.ClipType.Origin = [0, 0, 0]
half.ClipType.Normal = [0, 0, 1]
half.Invert = 1
spheres = Glyph(Input=half, GlyphType="Sphere")
spheres.ScaleArray = ["POINTS", "diameter"]
spheres.ScaleFactor = 1.0
spheres.GlyphMode = "All Points"
spheres.GlyphType.ThetaResolution = 12
spheres.GlyphType.PhiResolution = 10
shown = Show(spheres, view)
ColorBy(shown, ("POINTS", "velocity", "Magnitude"))
lut = GetColorTransferFunction("velocity")
lut.RescaleTransferFunction(0.0, 80.0)
shown.SetScalarBarVisibility(view, True)
bar = GetScalarBar(lut, view)
bar.Title, bar.ComponentTitle = "speed [<d>/s]", ""
bar.TitleColor = bar.LabelColor = [0, 0, 0]
bar.TitleFontSize, bar.LabelFontSize = 18, 16
cell = OpenDataFile(walls)
cell.UpdatePipeline(t)
sides = Threshold(Input=cell, Scalars=["CELLS", "wall"])
try:
    sides.LowerThreshold, sides.UpperThreshold = 1, 3
except AttributeError:
    sides.ThresholdRange = [1, 3]
w = Show(sides, view)
w.Opacity = 0.3
w.DiffuseColor = [0.6, 0.6, 0.6]
ColorBy(w, None)
view.ViewTime = t
cam = view.GetActiveCamera()
cam.SetFocalPoint(0, 5, 0)
cam.SetPosition(0, 30, 55)
cam.SetViewUp(0, 1, 0)
view.ResetCamera()
Render(view)
SaveScreenshot(png, view, ImageResolution=[900, 700])
print("wrote", png)
