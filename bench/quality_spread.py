#!/usr/bin/env python3
"""Quality spread: how far the per-type minimum scaled Jacobian of the output moves when the size
moves by a hair. Runs `hexconform mesh` on every sample at the default size and at half of it,
each at H * (1 + j) for every jitter j (default 0, +1e-9, -1e-9: the same mesh to any user), and
prints one row per run (minimum scaled Jacobian hex/prism/tet, * where every type reaches 0.2)
and, per jitter, how many runs reach 0.2 for every type.

The pipeline's later stages (node moves, flips, the retries' choices) follow paths that a change
in the last digits of H redirects, so one sweep's count is one draw: this gives the spread.

Usage: bench/quality_spread.py [--exe build/hexconform] [--samples samples] [--only NAME ...]
                               [--jitters 0,1e-9,-1e-9] [--json OUT.json]
"""
import argparse
import json
import os
import sys
import tempfile

from hexdom_sweep import MECHANICAL, ORGANIC, ROOT, run

TARGET = 0.2


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--exe", default=os.path.join(ROOT, "build", "hexconform"))
    ap.add_argument("--samples", default=os.path.join(ROOT, "samples"))
    ap.add_argument("--only", nargs="*", default=None)
    ap.add_argument("--jitters", default="0,1e-9,-1e-9")
    ap.add_argument("--json", default=None, help="also write all rows as JSON")
    a = ap.parse_args()
    names = a.only or (MECHANICAL + ORGANIC)
    jitters = [float(j) for j in a.jitters.split(",")]
    tmp = tempfile.mkdtemp(prefix="quality_spread_")
    rows, failed = [], False
    passes = {j: 0 for j in jitters}
    print(f"{'sample':18} {'size':>7} " + " ".join(f"{'j=' + format(j, 'g'):>20}" for j in jitters))
    for name in names:
        stl = os.path.join(a.samples, name + ".stl")
        _, _, rep0, _ = run(a.exe, stl, os.path.join(tmp, "h.vtu"), os.path.join(tmp, "h.json"), None, "tets")
        if rep0 is None:
            print(f"{name:18} no default size (the tets run failed)")
            failed = True
            continue
        for which, factor in (("default", 1.0), ("half", 0.5)):
            cells = []
            for j in jitters:
                size = rep0["size"] * factor * (1 + j)
                rc, err, rep, _ = run(a.exe, stl, os.path.join(tmp, "m.vtu"), os.path.join(tmp, "m.json"), size, None)
                row = {"sample": name, "size": which, "jitter": j, "H": size, "rc": rc}
                if rc != 0 or rep is None or "quality" not in rep:
                    row["error"] = err[0]
                    failed = True
                    cells.append(f"{'rc ' + str(rc):>20}")
                else:
                    fam = rep["quality"]["families"]
                    sj = [fam[k]["min_scaled_jacobian"] if fam.get(k, {}).get("count", 0) else None for k in ("hex", "prism", "tet")]
                    ok = all(v is None or v >= TARGET for v in sj)
                    passes[j] += ok
                    row["min_sj"], row["reaches_target"] = sj, ok
                    cells.append(f"{('*' if ok else ' ') + '/'.join('-' if v is None else f'{v:.3f}' for v in sj):>20}")
                rows.append(row)
            print(f"{name:18} {which:>7} " + " ".join(cells), flush=True)
    runs = 2 * len(names)
    print(f"{'every type >= 0.2':26} " + " ".join(f"{f'{passes[j]} of {runs}':>20}" for j in jitters))
    if a.json:
        with open(a.json, "w") as f:
            json.dump(rows, f, indent=1)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
