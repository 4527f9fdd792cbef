"""Opens a result file downloaded from the service the way researchers do
and checks that every stored displacement frame is there with its time.

    read_result.py RESULT.h5 RESULT.vtkhdf

RESULT.h5 through VTK's vtkHDFReader (what ParaView uses), RESULT.vtkhdf
(the same file under the name PyVista recognises) through pyvista.read and
the VTK reader PyVista picks; h5py gives the expected frames and times."""
import sys

import h5py
import numpy as np
import pyvista as pv
import vtk
from vtk.util.numpy_support import vtk_to_numpy

h5_path, vtkhdf_path = sys.argv[1:3]

with h5py.File(h5_path, "r") as f:
    n = int(f["VTKHDF/NumberOfPoints"][0])
    frames = f["VTKHDF/PointData/displacement"][()].reshape(-1, n, 3)
    increments = f["mesh/displacement_increment"][()]
    times = f["history/time"][()][increments]
assert len(frames) >= 2, f"the test wants two frames or more, the file has {len(frames)}"

# VTK: one time step per frame, each with its time and its displacement.
reader = vtk.vtkHDFReader()
reader.SetFileName(h5_path)
reader.Update()
assert reader.GetNumberOfSteps() == len(frames), reader.GetNumberOfSteps()
info = reader.GetOutputInformation(0)
steps = info.Get(vtk.vtkStreamingDemandDrivenPipeline.TIME_STEPS())
assert np.array_equal(np.array(steps), times), (steps, times)
for k, t in enumerate(steps):
    reader.UpdateTimeStep(t)
    grid = reader.GetOutput()
    assert grid.GetNumberOfPoints() == n and grid.GetNumberOfCells() > 0
    u = vtk_to_numpy(grid.GetPointData().GetArray("displacement"))
    assert np.array_equal(u, frames[k]), f"frame {k}"
    assert grid.GetCellData().GetArray("body") is not None

# PyVista: pv.read on the downloaded .vtkhdf gives the first frame; its
# reader's VTK object steps through the others.
mesh = pv.read(vtkhdf_path)
assert isinstance(mesh, pv.UnstructuredGrid) and mesh.n_points == n, mesh
assert np.array_equal(mesh.point_data["displacement"], frames[0])
assert "body" in mesh.cell_data
assert mesh.warp_by_vector("displacement").n_points == n
# The lines of docs/results.md.
r = pv.get_reader(vtkhdf_path).reader; r.Update()
pv_times = r.GetOutputInformation(0).Get(r.GetExecutive().TIME_STEPS())
r.UpdateTimeStep(pv_times[-1]); last = pv.wrap(r.GetOutput())
assert np.array_equal(np.array(pv_times), times), pv_times
assert np.array_equal(last.point_data["displacement"], frames[-1])

print(f"vtk {vtk.vtkVersion.GetVTKVersion()}, pyvista {pv.__version__}: "
      f"{len(frames)} frames of {n} points at t = {[float(t) for t in times]} s")
