"""The picture of docs/visualisation.md, rendered offscreen with VTK (python3-vtk9, under xvfb-run):

  shearcell run CONFIG --set run.duration=0.5 --set output.snapshot_dt=0.25 --set bottom.mode=oscillating --out R
  shearcell-analyze export R/run.h5 --format vtu --out V/p.pvd
  shearcell-analyze export R/run.h5 --format walls --out V/w.vtk.series
  xvfb-run -a /usr/bin/python3 docs/img/render_cell.py V/p_000001.vtu V/w_000001.vtk docs/img/visualisation-cell.png

Spheres of the particles' diameters coloured by speed (0 ... 80 <d>/s), the half z < 0, and the
walls but the top at 25 % opacity.
"""
import sys
from vtkmodules.vtkIOXML import vtkXMLUnstructuredGridReader
from vtkmodules.vtkIOLegacy import vtkUnstructuredGridReader
from vtkmodules.vtkFiltersSources import vtkSphereSource
from vtkmodules.vtkFiltersCore import vtkGlyph3D, vtkThreshold
from vtkmodules.vtkFiltersGeometry import vtkGeometryFilter
from vtkmodules.vtkFiltersCore import vtkClipPolyData
from vtkmodules.vtkCommonDataModel import vtkPlane, vtkDataObject
from vtkmodules.vtkRenderingCore import (vtkActor, vtkPolyDataMapper, vtkRenderer, vtkRenderWindow,
                                         vtkWindowToImageFilter, vtkDataSetMapper)
from vtkmodules.vtkIOImage import vtkPNGWriter
import vtkmodules.vtkRenderingOpenGL2  # noqa
from vtkmodules.vtkCommonColor import vtkNamedColors

vtu, walls, png = sys.argv[1:4]
r = vtkXMLUnstructuredGridReader(); r.SetFileName(vtu); r.Update()
g = r.GetOutput()
g.GetPointData().SetActiveScalars("diameter")
sph = vtkSphereSource(); sph.SetThetaResolution(10); sph.SetPhiResolution(8)
gl = vtkGlyph3D(); gl.SetInputData(g); gl.SetSourceConnection(sph.GetOutputPort())
gl.SetScaleModeToScaleByScalar(); gl.SetScaleFactor(1.0); gl.SetColorModeToColorByVector()
g.GetPointData().SetActiveVectors("velocity")
gl.Update()
# cut away the front half (z > 0) to look inside
plane = vtkPlane(); plane.SetOrigin(0, 0, 0); plane.SetNormal(0, 0, -1)
clip = vtkClipPolyData(); clip.SetInputConnection(gl.GetOutputPort()); clip.SetClipFunction(plane)
m = vtkPolyDataMapper(); m.SetInputConnection(clip.GetOutputPort())
m.SetScalarModeToUsePointFieldData(); m.SelectColorArray("VectorMagnitude"); m.SetScalarRange(0, 80)
pa = vtkActor(); pa.SetMapper(m)
w = vtkUnstructuredGridReader(); w.SetFileName(walls); w.Update()
th = vtkThreshold(); th.SetInputConnection(w.GetOutputPort())
th.SetInputArrayToProcess(0, 0, 0, vtkDataObject.FIELD_ASSOCIATION_CELLS, "wall")
th.SetLowerThreshold(1); th.SetUpperThreshold(3)  # no top: look in from above
wm = vtkDataSetMapper(); wm.SetInputConnection(th.GetOutputPort()); wm.ScalarVisibilityOff()
wa = vtkActor(); wa.SetMapper(wm); wa.GetProperty().SetOpacity(0.25); wa.GetProperty().SetColor(0.6, 0.7, 0.9)
ren = vtkRenderer(); ren.AddActor(pa); ren.AddActor(wa); ren.SetBackground(1, 1, 1)
cam = ren.GetActiveCamera(); cam.SetFocalPoint(0, 5, 0); cam.SetPosition(0, 30, -38); cam.SetViewUp(0, 1, 0)
ren.ResetCamera(); cam.Zoom(1.35)
win = vtkRenderWindow(); win.SetOffScreenRendering(1); win.AddRenderer(ren); win.SetSize(640, 480); win.Render()
f = vtkWindowToImageFilter(); f.SetInput(win); f.Update()
p = vtkPNGWriter(); p.SetFileName(png); p.SetInputConnection(f.GetOutputPort()); p.Write()
