"""The ParaView recipe of docs/simulate.md ("Snapshots and ParaView") as a script.

    pvbatch docs/paraview_spheres.py run.xmf [spheres.png]

Opens run.xmf with the XDMF Reader, extracts the `particles` block, draws a sphere glyph of
radius `radius_m` on every particle and checks at every time step that the glyphs have the
particles' own size: the glyph bounds must be those of the spheres (centre -+ radius, within 5 %
of the largest radius). Also opens the file with the Xdmf3 reader and checks that it sees one
cell per particle. Prints one line per step and exits 1 on the first failure.
"""
import os
import sys

from paraview import servermanager
from paraview.simple import ExtractBlock, Glyph, XDMFReader
from paraview.vtk.util.numpy_support import vtk_to_numpy

try:  # the Xdmf3 readers are a plugin-free part of ParaView 5.x
    from paraview.simple import Xdmf3ReaderS
except ImportError:  # pragma: no cover
    Xdmf3ReaderS = None


def fail(message):
    print("FAIL " + message)
    sys.exit(1)


def block(dataset, name):
    it = dataset.NewIterator()
    it.InitTraversal()
    while not it.IsDoneWithTraversal():
        if it.GetCurrentMetaData().Get(dataset.NAME()) == name:
            return it.GetCurrentDataObject()
        it.GoToNextItem()
    return None


def main():
    if len(sys.argv) < 2:
        fail("usage: pvbatch paraview_spheres.py run.xmf [spheres.png]")
    # An absolute path: the Xdmf3 reader resolves "run.h5" against the XDMF file's folder and
    # gets that wrong for a bare file name.
    path = os.path.abspath(sys.argv[1])
    reader = XDMFReader(FileNames=[path])
    reader.UpdatePipelineInformation()
    times = list(reader.TimestepValues) if reader.TimestepValues else [0.0]
    particles = ExtractBlock(Input=reader, Selectors=["/Root/particles"])
    glyph = Glyph(Input=particles, GlyphType="Sphere")
    glyph.OrientationArray = ["POINTS", "No orientation array"]
    glyph.ScaleArray = ["POINTS", "radius_m"]
    glyph.ScaleFactor = 2.0
    glyph.GlyphMode = "All Points"
    glyph.GlyphType.ThetaResolution = 24
    glyph.GlyphType.PhiResolution = 24

    names = None
    for t in times:
        reader.UpdatePipeline(t)
        data = servermanager.Fetch(reader)
        blocks = [data.GetMetaData(i).Get(data.NAME()) for i in range(data.GetNumberOfBlocks())]
        if names is None:
            names = blocks
            for needed in ("particles", "plates"):
                if needed not in blocks:
                    fail(f"t = {t}: no block '{needed}' (blocks: {blocks})")
        elif blocks != names:
            fail(f"t = {t}: blocks {blocks} differ from the first step's {names}")
        cloud = block(data, "particles")
        for grid in blocks:
            if block(data, grid).GetPointData().GetArray("radius_m") is None:
                fail(f"t = {t}: block '{grid}' has no radius_m")
        points = vtk_to_numpy(cloud.GetPoints().GetData())
        radius = vtk_to_numpy(cloud.GetPointData().GetArray("radius_m"))
        if cloud.GetNumberOfCells() != len(points):
            fail(f"t = {t}: {cloud.GetNumberOfCells()} particle cells for {len(points)} particles")
        for field in ("id", "velocity_m_s", "force_N", "intact_bonds"):
            if cloud.GetPointData().GetArray(field) is None:
                fail(f"t = {t}: particles have no '{field}'")
        glyph.UpdatePipeline(t)
        bounds = glyph.GetDataInformation().GetBounds()
        lo = (points - radius[:, None]).min(axis=0)
        hi = (points + radius[:, None]).max(axis=0)
        tolerance = 0.05 * radius.max()
        for axis in range(3):
            if abs(bounds[2 * axis] - lo[axis]) > tolerance or abs(bounds[2 * axis + 1] - hi[axis]) > tolerance:
                fail(f"t = {t}: glyph bounds {bounds} are not the spheres' ({lo}, {hi})")
        print(f"ok t = {t:.6g} s: {len(points)} spheres, radius {radius.min():.4g}..{radius.max():.4g} m, "
              f"glyph extent x {bounds[1] - bounds[0]:.4g} m, blocks {','.join(blocks)}")

    if Xdmf3ReaderS is not None:
        # The Xdmf3 reader merges the three grids into pieces of one block: it must see every
        # cell the XDMF Reader sees (one per particle, bond and plate).
        expected = sum(block(data, grid).GetNumberOfCells() for grid in names)
        x3 = Xdmf3ReaderS(FileName=[path])
        x3.UpdatePipeline(times[-1])
        merged = servermanager.Fetch(x3)
        cells = 0
        it = merged.NewIterator()
        it.InitTraversal()
        while not it.IsDoneWithTraversal():
            cells += it.GetCurrentDataObject().GetNumberOfCells()
            it.GoToNextItem()
        if cells != expected:
            fail(f"Xdmf3 reader: {cells} cells, expected {expected} (particles, bonds and plates)")
        print(f"ok Xdmf3ReaderS: {cells} cells ({len(points)} particles, the bonds and the plates)")

    if len(sys.argv) > 2:
        from paraview.simple import Render, ResetCamera, SaveScreenshot, Show
        Show(glyph)
        Show(ExtractBlock(Input=reader, Selectors=["/Root/bonds"]))
        ResetCamera()
        Render()
        SaveScreenshot(sys.argv[2], ImageResolution=[800, 600])
        print("ok wrote " + sys.argv[2])


main()
