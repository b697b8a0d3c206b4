#!/usr/bin/env python3
"""Opens every VTK file grainfield wrote into a folder with VTK's own readers and checks the
arrays listed in a manifest.

Usage: check_vtk.py DIR MANIFEST

MANIFEST has one line per expected array, tab separated:
    file  location(point|cell|field|points)  array  components  tuples  k=v;k=v;...
where k is a flat index (tuple * components + component) and v the expected value.

Every .vti/.vts/.vtu file in DIR must open without a VTK error; every .pvd must list files
that exist and open. Exit status 0 when everything matches; 1 with a list of failures.
Needs the `vtk` package from PyPI (pip install vtk).
"""
import math
import os
import sys
import xml.etree.ElementTree as ET

import vtk


class ErrorObserver:
    def __init__(self):
        self.messages = []

    def __call__(self, obj, event):
        self.messages.append(event)


READERS = {
    ".vti": vtk.vtkXMLImageDataReader,
    ".vts": vtk.vtkXMLStructuredGridReader,
    ".vtu": vtk.vtkXMLUnstructuredGridReader,
}


def read(path, failures):
    ext = os.path.splitext(path)[1]
    reader = READERS[ext]()
    obs = ErrorObserver()
    reader.AddObserver("ErrorEvent", obs)
    reader.GetExecutive().AddObserver("ErrorEvent", obs)
    reader.SetFileName(path)
    reader.Update()
    out = reader.GetOutput()
    if obs.messages or out is None or out.GetNumberOfPoints() == 0:
        failures.append(f"{path}: VTK could not read it ({obs.messages})")
        return None
    return out


def main():
    folder, manifest = sys.argv[1], sys.argv[2]
    failures = []
    datasets = {}
    for name in sorted(os.listdir(folder)):
        path = os.path.join(folder, name)
        ext = os.path.splitext(name)[1]
        if ext in READERS:
            datasets[name] = read(path, failures)
        elif ext == ".pvd":
            root = ET.parse(path).getroot()
            if root.get("type") != "Collection":
                failures.append(f"{name}: not a Collection")
            entries = root.findall("./Collection/DataSet")
            if not entries:
                failures.append(f"{name}: no DataSet")
            for ds in entries:
                float(ds.get("timestep"))
                target = os.path.join(folder, ds.get("file"))
                if not os.path.isfile(target):
                    failures.append(f"{name}: lists missing file {ds.get('file')}")
    checked = 0
    with open(manifest) as f:
        for line in f:
            line = line.rstrip("\n")
            if not line:
                continue
            fname, location, array, ncomp, ntup, samples = line.split("\t")
            ncomp, ntup = int(ncomp), int(ntup)
            data = datasets.get(fname)
            if data is None:
                failures.append(f"{fname}: not read")
                continue
            if location == "points":
                arr = data.GetPoints().GetData()
            else:
                attrs = {"point": data.GetPointData(), "cell": data.GetCellData(), "field": data.GetFieldData()}[location]
                arr = attrs.GetAbstractArray(array)
            if arr is None:
                failures.append(f"{fname}: no {location} array '{array}'")
                continue
            if arr.GetNumberOfComponents() != ncomp or arr.GetNumberOfTuples() != ntup:
                failures.append(
                    f"{fname} {array}: {arr.GetNumberOfTuples()} x {arr.GetNumberOfComponents()}, expected {ntup} x {ncomp}"
                )
                continue
            for kv in filter(None, samples.split(";")):
                k, v = kv.split("=")
                k, v = int(k), float(v)
                got = arr.GetComponent(k // ncomp, k % ncomp)
                if not math.isclose(got, v, rel_tol=0, abs_tol=0):
                    failures.append(f"{fname} {array}[{k}] = {got}, expected {v}")
            checked += 1
    if failures:
        print("\n".join(failures))
        sys.exit(1)
    print(f"check_vtk.py: VTK {vtk.vtkVersion.GetVTKVersion()} read {len(datasets)} files, {checked} arrays as expected")


if __name__ == "__main__":
    main()
