#!/usr/bin/python3
"""The plots of docs/, drawn by `dlm plot` from their CSV tables, with titles, axis names and
units, legends and markers: one function per kind of table, used by the scripts that write the
tables (scripts/fluidization-study, scripts/ten-cate-trajectory, scripts/seed-fluidization-1204)
and, run as a script, to redraw every committed plot from the committed CSVs:

    scripts/docs_plots.py                          # DLM=path/to/dlm (default target/release/dlm)
    scripts/docs_plots.py seed-bed BED_CSV PNG TITLE   # one S1 bed plot (scripts/seed-fluidization-1204)

Plain Python (no numpy). The plots of scripts/speed-vs-error are matplotlib's (log-log, each
point annotated with its cells per diameter) and are not redrawn here.
"""
import csv
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DLM = os.environ.get("DLM", os.path.join(ROOT, "target", "release", "dlm"))

# The codes of the fluidization study's tables.
OURS = "resolved (dlm, DLM/FD)"
DPM = "unresolved CFD-DEM (DPMFoam v1912)"


def plot(csv_path, x, ys, out, title, xlabel, ylabel, where=(), labels=None, markers=(), points=(), logx=False, logy=False, yrange=None, dlm=None):
    """One `dlm plot` call; fails (CalledProcessError) when dlm does."""
    cmd = [dlm or DLM, "plot", csv_path, "--x", x, "--y", ",".join(ys), "--out", out, "--title", title, "--xlabel", xlabel, "--ylabel", ylabel]
    for w in where:
        cmd += ["--where", w]
    for k, v in (labels or {}).items():
        cmd += ["--label", f"{k}={v}"]
    if markers:
        cmd += ["--markers", ",".join(markers)]
    if points:
        cmd += ["--points", ",".join(points)]
    if logx:
        cmd.append("--logx")
    if logy:
        cmd.append("--logy")
    if yrange:
        cmd.append(f"--yrange={yrange[0]},{yrange[1]}")
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)


def column_values(csv_path, name, number=True):
    with open(csv_path, newline="") as f:
        return sorted({float(r[name]) if number else r[name] for r in csv.DictReader(f)})


def only(labels, codes):
    """The legend names of the codes present (a run of one code alone names only it)."""
    return {k: v for k, v in labels.items() if k.split(":")[0] in codes}


# The extra codes of the homogeneous study (one DPMFoam run per drag law, the correlations).
DRAG_LABELS = {
    "dpm-wen-yu": "DPMFoam v1912, WenYuDrag",
    "dpm-plessis-masliyah": "DPMFoam v1912, PlessisMasliyahDrag",
    "dpm-sphere": "DPMFoam v1912, sphereDrag",
    "richardson-zaki": "Richardson & Zaki (1954)",
    "garside-al-dibouni": "Garside & Al-Dibouni (1977)",
}


def fluidization(src, png, u_main=5.0, spheres=None, dlm=None, geometry="slot"):
    """The plots of scripts/fluidization-study from src/{timeseries,profiles,sweep}.csv into png/
    (`geometry`: "slot", the seed's slot, or "homogeneous", periodic sides)."""
    os.makedirs(png, exist_ok=True)
    n = f"{spheres} spheres, " if spheres else ""
    bed = "Slot bed" if geometry == "slot" else "Homogeneous bed (periodic sides)"
    ts = os.path.join(src, "timeseries.csv")
    present = column_values(ts, "u")
    names = {"ours": OURS, "dpm": DPM if geometry == "slot" else "DPMFoam v1912, ErgunWenYuDrag", **DRAG_LABELS}
    codes = only(names, column_values(ts, "code", number=False))
    series = {
        "mean_z": ("mean particle height", "mean particle height ⟨z⟩ (cm)"),
        "bed_height": ("bed height (top − bottom of the particle cloud)", "bed height H (cm)"),
        "dp_over_w": ("pressure drop / buoyant weight", "Δp A / W"),
    }
    if geometry == "slot":
        series["dp_minus_wall_over_w"] = ("pressure drop net of wall shear / buoyant weight", "(Δp A − wall shear) / W")
    else:
        series["bed_height_mean"] = ("bed height 2⟨z⟩", "bed height 2⟨z⟩ (cm)")
    for u in (0.0, u_main):
        if u not in present:
            continue
        for col, (what, ylabel) in series.items():
            plot(ts, "t", [col], os.path.join(png, f"{col}-vs-t-u{u:g}.png"), f"{bed}, {n}U = {u:g} cm/s: {what}", "t (s)", ylabel,
                 where=[f"u={u:g}"], labels=codes, dlm=dlm)
    prof = os.path.join(src, "profiles.csv")
    if u_main in column_values(prof, "u"):
        plabels = {"ours: solid_fraction": f"{OURS}, sphere–slab volumes", "dpm: solid_fraction": "DPMFoam, sphere–slab volumes",
                   "dpm: solid_fraction_alpha": "DPMFoam, its α field (centroid method)"}
        plot(prof, "z_mid", ["solid_fraction", "solid_fraction_alpha"], os.path.join(png, f"solid-fraction-vs-z-u{u_main:g}.png"),
             f"{bed}, {n}U = {u_main:g} cm/s: solid fraction per mesh layer, last 40 % of the run",
             "height of the layer's centre z (cm)", "solid fraction", where=[f"u={u_main:g}"], markers=["all"],
             labels=only(plabels, column_values(prof, "code", number=False)), dlm=dlm)
    sw = os.path.join(src, "sweep.csv")
    swcodes = only(names, column_values(sw, "code", number=False))
    height = "N V / (A H)" if geometry == "slot" else "N V / (A · 2⟨z⟩)"
    # voidage.csv (with the correlations' curves) where the study wrote it, else sweep.csv
    vo = os.path.join(src, "voidage.csv")
    vo = vo if os.path.exists(vo) else sw
    vcodes = only(names, column_values(vo, "code", number=False))
    corr = [c for c in ("richardson-zaki", "garside-al-dibouni") if c in vcodes]
    plot(vo, "u", ["voidage"], os.path.join(png, "voidage-vs-u.png"), f"{bed}, {n}velocity sweep: voidage over the last 40 % of each run",
         "superficial velocity U (cm/s)", f"voidage ε = 1 − {height}", labels=vcodes, markers=[c for c in vcodes if c not in corr] if corr else ["all"], dlm=dlm)
    for col, name, what, ylabel, logy in (
        ("dp_over_w", "dp-over-w-vs-u", "pressure drop / buoyant weight, last 40 % of each run", "Δp A / W", False),
        ("cpu_per_s", "cpu-per-simulated-second-vs-u", "cost of the runs that completed", "CPU seconds per simulated second", True),
    ):
        plot(sw, "u", [col], os.path.join(png, f"{name}.png"), f"{bed}, {n}velocity sweep: {what}", "superficial velocity U (cm/s)", ylabel,
             where=[] if geometry == "slot" else ["stopped=0"], labels=only(names, [c for c in swcodes if c not in corr]), markers=["all"], logy=logy, dlm=dlm)


def ten_cate(src, name, dlm=None):
    """docs/NAME-{gap,velocity}.png from src/NAME-{gap,velocity}.csv (scripts/ten-cate-trajectory)."""
    courant = f", Courant {name.split('-c')[-1]}" if "-c" in name else ""
    for kind, col, what, ylabel, fig in (
        ("gap", "gap_over_d", "gap between the sphere and the bottom", "gap / d", "5a"),
        ("velocity", "velocity", "vertical velocity of the sphere", "vertical velocity (m/s, up > 0)", "5b"),
    ):
        path = os.path.join(src, f"{name}-{kind}.csv")
        with open(path, newline="") as f:
            codes = [c for c in {r["code"] for r in csv.DictReader(f)} if c != "fig5"]
        labels = {"fig5": f"ten Cate et al. (2002), Fig. {fig}, digitised"}
        for c in codes:
            cpd = c.removeprefix("dlm-").removesuffix("cpd")
            labels[c] = f"dlm, d = {cpd} h{courant}"
        plot(path, "t", [col], os.path.join(src, f"{name}-{kind}.png"), f"ten Cate E1, one sphere settling onto the bottom: {what}",
             "t (s)", ylabel, labels=labels, points=["fig5"], dlm=dlm)


def seed_bed(csv_path, out, title, dlm=None):
    """The S1 bed against time from scripts/history_report.py's bed.csv (its box is 44.577 cm tall)."""
    plot(csv_path, "time", ["bed_top", "mean_height", "bed_bottom"], out, title, "t (s)", "height z (cm)",
         labels={"bed_top": "top of the highest sphere", "mean_height": "mean centre height", "bed_bottom": "bottom of the lowest sphere"},
         yrange=(0.0, 44.577), dlm=dlm)


def main(argv):
    if argv[1:2] == ["seed-bed"] and len(argv) == 5:
        # scripts/seed-fluidization-1204: the bed table of a run
        seed_bed(argv[2], argv[3], argv[4])
        return 0
    if len(argv) > 1:
        sys.exit(__doc__)
    docs = os.path.join(ROOT, "docs")
    fluidization(os.path.join(docs, "fluidization-study"), os.path.join(docs, "fluidization-study"), spheres=60)
    fluidization(os.path.join(docs, "fluidization-study", "reduced-150"), os.path.join(docs, "fluidization-study", "reduced-150"), spheres=150)
    for name in ("ten-cate-e1", "ten-cate-e1-16-c0.025", "ten-cate-e1-16-c0.05", "ten-cate-e1-20-c0.025"):
        ten_cate(docs, name)
    s1 = os.path.join(docs, "seed-fluidization-1204")
    seed_bed(os.path.join(s1, "bed.csv"), os.path.join(s1, "bed_height.png"), "S1, 1204 spheres, inflow 5 cm/s: the bed against time (run 4, damped repulsion)")
    seed_bed(os.path.join(s1, "bed-run1.csv"), os.path.join(s1, "bed_height-run1.png"), "S1, 1204 spheres, inflow 5 cm/s: the bed against time (run 1, undamped repulsion)")
    print("redrew the plots of docs/ from their CSVs")


if __name__ == "__main__":
    sys.exit(main(sys.argv))
