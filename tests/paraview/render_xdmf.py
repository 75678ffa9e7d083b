# Run by pvpython: opens granframe's XDMF index, checks what ParaView sees (time steps, points,
# cells, radius/velocity/pressure arrays) and renders the last snapshot as spheres to a PNG.
import os
import sys

from paraview.simple import (ColorBy, GetActiveViewOrCreate, Glyph, OpenDataFile, Render,
                             ResetCamera, SaveScreenshot, Show)

xdmf, png, expected_points, expected_steps = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
reader = OpenDataFile(xdmf)
if reader is None:
    sys.exit(f"ParaView found no reader for {xdmf}")
times = list(reader.TimestepValues)
print(f"reader {reader.GetXMLName()}: {len(times)} time steps {times}")
if len(times) != expected_steps:
    sys.exit(f"expected {expected_steps} time steps, found {len(times)}")
reader.UpdatePipeline(times[-1])
info = reader.GetDataInformation()
points, cells = info.GetNumberOfPoints(), info.GetNumberOfCells()
arrays = sorted(reader.PointData.keys())
print(f"last step: {points} points, {cells} cells, point arrays {arrays}")
if points != expected_points or cells != expected_points:
    sys.exit(f"expected {expected_points} points and vertex cells")
for name in ("radius", "velocity", "pressure"):
    if name not in arrays:
        sys.exit(f"point array '{name}' missing")
radius = reader.PointData["radius"].GetRange()
if not (radius[0] > 0):
    sys.exit(f"radius range {radius} is not positive")
print(f"radius range {radius}, pressure range {reader.PointData['pressure'].GetRange()}")

view = GetActiveViewOrCreate("RenderView")
view.ViewSize = [400, 400]
spheres = Glyph(Input=reader, GlyphType="Sphere")
spheres.ScaleArray = ["POINTS", "radius"]
spheres.ScaleFactor = 2.0  # the glyph source has unit diameter
spheres.GlyphMode = "All Points"
display = Show(spheres, view)
ColorBy(display, ("POINTS", "pressure"))
ResetCamera(view)
Render(view)
SaveScreenshot(png, view, ImageResolution=[400, 400])
size = os.path.getsize(png) if os.path.exists(png) else 0
print(f"wrote {png} ({size} bytes)")
if size < 1000:
    sys.exit("the PNG is missing or empty")
