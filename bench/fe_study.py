#!/usr/bin/python3
"""The paper's section 7 experiment (Yamakawa, Gentilini, Shimada 2009) on the connecting rod.

Hex-dominant and tet meshes of samples/conrod_linkrod2.stl at several resolutions, each solved
with linear and quadratic elements by CalculiX: pressure on the outer half of the big-end bore
(total load 18 kN = 4047 lbf, the model read as inches, steel E = 30e6 psi, nu = 0.3), the outer
half of the small-end (wrist pin) bore held in all directions. The bores are found by geometry:
the surface patches `hexconform deck --surfaces-json` reports as cylindrical holes with the axis
through the thickness; the larger is the big end.

For each run: nodes, elements, elements per node, maximum displacement, maximum von Mises stress
(nodal, ccx's extrapolation; also the maximum away from the loaded and held bores, where the
support edge makes the stress singular), ccx CPU time (user + system, one thread). Writes CSV and
PNG plots like the paper's Figures 23, 24 (results against nodes, linear / quadratic) and 26 (CPU
time against nodes).

Routes: hex-dominant = `hexconform mesh STL -o M.vtu --size H`; tets = `hexconform mesh STL -o
M.vtu --size H --stop-after tets` (the same pipeline's tetrahedra: same surface, same size field),
or `--tet-route gmsh` (Gmsh remeshes the STL) where the pipeline is not there.

Usage: bench/fe_study.py [--exe build/hexconform] [--out build/fe_study] [--sizes 0.3,0.25,...]
                         [--routes hexdom,tet] [--tet-route hexconform|gmsh] [--docs docs]
"""
import argparse
import csv
import json
import math
import os
import resource
import shutil
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)

LOAD_TOTAL = 4047.0   # lbf (18 kN)
MATERIAL = {"name": "STEEL", "E": 30.0e6, "nu": 0.3, "density": 7.3e-4}


def run(cmd, cwd=None, log=None, env=None):
    """Runs cmd; returns (seconds of CPU of the child, wall seconds). Raises on failure."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.time()
    with open(log, "w") if log else open(os.devnull, "w") as out:
        p = subprocess.run(cmd, cwd=cwd, stdout=out, stderr=subprocess.STDOUT, env=env)
    wall = time.time() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    if p.returncode != 0:
        tail = open(log).read()[-2000:] if log else ""
        raise RuntimeError(f"{' '.join(cmd)} failed with exit {p.returncode}\n{tail}")
    return cpu, wall


def find_bores(surfaces):
    """The big-end and small-end bores: cylindrical holes (good fit) with the largest areas."""
    holes = [s for s in surfaces if s["kind"] == "patch" and "cylinder" in s and s["cylinder"]["hole"]
             and s["cylinder"]["rms"] < 0.25 * s["cylinder"]["radius"] and s["area"] > 0]
    # Group patches of one bore (a bore split by feature edges): same axis line, same radius.
    groups = []
    for s in sorted(holes, key=lambda s: -s["area"]):
        c = s["cylinder"]
        for g in groups:
            gc = g["cyl"]
            d = [c["point"][i] - gc["point"][i] for i in range(3)]
            along = sum(d[i] * gc["axis"][i] for i in range(3))
            off = math.sqrt(max(0.0, sum(x * x for x in d) - along * along))
            para = abs(sum(c["axis"][i] * gc["axis"][i] for i in range(3)))
            if para > 0.99 and off < 0.1 * gc["radius"] and abs(c["radius"] - gc["radius"]) < 0.05 * gc["radius"]:
                g["names"].append(s["name"])
                g["area"] += s["area"]
                break
        else:
            groups.append({"names": [s["name"]], "area": s["area"], "cyl": c})
    groups.sort(key=lambda g: -g["area"])
    if len(groups) < 2:
        raise RuntimeError("could not find two cylindrical bores among the surface patches")
    a, b = groups[0], groups[1]
    big, small = (a, b) if a["cyl"]["radius"] >= b["cyl"]["radius"] else (b, a)
    return big, small


def analysis_for(big, small):
    cb, cs = big["cyl"]["point"], small["cyl"]["point"]
    axis = big["cyl"]["axis"]
    d = [cb[i] - cs[i] for i in range(3)]
    # Rod direction, perpendicular to the bore axis.
    along = sum(d[i] * axis[i] for i in range(3))
    d = [d[i] - along * axis[i] for i in range(3)]
    n = math.sqrt(sum(x * x for x in d))
    d = [x / n for x in d]
    r, h = big["cyl"]["radius"], big["area"] / (2 * math.pi * big["cyl"]["radius"])
    # A uniform pressure on a half cylinder has the resultant p * 2 r h.
    p = LOAD_TOTAL / (2 * r * h)
    return {
        "title": "conrod: pressure on the big-end bore, small end held",
        "material": MATERIAL,
        "surfaces": {
            "LOAD": {"from": big["names"], "half_space": {"point": cb, "normal": d}},
            "HELD": {"from": small["names"], "half_space": {"point": cs, "normal": [-x for x in d]}},
        },
        "fixed": [{"surface": "HELD"}],
        "pressure": [{"surface": "LOAD", "value": p}],
        "output": {"frd": True},
    }, p


def read_nset(deck, name):
    nodes, on = set(), False
    with open(deck) as f:
        for line in f:
            if line.startswith("*"):
                on = line.upper().startswith("*NSET, NSET=" + name.upper()) and line.strip().upper().endswith(name.upper())
                continue
            if on and not line.startswith("**"):
                nodes.update(int(x) for x in line.replace(",", " ").split())
    return nodes


def read_frd(path):
    """Last DISP and STRESS blocks of a ccx .frd: {node: [values]} each."""
    blocks, cur, name = {}, None, None
    with open(path) as f:
        for line in f:
            if line.startswith(" -4"):
                name = line[5:13].strip()
                cur = {}
                blocks[name] = cur
            elif line.startswith(" -1") and cur is not None:
                node = int(line[3:13])
                vals = [float(line[13 + 12 * i:25 + 12 * i]) for i in range((len(line.rstrip("\n")) - 13) // 12)]
                cur[node] = vals
            elif line.startswith(" -3"):
                cur = None
    return blocks.get("DISP", {}), blocks.get("STRESS", {})


def quality(exe, mesh):
    """Hex volume ratio and the worst scaled Jacobian of a linear mesh (`hexconform quality --json`)."""
    p = subprocess.run([exe, "quality", mesh, "--json"], capture_output=True, text=True)
    if p.returncode != 0:
        return {"hex_volume_ratio": float("nan"), "min_scaled_jacobian": float("nan")}
    fam = json.loads(p.stdout)["families"]
    sj = [f["min_scaled_jacobian"] for f in fam.values() if f.get("count") and f.get("min_scaled_jacobian") is not None]
    return {"hex_volume_ratio": fam.get("hex", {}).get("volume_ratio", 0.0), "min_scaled_jacobian": min(sj)}


def stl_volume(path):
    """Enclosed volume of a binary or ASCII STL (divergence theorem)."""
    import numpy as np
    data = open(path, "rb").read()
    n = int.from_bytes(data[80:84], "little") if len(data) >= 84 else 0
    if len(data) == 84 + 50 * n:
        rec = np.frombuffer(data[84:], dtype=np.dtype([("n", "<3f4"), ("v", "<9f4"), ("a", "<u2")]))
        tri = rec["v"].astype(float).reshape(-1, 3, 3)
    else:
        v = [list(map(float, l.split()[1:4])) for l in data.decode().splitlines() if l.strip().startswith("vertex")]
        tri = np.array(v).reshape(-1, 3, 3)
    return float(np.einsum("ij,ij->i", tri[:, 0], np.cross(tri[:, 1], tri[:, 2])).sum() / 6)


def mesh_volume(path):
    """Volume of a linear tet / prism / hex mesh (meshio), each element split into tets."""
    import meshio
    import numpy as np
    m = meshio.read(path)
    p = m.points[:, :3]
    splits = {"tetra": [(0, 1, 2, 3)], "wedge": [(0, 1, 2, 3), (1, 2, 3, 4), (2, 3, 4, 5)],
              "hexahedron": [(0, 1, 3, 4), (1, 2, 3, 6), (1, 4, 5, 6), (3, 4, 6, 7), (1, 3, 4, 6)]}
    vol = 0.0
    for block in m.cells:
        for a, b, c, d in splits.get(block.type, []):
            e = block.data
            vol += np.einsum("ij,ij->i", p[e[:, b]] - p[e[:, a]], np.cross(p[e[:, c]] - p[e[:, a]], p[e[:, d]] - p[e[:, a]])).sum() / 6
    return float(vol)


def von_mises(s):
    sxx, syy, szz, sxy, syz, szx = s[:6]
    return math.sqrt(0.5 * ((sxx - syy) ** 2 + (syy - szz) ** 2 + (szz - sxx) ** 2) + 3 * (sxy ** 2 + syz ** 2 + szx ** 2))


def solve(exe, mesh, stl, order, work, tag):
    os.makedirs(work, exist_ok=True)
    probe = os.path.join(work, f"{tag}_probe.inp")
    sj = os.path.join(work, f"{tag}_surfaces.json")
    run([exe, "deck", mesh, "-o", probe, "--surface", stl, "--surfaces-json", sj], log=os.path.join(work, f"{tag}_probe.log"))
    surfaces = json.load(open(sj))["surfaces"]
    os.remove(probe)
    big, small = find_bores(surfaces)
    analysis, p = analysis_for(big, small)
    aj = os.path.join(work, f"{tag}_analysis.json")
    json.dump(analysis, open(aj, "w"), indent=1)
    job = f"{tag}_o{order}"
    deck = os.path.join(work, job + ".inp")
    run([exe, "deck", mesh, "-o", deck, "--surface", stl, "--order", str(order), "--analysis", aj],
        log=os.path.join(work, job + "_deck.log"))
    env = dict(os.environ, OMP_NUM_THREADS="1", CCX_NPROC_EQUATION_SOLVER="1")
    cpu, wall = run(["ccx", "-i", job], cwd=work, log=os.path.join(work, job + ".log"), env=env)
    log = open(os.path.join(work, job + ".log")).read()
    # ccx exits 0 after most errors: any line naming an error, warning, Jacobian or distortion counts.
    problems = [l for l in log.splitlines() if any(w in l.lower() for w in ("error", "warning", "jacobian", "distorted"))]
    disp, stress = read_frd(os.path.join(work, job + ".frd"))
    # "deck: N nodes, E elements (...)" as hexconform deck prints it.
    line = [l for l in open(os.path.join(work, job + "_deck.log")) if l.startswith("deck: ")][0]
    head = line.split()
    nodes, elements = int(head[1]), int(head[3])
    counts = {}  # "(1256 C3D20, 1984 C3D15, 10168 C3D10)"
    for part in line[line.index("(") + 1:line.rindex(")")].split(","):
        n, t = part.split()
        counts[t] = int(n)
    skip = read_nset(deck, "LOAD") | read_nset(deck, "HELD")
    umax = max(math.sqrt(sum(x * x for x in v[:3])) for v in disp.values())
    vm = {k: von_mises(v) for k, v in stress.items()}
    smax = max(vm.values())
    smax_away = max(v for k, v in vm.items() if k not in skip)
    os.remove(deck)  # decks of the finest meshes are large; the analysis JSON and logs stay
    return {"nodes": nodes, "elements": elements, "hexes": counts.get("C3D8", 0) + counts.get("C3D20", 0),
            "prisms": counts.get("C3D6", 0) + counts.get("C3D15", 0), "tets": counts.get("C3D4", 0) + counts.get("C3D10", 0), "elements_per_node": elements / nodes, "max_displacement": umax,
            "max_von_mises": smax, "max_von_mises_away": smax_away, "ccx_cpu_s": cpu, "ccx_wall_s": wall,
            "pressure": p, "load_patches": "+".join(big["names"]), "held_patches": "+".join(small["names"]),
            "ccx_problems": len(problems)}


def mesh_hexconform(exe, stl, size, out, stop_after, log):
    cmd = [exe, "mesh", stl, "-o", out, "--size", str(size)]
    if stop_after:
        cmd += ["--stop-after", stop_after]
    cpu, wall = run(cmd, log=log)
    return wall


def mesh_gmsh(stl, size, out, log):
    """Gmsh tets (its surface remeshed from the STL). Debian's Gmsh 4.8 fails now and then with
    "overlapping facets" on the reparametrised STL surfaces; the size is then nudged by a few
    percent (the mesh differs, the resolution hardly). Returns (wall seconds, size used)."""
    geo = out + ".geo"
    wall = 0.0
    for k, h in enumerate([size, size * 0.97, size * 1.03, size * 0.94, size * 1.06]):
        with open(geo, "w") as f:
            f.write(f'Merge "{os.path.abspath(stl)}";\nClassifySurfaces{{40*Pi/180, 1, 1, Pi}};\nCreateGeometry;\n'
                    f'Surface Loop(1) = Surface{{:}};\nVolume(1) = {{1}};\nMesh.MeshSizeMax = {h};\n'
                    f'Mesh.MeshSizeMin = {h / 4};\nMesh.Algorithm3D = 1;\n')
        try:
            cpu, w = run(["gmsh", "-3", geo, "-o", out, "-format", "msh41", "-nt", "1"], log=log)
        except RuntimeError:
            continue
        wall += w
        if "No elements in volume" not in open(log).read() and os.path.exists(out):
            return wall, h
        print(f"gmsh failed at size {h:g}, retrying", file=sys.stderr)
    raise RuntimeError(f"gmsh failed at size {size:g} and four nudged sizes (see {log})")


def plot(rows, outdir):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    styles = {"hexdom": ("tab:red", "o", "hex-dominant"), "tet": ("tab:blue", "s", "tet")}
    files = []
    for order, fig_name, title in ((1, "fe_study_linear.png", "linear elements (paper Fig. 23)"),
                                   (2, "fe_study_quadratic.png", "quadratic elements (paper Fig. 24)")):
        fig, ax = plt.subplots(1, 2, figsize=(11, 4.2))
        for route, (col, mk, label) in styles.items():
            rr = sorted([r for r in rows if r["route"] == route and r["order"] == order], key=lambda r: r["nodes"])
            if not rr:
                continue
            x = [r["nodes"] for r in rr]
            ax[0].plot(x, [r["max_displacement"] for r in rr], marker=mk, color=col, label=label)
            ax[1].plot(x, [r["max_von_mises"] for r in rr], marker=mk, color=col, label=label + " (max)")
            ax[1].plot(x, [r["max_von_mises_away"] for r in rr], marker=mk, color=col, ls="--", mfc="none",
                       label=label + " (away from bores)")
        ax[0].set_title("maximum displacement")
        ax[0].set_ylabel("in")
        ax[1].set_title("maximum von Mises stress")
        ax[1].set_ylabel("psi")
        for a in ax:
            a.set_xlabel("nodes")
            a.grid(alpha=0.3)
            a.legend(fontsize=8)
        fig.suptitle("Connecting rod, " + title)
        fig.tight_layout()
        path = os.path.join(outdir, fig_name)
        fig.savefig(path, dpi=110)
        plt.close(fig)
        files.append(path)
    fig, ax = plt.subplots(figsize=(6, 4.2))
    for route, (col, mk, label) in styles.items():
        for order, ls in ((1, "--"), (2, "-")):
            rr = sorted([r for r in rows if r["route"] == route and r["order"] == order], key=lambda r: r["nodes"])
            if rr:
                ax.plot([r["nodes"] for r in rr], [r["ccx_cpu_s"] for r in rr], marker=mk, color=col, ls=ls,
                        label=f"{label}, {'linear' if order == 1 else 'quadratic'}")
    ax.set_xlabel("nodes")
    ax.set_ylabel("CalculiX CPU time (s, one thread)")
    ax.set_title("Connecting rod: solver CPU time (paper Fig. 26)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    path = os.path.join(outdir, "fe_study_cpu.png")
    fig.savefig(path, dpi=110)
    plt.close(fig)
    files.append(path)
    return files


def plot_only(a):
    rows = []
    for path in a.plot_only:
        with open(path) as f:
            for r in csv.DictReader(f):
                for k in ("order", "nodes", "elements", "hexes", "prisms", "tets", "ccx_problems"):
                    if k in r:
                        r[k] = int(r[k])
                for k in ("size", "elements_per_node", "max_displacement", "max_von_mises", "max_von_mises_away",
                          "ccx_cpu_s", "ccx_wall_s", "mesh_wall_s", "volume_error", "hex_volume_ratio",
                          "min_scaled_jacobian", "pressure"):
                    if k in r:
                        r[k] = float(r[k])
                rows.append(r)
    os.makedirs(a.out, exist_ok=True)
    csv_path = os.path.join(a.out, "fe_study.csv")
    with open(csv_path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
        w.writeheader()
        w.writerows(rows)
    pngs = plot(rows, a.out)
    print("wrote", csv_path, *pngs)
    if a.docs:
        os.makedirs(a.docs, exist_ok=True)
        for p in pngs + [csv_path]:
            shutil.copy(p, a.docs)
    return 0


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--exe", default=os.path.join(ROOT, "build", "hexconform"))
    ap.add_argument("--mesh-exe", default=None,
                    help="the hexconform that runs `mesh` (default: --exe), e.g. a build of the mesher branch")
    ap.add_argument("--stl", default=os.path.join(ROOT, "samples", "conrod_linkrod2.stl"))
    ap.add_argument("--out", default=os.path.join(ROOT, "build", "fe_study"))
    ap.add_argument("--sizes", default="0.17,0.14,0.12,0.11,0.09,0.1",
                    help="hex-dominant mesh sizes H (model units), coarse to fine")
    ap.add_argument("--tet-sizes", default="0.2,0.15,0.115,0.09,0.072,0.065",
                    help="tet mesh sizes (Gmsh's MeshSizeMax, or H of --tet-route hexconform): chosen so that the "
                         "node counts span those of the hex-dominant meshes")
    ap.add_argument("--routes", default="hexdom,tet")
    ap.add_argument("--tet-route", default="gmsh", choices=["hexconform", "gmsh"],
                    help="gmsh: Gmsh's tets (default); hexconform: the tets of our own pipeline (`mesh --stop-after "
                         "tets`, TetGen with the recombination lattice inserted, edge 2H)")
    ap.add_argument("--orders", default="1,2")
    ap.add_argument("--docs", default=None, help="also copy the PNGs and CSV here (e.g. docs)")
    ap.add_argument("--plot-only", nargs="+", metavar="CSV",
                    help="no runs: merge these CSVs (e.g. of separate route runs) into --out and plot them")
    a = ap.parse_args()
    if a.plot_only:
        return plot_only(a)
    sizes = {"hexdom": [float(s) for s in a.sizes.split(",")], "tet": [float(s) for s in a.tet_sizes.split(",")]}
    routes = a.routes.split(",")
    orders = [int(o) for o in a.orders.split(",")]
    os.makedirs(a.out, exist_ok=True)
    mesh_exe = a.mesh_exe or a.exe
    helptext = subprocess.run([mesh_exe, "--help"], capture_output=True, text=True).stdout
    if "\n  mesh " not in helptext:
        need = [r for r in routes if r == "hexdom" or (r == "tet" and a.tet_route == "hexconform")]
        if need:
            print(f"{mesh_exe} has no `mesh` subcommand (the mesher is not built in): routes {need} cannot run;"
                  " use --routes tet --tet-route gmsh for the tet meshes alone", file=sys.stderr)
            routes = [r for r in routes if r not in need]
            if not routes:
                return 2
    rows = []
    csv_path = os.path.join(a.out, "fe_study.csv")
    fields = ["route", "order", "size", "nodes", "elements", "hexes", "prisms", "tets", "elements_per_node", "max_displacement", "max_von_mises",
              "max_von_mises_away", "ccx_cpu_s", "ccx_wall_s", "mesh_wall_s", "volume_error", "hex_volume_ratio", "min_scaled_jacobian", "pressure", "load_patches",
              "held_patches", "ccx_problems"]
    t_start = time.time()
    stl_vol = stl_volume(a.stl)
    for route in routes:
        for size in sizes[route]:
            tag = f"{route}_h{size:g}"
            mesh = os.path.join(a.out, tag + ".vtu" if not (route == "tet" and a.tet_route == "gmsh") else tag + ".msh")
            log = os.path.join(a.out, tag + "_mesh.log")
            try:
                used = size
                if route == "hexdom":
                    mw = mesh_hexconform(mesh_exe, a.stl, size, mesh, None, log)
                elif a.tet_route == "gmsh":
                    mw, used = mesh_gmsh(a.stl, size, mesh, log)
                else:
                    mw = mesh_hexconform(mesh_exe, a.stl, size, mesh, "tets", log)
            except RuntimeError as e:
                print(f"{tag}: meshing failed: {e}", file=sys.stderr)
                continue
            # Mesh quality (hex volume share as in the paper's Table 2, worst scaled Jacobian).
            q = quality(a.exe, mesh)
            # The mesh's volume against the STL's: how faithful the geometry is (a stiffness at stake).
            try:
                volume_error = mesh_volume(mesh) / stl_vol - 1
            except Exception as e:  # meshio missing or cannot read the file: the column stays empty
                print(f"{tag}: no volume ({e})", file=sys.stderr)
                volume_error = float("nan")
            for order in orders:
                try:
                    r = solve(a.exe, mesh, a.stl, order, a.out, tag)
                except (RuntimeError, ValueError) as e:
                    print(f"{tag} order {order}: failed: {e}", file=sys.stderr)
                    continue
                r.update(route=route, order=order, size=used, mesh_wall_s=mw, volume_error=volume_error, **q)
                rows.append(r)
                print(f"{tag:>14} order {order}: {r['nodes']:>7} nodes {r['elements']:>7} elements "
                      f"({r['elements_per_node']:.2f}/node)  u_max {r['max_displacement']:.5g}  "
                      f"vM_max {r['max_von_mises']:.5g} (away {r['max_von_mises_away']:.5g})  "
                      f"ccx {r['ccx_cpu_s']:.1f} s CPU  [{time.time() - t_start:.0f} s]", flush=True)
                with open(csv_path, "w", newline="") as f:
                    w = csv.DictWriter(f, fieldnames=fields, extrasaction="ignore")
                    w.writeheader()
                    w.writerows(rows)
    if not rows:
        print("no run succeeded", file=sys.stderr)
        return 1
    pngs = plot(rows, a.out)
    print("wrote", csv_path, *pngs)
    if a.docs:
        os.makedirs(a.docs, exist_ok=True)
        for p in pngs + [csv_path]:
            shutil.copy(p, a.docs)
    bad = sum(r["ccx_problems"] for r in rows)
    if bad:
        print(f"ccx reported {bad} errors/warnings: see the .log files in {a.out}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
