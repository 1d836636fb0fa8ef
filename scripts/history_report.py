#!/usr/bin/python3
"""Bed height and particle Reynolds numbers against time from a run's history.csv.

    scripts/history_report.py RUN_DIR DIAMETER NU [--out CSV]

Per output time: the bed's bottom and top (lowest and highest particle centre, ± d/2), the mean
centre height, the largest particle Reynolds number |V| d / ν and the particles' mean one (the
seed's "averaged particle Reynolds number"). Prints the maxima over the run. Columns are found by
name (time, id, z or y for the vertical, vx, vy[, vz]); the vertical is z in 3D, y in 2D.
Written to RUN_DIR/bed.csv unless --out is given (through a temporary file and a rename).
"""
import csv, math, os, sys


def main(argv):
    if len(argv) < 4:
        sys.exit(__doc__)
    run, d, nu = argv[1], float(argv[2]), float(argv[3])
    out = argv[argv.index("--out") + 1] if "--out" in argv else os.path.join(run, "bed.csv")
    path = os.path.join(run, "history.csv")
    try:
        f = open(path, newline="")
    except OSError as e:
        sys.exit(f"{path}: {e.strerror}")
    with f:
        r = csv.reader(f)
        head = next(r, None)
        if head is None:
            sys.exit(f"{path}: empty, expected a header row")
        col = {n: i for i, n in enumerate(head)}
        for need in ("time", "vx", "vy"):
            if need not in col:
                sys.exit(f"{path}: no column '{need}' in the header")
        vert = "z" if "z" in col else "y"
        vel = [col[c] for c in ("vx", "vy", "vz") if c in col]
        rows = {}
        for line_no, row in enumerate(r, start=2):
            try:
                t = float(row[col["time"]])
                h = float(row[col[vert]])
                speed = math.sqrt(sum(float(row[i]) ** 2 for i in vel))
            except (ValueError, IndexError):
                sys.exit(f"{path}:{line_no}: expected numbers in columns time, {vert}, vx, vy")
            s = rows.setdefault(t, [math.inf, -math.inf, 0.0, 0, 0.0, 0.0])
            s[0] = min(s[0], h)
            s[1] = max(s[1], h)
            s[2] += h
            s[3] += 1
            s[4] = max(s[4], speed)
            s[5] += speed
    tmp = out + ".tmp"
    best = (0.0, 0.0, 0.0, 0.0)
    with open(tmp, "w", newline="") as g:
        w = csv.writer(g)
        w.writerow(["time", "bed_bottom", "bed_top", "bed_height", "mean_height", "max_particle_reynolds", "mean_particle_reynolds"])
        for t in sorted(rows):
            lo, hi, sz, n, vmax, vsum = rows[t]
            re_max, re_mean = vmax * d / nu, vsum / n * d / nu
            w.writerow([f"{t:.6g}", f"{lo - d / 2:.6g}", f"{hi + d / 2:.6g}", f"{hi - lo + d:.6g}", f"{sz / n:.6g}", f"{re_max:.6g}", f"{re_mean:.6g}"])
            if re_max > best[0]:
                best = (re_max, t, best[2], best[3])
            if re_mean > best[2]:
                best = (best[0], best[1], re_mean, t)
    os.replace(tmp, out)
    last = max(rows) if rows else float("nan")
    print(f"{out}: {len(rows)} output times to t = {last:g}")
    print(f"max particle Reynolds number {best[0]:.1f} at t = {best[1]:g}")
    print(f"max mean (averaged) particle Reynolds number {best[2]:.1f} at t = {best[3]:g}")


if __name__ == "__main__":
    main(sys.argv)
