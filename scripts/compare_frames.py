#!/usr/bin/python3
"""Compares two particle frames value for value with VTK's readers: a .vtu or a partitioned .pvtu each
(e.g. a serial run's frame against the same frame of `mpirun -np P dlsm run`). Prints 'same' and exits 0
when the points and every point array are bitwise equal, else prints the first difference and exits 1.
    /usr/bin/python3 scripts/compare_frames.py A.vtu B.pvtu"""
import sys

from vtkmodules.util.numpy_support import vtk_to_numpy
from vtkmodules.vtkIOXML import vtkXMLPUnstructuredGridReader, vtkXMLUnstructuredGridReader


def load(path):
    r = vtkXMLPUnstructuredGridReader() if path.endswith(".pvtu") else vtkXMLUnstructuredGridReader()
    r.SetFileName(path)
    r.Update()
    return r.GetOutput()


def main(a_path, b_path):
    a, b = load(a_path), load(b_path)
    if a.GetNumberOfPoints() != b.GetNumberOfPoints() or a.GetNumberOfPoints() == 0:
        print(f"points: {a.GetNumberOfPoints()} against {b.GetNumberOfPoints()}")
        return 1
    if not (vtk_to_numpy(a.GetPoints().GetData()) == vtk_to_numpy(b.GetPoints().GetData())).all():
        print("point positions differ")
        return 1
    pa, pb = a.GetPointData(), b.GetPointData()
    names = sorted(pa.GetArrayName(k) for k in range(pa.GetNumberOfArrays()))
    other = sorted(pb.GetArrayName(k) for k in range(pb.GetNumberOfArrays()))
    if names != other:
        print(f"arrays: {names} against {other}")
        return 1
    for name in names:
        x, y = vtk_to_numpy(pa.GetArray(name)), vtk_to_numpy(pb.GetArray(name))
        if x.shape != y.shape or x.dtype != y.dtype or not (x.view("u1") == y.view("u1")).all():
            print(f"array {name} differs")
            return 1
    print(f"same: {a.GetNumberOfPoints()} points, {len(names)} arrays")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], sys.argv[2]))
