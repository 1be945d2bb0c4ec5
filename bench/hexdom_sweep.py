#!/usr/bin/env python3
"""Hex-dominant sweep: runs `hexconform mesh` on every sample at the default size and at half of
it, once with --stop-after hexdom and once to the conformal output, each with --report, and
prints one row per sample and size:

  hexdom hex/prism/tet volume %, conformal hex/prism/tet volume %, conformal elements, nodes,
  elements per node, minimum scaled Jacobian per type (conformal), conversion retries, time.

Usage: bench/hexdom_sweep.py [--exe build/hexconform] [--samples samples] [--only NAME ...]
                             [--sizes default,half] [--hexdom-only] [--json OUT.json]
Exit code 1 when a run fails (the row says which), so it can gate a change.
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
MECHANICAL = ["pillow_block_prt2", "conrod_linkrod2", "coupling", "housing_t13", "fandisk"]
ORGANIC = ["femur", "hip_bone", "aortic_arch", "elephant"]


def run(exe, stl, out, report, size, stop):
    cmd = [exe, "mesh", stl, "-o", out, "--report", report, "--quiet"]
    if size:
        cmd += ["--size", repr(size)]
    if stop:
        cmd += ["--stop-after", stop]
    t0 = time.monotonic()
    p = subprocess.run(cmd, capture_output=True, text=True)
    dt = time.monotonic() - t0
    rep = None
    if os.path.exists(report):
        with open(report) as f:
            rep = json.load(f)
    return p.returncode, (p.stderr or p.stdout).strip().splitlines()[-1:] or [""], rep, dt


def ratios(vr):
    return [100 * vr.get(k, 0.0) for k in ("hex", "prism", "tet")]


def recombine_stats(rep):
    # The last recombination is the one written (a retry replaces the first).
    stages = [s for s in rep.get("stages", []) if s["name"].startswith("recombine")]
    return stages[-1]["stats"] if stages else None


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--exe", default=os.path.join(ROOT, "build", "hexconform"))
    ap.add_argument("--samples", default=os.path.join(ROOT, "samples"))
    ap.add_argument("--only", nargs="*", default=None)
    ap.add_argument("--sizes", default="default,half")
    ap.add_argument("--hexdom-only", action="store_true", help="skip the conformal runs")
    ap.add_argument("--json", default=None, help="also write all rows as JSON")
    a = ap.parse_args()
    names = a.only or (MECHANICAL + ORGANIC)
    sizes = a.sizes.split(",")
    tmp = tempfile.mkdtemp(prefix="hexdom_sweep_")
    rows, failed = [], False
    hdr = (f"{'sample':18} {'size':>7} {'H':>9} | {'hexdom hex/pri/tet %':>20} | {'conf hex/pri/tet %':>20} | "
           f"{'elements':>8} {'nodes':>7} {'e/n':>5} | {'minSJ hex/pri/tet':>17} | {'retry':>5} {'time s':>6}")
    print(hdr)
    print("-" * len(hdr))
    for name in names:
        stl = os.path.join(a.samples, name + ".stl")
        H = None
        for which in sizes:
            size = None if which == "default" else None
            if which == "half":
                if H is None:  # the default size comes from a default run's report
                    _, _, rep0, _ = run(a.exe, stl, os.path.join(tmp, "h.vtu"), os.path.join(tmp, "h.json"), None, "tets")
                    H = rep0["size"] if rep0 else None
                size = H / 2 if H else None
            row = {"sample": name, "size": which}
            rc, err, rep, dt = run(a.exe, stl, os.path.join(tmp, "hd.vtu"), os.path.join(tmp, "hd.json"), size, "hexdom")
            if rc != 0 or rep is None:
                row["error"] = f"hexdom run failed ({rc}): {err[0]}"
            else:
                if which == "default":
                    H = rep["size"]
                row["H"] = rep["size"]
                rs = recombine_stats(rep)
                row["hexdom"] = ratios(rs["mesh"]["volume_ratio"])
                row["hexdom_counts"] = [rs["hexes"], rs["prisms"], rs["tets"]]
                row["hexdom_time"] = dt
            if not a.hexdom_only and "error" not in row:
                rc, err, rep, dt = run(a.exe, stl, os.path.join(tmp, "c.vtu"), os.path.join(tmp, "c.json"), size, None)
                if rc != 0 or rep is None:
                    row["error"] = f"conformal run failed ({rc}): {err[0]}"
                else:
                    fam = rep["quality"]["families"]
                    row["conformal"] = [100 * fam[k]["volume_ratio"] for k in ("hex", "prism", "tet")]
                    row["elements"] = rep["check"]["elements"]
                    row["nodes"] = rep["check"]["nodes"]
                    row["min_sj"] = [fam[k]["min_scaled_jacobian"] for k in ("hex", "prism", "tet")]
                    row["retries"] = len(rep.get("retries", []))
                    row["passed"] = rep["check"]["passed"]
                    row["time"] = dt
            rows.append(row)
            if "error" in row:
                failed = True
                print(f"{name:18} {which:>7} {'':>9} | {row['error']}")
                continue
            hd = "/".join(f"{v:.0f}" for v in row["hexdom"])
            if "conformal" in row:
                cf = "/".join(f"{v:.0f}" for v in row["conformal"])
                sj = "/".join("-" if v is None else f"{v:.2f}" for v in row["min_sj"])
                en = row["elements"] / max(row["nodes"], 1)
                tail = (f"{cf:>20} | {row['elements']:>8} {row['nodes']:>7} {en:>5.2f} | {sj:>17} | "
                        f"{row['retries']:>5} {row['time']:>6.1f}")
                if not row["passed"]:
                    tail += "  CHECK FAILED"
                    failed = True
            else:
                tail = f"{'':>20} | {'':>8} {'':>7} {'':>5} | {'':>17} | {'':>5} {row['hexdom_time']:>6.1f}"
            print(f"{name:18} {which:>7} {row['H']:>9.4g} | {hd:>20} | {tail}", flush=True)
    if a.json:
        with open(a.json, "w") as f:
            json.dump(rows, f, indent=1)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
