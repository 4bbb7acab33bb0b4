#!/usr/bin/env python3
# Reads a .vti, .vtp or .pvd back with VTK's own XML readers (the ones ParaView uses) and prints what they saw, one
# item a line, values with repr() so the C++ test (test_vtk_output.cpp) can compare them bit for bit.
# Exit 3 when the vtk module cannot be imported, 4 when VTK reports an error reading the file.
import os
import struct
import sys

try:
    import vtk
except ImportError as e:
    print(f"read_vtk.py: cannot import vtk with {sys.executable}: {e} (install python3-vtk9)", file=sys.stderr)
    sys.exit(3)


class ErrorObserver:
    def __init__(self):
        self.messages = []

    def __call__(self, obj, event):
        self.messages.append(event)


def read_with(reader, path):
    errors = ErrorObserver()
    reader.AddObserver("ErrorEvent", errors)
    reader.GetExecutive().AddObserver("ErrorEvent", errors)
    reader.SetFileName(path)
    reader.Update()
    if errors.messages or reader.GetErrorCode() != 0:
        print(f"read_vtk.py: VTK could not read {path}", file=sys.stderr)
        sys.exit(4)
    return reader.GetOutput()


def bits(v):
    return struct.unpack("<Q", struct.pack("<d", v))[0]


def print_array(kind, arr):
    # "array KIND TUPLES COMPONENTS TYPE NAME", then "value TUPLE COMPONENT repr BITS" for every component; the
    # IEEE bits in hex make NaN payloads and -0.0 comparable too.
    print(f"array {kind} {arr.GetNumberOfTuples()} {arr.GetNumberOfComponents()} {arr.GetDataTypeAsString()} "
          f"{arr.GetName()}")
    for i in range(arr.GetNumberOfTuples()):
        for c in range(arr.GetNumberOfComponents()):
            v = float(arr.GetComponent(i, c))
            print(f"value {i} {c} {v!r} {bits(v):016x}")


def print_common(data):
    fd = data.GetFieldData()
    time = fd.GetArray("TimeValue")
    print("time " + (repr(float(time.GetComponent(0, 0))) if time is not None else "none"))
    for i in range(fd.GetNumberOfArrays()):
        print_array("field", fd.GetArray(i))


def print_image(path):
    # A .pvti (one piece per MPI rank) is read whole, as ParaView reads it: the same lines as its one-file .vti.
    reader = vtk.vtkXMLPImageDataReader() if path.endswith(".pvti") else vtk.vtkXMLImageDataReader()
    img = read_with(reader, path)
    print("type ImageData")
    print("dimensions " + " ".join(str(d) for d in img.GetDimensions()))
    print("extent " + " ".join(str(e) for e in img.GetExtent()))
    print("origin " + " ".join(repr(float(x)) for x in img.GetOrigin()))
    print("spacing " + " ".join(repr(float(x)) for x in img.GetSpacing()))
    print(f"cells {img.GetNumberOfCells()}")
    print(f"points {img.GetNumberOfPoints()}")
    # The centre of every cell as VTK places it, so the test checks which value lands where, not only the order.
    bounds = [0.0] * 6
    for c in range(img.GetNumberOfCells()):
        img.GetCellBounds(c, bounds)
        print(f"centre {c} " + " ".join(repr(0.5 * (bounds[2 * a] + bounds[2 * a + 1])) for a in range(3)))
    print_common(img)
    cd = img.GetCellData()
    for i in range(cd.GetNumberOfArrays()):
        print_array("cell", cd.GetArray(i))


def print_poly(path):
    poly = read_with(vtk.vtkXMLPolyDataReader(), path)
    print("type PolyData")
    print(f"points {poly.GetNumberOfPoints()}")
    print(f"verts {poly.GetNumberOfVerts()}")
    print(f"cells {poly.GetNumberOfCells()}")
    for j in range(poly.GetNumberOfPoints()):
        print("point " + " ".join(repr(float(x)) for x in poly.GetPoint(j)))
    # Each vertex cell must hold exactly its own point, so ParaView draws every particle once.
    verts = poly.GetVerts()
    ids = vtk.vtkIdList()
    verts.InitTraversal()
    while verts.GetNextCell(ids):
        print("vert " + " ".join(str(ids.GetId(k)) for k in range(ids.GetNumberOfIds())))
    print_common(poly)
    pd = poly.GetPointData()
    for i in range(pd.GetNumberOfArrays()):
        print_array("point", pd.GetArray(i))


def print_collection(path):
    # VTK itself has no PVD reader (ParaView's vtkPVDReader is not in python3-vtk9), so the .pvd is parsed with
    # vtkXMLDataParser, the XML parser ParaView's reader is built on, and each DataSet is read with its own reader.
    parser = vtk.vtkXMLDataParser()
    parser.SetFileName(path)
    if not parser.Parse():
        print(f"read_vtk.py: VTK could not parse {path}", file=sys.stderr)
        sys.exit(4)
    root = parser.GetRootElement()
    collection = root.FindNestedElementWithName("Collection")
    if root.GetName() != "VTKFile" or root.GetAttribute("type") != "Collection" or collection is None:
        print(f"read_vtk.py: {path} is not a VTKFile of type Collection", file=sys.stderr)
        sys.exit(4)
    print("type Collection")
    print(f"datasets {collection.GetNumberOfNestedElements()}")
    readers = {".vti": vtk.vtkXMLImageDataReader, ".pvti": vtk.vtkXMLPImageDataReader,
               ".vtp": vtk.vtkXMLPolyDataReader}
    for i in range(collection.GetNumberOfNestedElements()):
        entry = collection.GetNestedElement(i)
        file = entry.GetAttribute("file")
        target = os.path.join(os.path.dirname(path), file)
        data = read_with(readers[os.path.splitext(file)[1]](), target)
        time = data.GetFieldData().GetArray("TimeValue")
        print(f"dataset {entry.GetName()} timestep {repr(float(entry.GetAttribute('timestep')))} file {file} "
              f"reads_as {data.GetClassName()} cells {data.GetNumberOfCells()} "
              f"time {repr(float(time.GetComponent(0, 0))) if time is not None else 'none'}")


def main():
    if len(sys.argv) != 2:
        print("usage: read_vtk.py FILE.vti|FILE.pvti|FILE.vtp|FILE.pvd", file=sys.stderr)
        return 2
    path = sys.argv[1]
    if not os.path.isfile(path):
        print(f"read_vtk.py: no such file {path}", file=sys.stderr)
        return 2
    ext = os.path.splitext(path)[1]
    {".vti": print_image, ".pvti": print_image, ".vtp": print_poly, ".pvd": print_collection}[ext](path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
