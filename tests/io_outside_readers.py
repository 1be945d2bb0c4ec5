#!/usr/bin/env python3
"""Outside reader check: meshio (Debian python3-meshio) reads the .msh, .vtu, .vtk and .inp files
that test_io's OutsideReaders.WriteFiles wrote, and must find the same points and cells in each;
then meshio writes the mesh as .vtu (ASCII, binary, zlib-compressed), MSH 2.2 and Medit, and `hexconform info --json` must read
those back with every element.

meshio converts every format to its own node order (VTK's, with Gmsh's wedge), so equal cells
across the four files cross-check our Gmsh and VTK permutations against an independent
implementation; the geometric checks (positive corner triple products, mid-edge nodes on edge
midpoints, in meshio/VTK order) check the orientation.
Usage: io_outside_readers.py DIR HEXCONFORM_EXE
"""
import json
import os
import subprocess
import sys
import numpy as np
import meshio
import meshio._mesh

# meshio 5.0.0 (Debian bookworm) lacks wedge15 in this table and raises KeyError on any file
# holding one; later meshio versions have it.
meshio._mesh.topological_dimension.setdefault("wedge15", 3)

d = sys.argv[1]
# The test mesh (tests/io_test_mesh.h): two elements of each type, no shared nodes.
per_type_nodes = {"tetra": 4, "pyramid": 5, "wedge": 6, "hexahedron": 8, "tetra10": 10, "wedge15": 15, "hexahedron20": 20}
expected = {
    ".msh": list(per_type_nodes),
    ".vtu": list(per_type_nodes),
    ".vtk": list(per_type_nodes),
    ".inp": [t for t in per_type_nodes if t != "pyramid"],
    ".mesh": ["tetra", "pyramid", "wedge", "hexahedron"],
}
# Corner triples (corner, three neighbours) whose triple product is positive, in meshio order.
corner = {
    "tetra": (0, 1, 2, 3), "tetra10": (0, 1, 2, 3),
    "hexahedron": (0, 1, 3, 4), "hexahedron20": (0, 1, 3, 4),
    "wedge": (0, 1, 2, 3), "wedge15": (0, 1, 2, 3),
    "pyramid": (0, 1, 3, 4),
}
edges = {
    "tetra10": [(0, 1), (1, 2), (2, 0), (0, 3), (1, 3), (2, 3)],
    "hexahedron20": [(0, 1), (1, 2), (2, 3), (3, 0), (4, 5), (5, 6), (6, 7), (7, 4), (0, 4), (1, 5), (2, 6), (3, 7)],
    "wedge15": [(0, 1), (1, 2), (2, 0), (3, 4), (4, 5), (5, 3), (0, 3), (1, 4), (2, 5)],
}
failures = []
cells_by_file = {}
for ext, types in expected.items():
    path = os.path.join(d, "every_type" + ext)
    m = meshio.read(path)
    npts = sum(2 * per_type_nodes[t] for t in types)
    if len(m.points) != npts:
        failures.append(f"{path}: {len(m.points)} points, expected {npts}")
    got = {}
    for block in m.cells:
        got.setdefault(block.type, []).append(block.data)
    got = {t: np.concatenate(v) for t, v in got.items()}
    if sorted(got) != sorted(types):
        failures.append(f"{path}: cell types {sorted(got)}, expected {sorted(types)}")
    for t in types:
        c = got.get(t)
        if c is None:
            continue
        if c.shape != (2, per_type_nodes[t]):
            failures.append(f"{path}: {t} cells have shape {c.shape}, expected (2, {per_type_nodes[t]})")
            continue
        for e in c:
            p = m.points[e]
            a, b, cc, dd = corner[t]
            vol = np.dot(np.cross(p[b] - p[a], p[cc] - p[a]), p[dd] - p[a])
            if not vol > 0:
                failures.append(f"{path}: a {t} cell is inverted in meshio's order (triple product {vol})")
            if t in edges:
                ncorner = per_type_nodes[t] - len(edges[t])
                for k, (i, j) in enumerate(edges[t]):
                    if np.linalg.norm(p[ncorner + k] - 0.5 * (p[i] + p[j])) > 1e-9:
                        failures.append(f"{path}: {t} node {ncorner + k} is not the midpoint of edge {i}-{j}")
                        break
    cells_by_file[ext] = {t: m.points[c] for t, c in got.items()}
    print(f"{path}: {len(m.points)} points, " + ", ".join(f"{t} {len(v)}" for t, v in sorted(got.items())))

# The same cells, node by node, through the three readers of the same mesh (the .inp holds a
# mesh without pyramids, the .mesh one without quadratic elements: both checked by the geometric
# tests above).
for t in per_type_nodes:
    ref = cells_by_file[".vtu"].get(t)
    for ext in (".msh", ".vtk"):
        c = cells_by_file[ext].get(t)
        if c is not None and ref is not None and not np.allclose(c, ref, rtol=0, atol=1e-12):
            failures.append(f"every_type{ext}: {t} cells differ from the .vtu's in meshio's order")

# Files meshio writes, read by us (in a folder of their own: other tests watch DIR).
out_dir = os.path.join(os.path.dirname(os.path.abspath(d)), "meshio_written")
os.makedirs(out_dir, exist_ok=True)
ours = {"tetra": "tet4", "pyramid": "pyramid5", "wedge": "prism6", "hexahedron": "hex8",
        "tetra10": "tet10", "wedge15": "prism15", "hexahedron20": "hex20"}
m = meshio.read(os.path.join(d, "every_type.vtu"))
linear = meshio.Mesh(m.points, [c for c in m.cells if c.type in ("tetra", "pyramid", "wedge", "hexahedron")])
for name, mesh, kw in [("meshio_ascii.vtu", m, dict(binary=False)),
                       ("meshio_binary_zlib.vtu", m, dict(binary=True)),
                       ("meshio_binary.vtu", m, dict(binary=True, compression=None)),
                       ("meshio_22.msh", m, dict(file_format="gmsh22", binary=False)),
                       ("meshio.mesh", linear, {})]:
    path = os.path.join(out_dir, name)
    meshio.write(path, mesh, **kw)
    run = subprocess.run([sys.argv[2], "info", path, "--json"], capture_output=True, text=True)
    if run.returncode != 0:
        failures.append(f"hexconform info {name}: exit {run.returncode}: {run.stderr.strip()}")
        continue
    j = json.loads(run.stdout)
    want = {ours[c.type]: len(c.data) for c in mesh.cells}
    if j["elements_by_type"] != want or j["nodes"] != len(mesh.points) or j["inverted_elements"] != 0:
        failures.append(f"hexconform info {name}: {j['nodes']} nodes, {j['elements_by_type']}, "
                        f"{j['inverted_elements']} inverted; meshio wrote {len(mesh.points)} nodes, {want}")
    else:
        print(f"hexconform reads meshio's {name}: {j['nodes']} nodes, {j['elements']} elements, none inverted")

if failures:
    print("\n".join(failures), file=sys.stderr)
    sys.exit(1)
print("meshio reads every file with the expected cells and orientation")
