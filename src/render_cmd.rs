//! `dlm render RUN_DIR`: PNG pictures of a finished run, in the spirit of the seed paper's
//! Figures 2–5 — a colour map of one cell field with the particles drawn at true size (disks in
//! 2D; in 3D the circles where a plane cuts the spheres) — and line plots of its history.
//!
//! Reads what `dlm run` wrote: `vtk/fluid.pvd` (+ `vtk/fluid/*.vti`), `vtk/particles.pvd`
//! (+ `.vtp`) when there are particles, `history.csv`, `fluid.csv` and `summary.json` (its title
//! heads the plots). Writes `<field>_<frame index>.png` and the plots into `RUN_DIR/png` (or
//! `--out`); or, with `--movie FILE`, only a movie of the frames (see [`movie`]).
//!
//! The frames are read twice: once for the colour range (one for all frames, from every value
//! or, past [`RANGE_SAMPLES`] values, an evenly strided sample), once to draw them; a set of
//! frames small enough ([`CACHED_CELLS`]) is kept from the first pass instead.

use crate::movie;
use adapters::plot::{Line, PlotParams, palette, plot_png};
use adapters::render::{Colormap, PlaneCut, RenderParams, SlicePlane, render_rgb, slice_3d, write_rgb_png};
use adapters::vtk::read::{SeriesFrame, read_image_data_arrays, read_poly_data, read_series};
use adapters::ParticleFrame;
use anyhow::{Context, Result, bail};
use dlm_core::grid::MacGrid;
use dlm_core::{D2, D3};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The cell field to draw.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Field {
    /// Vorticity (2D: ω_z; 3D: the component normal to the picture), diverging colours.
    Vorticity,
    /// |velocity|.
    Speed,
    /// Kinematic pressure minus its mean over the picture (it is defined up to a constant).
    Pressure,
    /// Solid fraction of the cells (0 fluid, 1 solid), particles as white outlines.
    #[value(name = "solid_fraction", alias = "solid-fraction")]
    SolidFraction,
}

impl Field {
    /// The cell array of the `.vti` frames it is computed from.
    fn array(self) -> &'static str {
        match self {
            Field::Speed => "velocity",
            f => f.name(),
        }
    }
    fn name(self) -> &'static str {
        match self {
            Field::Vorticity => "vorticity",
            Field::Speed => "speed",
            Field::Pressure => "pressure",
            Field::SolidFraction => "solid_fraction",
        }
    }
}

/// Arguments of `dlm render`.
#[derive(clap::Args, Debug)]
pub struct RenderArgs {
    /// Output folder of `dlm run`.
    pub run_dir: PathBuf,
    /// Cell field of the frames.
    #[arg(long, value_enum, default_value = "vorticity")]
    pub field: Field,
    /// Times to draw, comma-separated; each picks the nearest frame (default: every frame). A
    /// time outside the run's frames (by more than half a frame interval) is an error.
    #[arg(long, value_delimiter = ',', value_name = "T1,T2,...")]
    pub times: Vec<f64>,
    /// Folder of the pictures (default: RUN_DIR/png).
    #[arg(long, conflicts_with = "movie")]
    pub out: Option<PathBuf>,
    /// 3D: the cutting plane, `x=VALUE`, `y=VALUE` or `z=VALUE` (default: the mid-plane
    /// normal to the box's thinnest axis).
    #[arg(long, value_name = "AXIS=VALUE")]
    pub slice: Option<String>,
    /// Pixels per grid cell (default: about 800 pixels along the longer side).
    #[arg(long, value_parser = clap::value_parser!(u16).range(1..=64))]
    pub pixels_per_cell: Option<u16>,
    /// Only the history plots (no frames).
    #[arg(long, conflicts_with = "movie")]
    pub plots: bool,
    /// Write a movie of the frames (the selected ones, in time order) to FILE instead of the
    /// PNGs: `.mp4` (H.264) or `.webm` (VP9), encoded by ffmpeg, which must be installed
    /// (Debian: `apt-get install ffmpeg`). Each frame is stamped with its time.
    #[arg(long, value_name = "FILE")]
    pub movie: Option<PathBuf>,
    /// Movie frames per second (default 10: frames every 0.05 time units play at half speed,
    /// slow enough to follow a particle, and 260 of them, t = 0 → 13, in 26 s).
    #[arg(long, default_value_t = 10, value_parser = clap::value_parser!(u16).range(1..=120), requires = "movie")]
    pub fps: u16,
}

/// Long side of a frame picture when `--pixels-per-cell` is not given (pixels): large enough
/// to see a particle's boundary layer at 10 cells per diameter, small enough to flip through.
const TARGET_PIXELS: usize = 800;
/// Most particle lines in one plot: beyond this the lines are a solid band anyway.
const MAX_LINES: usize = 300;
/// Signed fields saturate at this quantile of |value| over the drawn frames, so that the
/// thin, intense shear layers on particle surfaces do not wash out the wakes.
const SIGNED_QUANTILE: f64 = 0.99;
/// Most values the colour range is taken from (2²⁴: 128 MB of samples); beyond, every k-th value
/// of every frame (a long run's movie has hundreds of frames of millions of cells).
pub const RANGE_SAMPLES: usize = 1 << 24;
/// Frames of at most this many cells in all (2²⁶: 0.5 GB) are kept in memory between the two
/// passes; larger sets are read again.
pub const CACHED_CELLS: usize = 1 << 26;

/// Run `dlm render`.
pub fn run(a: RenderArgs) -> Result<()> {
    let dir = &a.run_dir;
    if !dir.is_dir() {
        bail!("{}: no such run folder (the --out folder of `dlm run`)", dir.display());
    }
    let out = a.out.clone().unwrap_or_else(|| dir.join("png"));
    let slice = a.slice.as_deref().map(parse_slice).transpose()?;
    for &t in &a.times {
        if !t.is_finite() {
            bail!("--times: finite times, got {t}");
        }
    }
    if let Some(file) = &a.movie {
        let format = movie::MovieFormat::from_path(file)?;
        movie::check_ffmpeg()?;
        let frames_dir = movie::TempDir::beside(file)?;
        let written = frames(&a, slice, &|k, _| frames_dir.path().join(movie::frame_name(k)), true)?;
        if written.is_empty() {
            bail!("{}: no frames to make a movie of", dir.display());
        }
        let info = movie::encode(frames_dir.path(), written.len(), a.fps, format, file)?;
        eprintln!("{} frames at {} fps ({} × {} pixels) → {}", written.len(), a.fps, info[0], info[1], file.display());
        return Ok(());
    }
    std::fs::create_dir_all(&out).with_context(|| format!("cannot create the output folder {}", out.display()))?;
    let mut written = Vec::new();
    if !a.plots {
        let field = a.field.name();
        written.extend(frames(&a, slice, &|_, p| out.join(format!("{field}_{:06}.png", p.index)), false)?);
    }
    let plots = plots(dir, &out)?;
    if a.plots && plots.is_empty() {
        bail!("{}: no history to plot (needs history.csv or fluid.csv)", dir.display());
    }
    written.extend(plots);
    eprintln!("{} pictures in {}", written.len(), out.display());
    Ok(())
}

fn parse_slice(s: &str) -> Result<SlicePlane> {
    let bad = || anyhow::anyhow!("--slice: `x=VALUE`, `y=VALUE` or `z=VALUE`, got {s:?}");
    let (ax, v) = s.split_once('=').ok_or_else(bad)?;
    let axis = match ax.trim() {
        "x" => 0,
        "y" => 1,
        "z" => 2,
        _ => return Err(bad()),
    };
    let value: f64 = v.trim().parse().map_err(|_| bad())?;
    if !value.is_finite() {
        return Err(bad());
    }
    Ok(SlicePlane { axis, value })
}

/// The entries of `series` nearest to each of `times` (every entry when `times` is empty),
/// each once, in series order. A time outside the span of the frames — before the first or after
/// the last by more than half the spacing to its neighbour (so that it would not be that frame's
/// own time), or at all when there is a single frame, up to round-off — is an error naming the
/// span: silently drawing the last frame for a time the run never reached would mislabel it.
fn select(series: &[SeriesFrame], times: &[f64], pvd: &Path) -> Result<Vec<SeriesFrame>> {
    if times.is_empty() {
        return Ok(series.to_vec());
    }
    let (Some(first), Some(last)) = (series.first(), series.last()) else {
        bail!("{}: lists no frames, so --times has nothing to pick from", pvd.display());
    };
    let n = series.len();
    let round_off = |t: f64| 1e-9 * t.abs().max(1.0);
    let below = if n > 1 { 0.5 * (series[1].time - first.time) } else { 0.0 } + round_off(first.time);
    let above = if n > 1 { 0.5 * (last.time - series[n - 2].time) } else { 0.0 } + round_off(last.time);
    let mut picked = Vec::with_capacity(times.len());
    for &t in times {
        if t > last.time + above || t < first.time - below {
            let side = if t > last.time { "after the last frame" } else { "before the first frame" };
            bail!(
                "--times {t}: {side}: the frames of {} span t = {} to {} ({n} frames)",
                pvd.display(),
                first.time,
                last.time
            );
        }
        picked.push(nearest(series, t));
    }
    picked.sort_unstable();
    picked.dedup();
    Ok(picked.into_iter().map(|i| series[i].clone()).collect())
}

/// The index of the entry of a non-empty `series` nearest to `t`.
fn nearest(series: &[SeriesFrame], t: f64) -> usize {
    let mut best = 0;
    for (i, f) in series.iter().enumerate() {
        if (f.time - t).abs() < (series[best].time - t).abs() {
            best = i;
        }
    }
    best
}

/// One frame reduced to what is drawn.
struct Picture {
    index: usize,
    time: f64,
    grid: MacGrid<D2>,
    field: Vec<f64>,
    particles: Option<ParticleFrame>,
}

/// The frames of a run and its particle frames, and how to read one.
struct Frames {
    selected: Vec<SeriesFrame>,
    parts: Option<Vec<SeriesFrame>>,
    pvd: PathBuf,
}

impl Frames {
    fn open(a: &RenderArgs) -> Result<Self> {
        let vtk = a.run_dir.join("vtk");
        let pvd = vtk.join("fluid.pvd");
        if !pvd.is_file() {
            bail!(
                "{}: no frames in this run (the scene needs `[output] frames = …`, in .vti format); `--plots` draws the history only",
                pvd.display()
            );
        }
        let series = read_series(&pvd)?;
        let ppvd = vtk.join("particles.pvd");
        let parts = if ppvd.is_file() { Some(read_series(&ppvd)?) } else { None };
        if parts.as_ref().is_some_and(|p| p.is_empty()) && !series.is_empty() {
            bail!("{}: lists no frames, while {} does", ppvd.display(), pvd.display());
        }
        let selected = select(&series, &a.times, &pvd)?;
        Ok(Self { selected, parts, pvd })
    }

    /// Frame `f` read and reduced to the picture's field (sliced in 3D).
    fn load(&self, a: &RenderArgs, slice: Option<SlicePlane>, f: &SeriesFrame) -> Result<Picture> {
        if f.path.extension().is_none_or(|e| e != "vti") {
            bail!("{}: frames in .vti format (scene `output.format = \"vti\"`), got {}", self.pvd.display(), f.path.display());
        }
        let img = read_image_data_arrays(&f.path, &[a.field.array()])?;
        let particles = match &self.parts {
            Some(p) => Some(read_poly_data(&p[nearest(p, f.time)].path)?),
            None => None,
        };
        let plane = match (img.dimension, slice) {
            (2, Some(_)) => bail!("--slice: {} is 2D; a slice applies to 3D runs only", f.path.display()),
            (2, None) => None,
            (_, Some(s)) => Some(s),
            (_, None) => Some(SlicePlane::thinnest_mid_plane(&img.grid::<D3>()?)),
        };
        let normal = plane.map_or(2, |p| p.axis);
        // (x, z, y) is left-handed: out of a y-normal picture is −y.
        let sign = if normal == 1 { -1.0 } else { 1.0 };
        let values = match a.field {
            Field::Speed => img.field("velocity")?.magnitude(),
            Field::Pressure => img.field("pressure")?.values.clone(),
            Field::SolidFraction => img.field("solid_fraction")?.values.clone(),
            Field::Vorticity => {
                let w = img.field("vorticity")?;
                match (img.dimension, w.components) {
                    (2, 1) => w.values.clone(),
                    (3, 3) => w.component(normal).into_iter().map(|x| sign * x).collect(),
                    (d, c) => bail!("{}: `vorticity` with {c} components in {d}D (expected 1 in 2D, 3 in 3D)", f.path.display()),
                }
            }
        };
        let (grid, mut field, particles) = if let Some(plane) = plane {
            let g3 = img.grid::<D3>()?;
            let PlaneCut { grid, field, particles } =
                slice_3d(&g3, &values, particles.as_ref(), plane).with_context(|| format!("{}: --slice", f.path.display()))?;
            (grid, field, particles)
        } else {
            (img.grid::<D2>()?, values, particles)
        };
        if a.field == Field::Pressure {
            let mean = field.iter().sum::<f64>() / field.len() as f64;
            field.iter_mut().for_each(|p| *p -= mean);
        }
        if let Some(i) = field.iter().position(|x| !x.is_finite()) {
            bail!("{}: `{}` is not finite in cell {i} of the picture", f.path.display(), a.field.name());
        }
        Ok(Picture { index: f.index, time: f.time, grid, field, particles })
    }
}

/// Render the selected frames with one colour range, each to `path(k, picture)` (k: its place
/// among the drawn frames); `stamp`: the frame's time written in its top-left corner.
fn frames(a: &RenderArgs, slice: Option<SlicePlane>, path: &dyn Fn(usize, &Picture) -> PathBuf, stamp: bool) -> Result<Vec<PathBuf>> {
    let src = Frames::open(a)?;
    let n = src.selected.len();
    // pass 1: the colour range (and the pictures themselves while they are few enough)
    let mut range = RangeSample::new(a.field);
    let mut cache: Vec<Picture> = Vec::new();
    let mut cells = 0usize;
    for (k, f) in src.selected.iter().enumerate() {
        let p = src.load(a, slice, f)?;
        if k == 0 {
            range.stride = (n * p.field.len()).div_ceil(RANGE_SAMPLES).max(1);
        }
        range.add(&p.field);
        cells += p.field.len();
        if cells <= CACHED_CELLS {
            cache.push(p);
        } else {
            cache.clear();
        }
    }
    let (colormap, range) = range.finish();
    eprintln!("{}: colour range [{:.4e}, {:.4e}]", a.field.name(), range[0], range[1]);
    let mut written = Vec::new();
    let mut cached = cache.into_iter();
    let cached_all = cells <= CACHED_CELLS;
    for (k, f) in src.selected.iter().enumerate() {
        let p = if cached_all { cached.next().expect("one cached picture per frame") } else { src.load(a, slice, f)? };
        let longest = p.grid.n[0].max(p.grid.n[1]);
        let ppc = a.pixels_per_cell.map(usize::from).unwrap_or_else(|| (TARGET_PIXELS / longest).clamp(1, 16));
        let mut params = RenderParams { pixels_per_cell: ppc, colormap, range: Some(range), ..Default::default() };
        if a.field == Field::SolidFraction {
            // outlines only, in white (the low end of viridis is dark): the field is the point
            params.fill_particles = false;
            params.outline_color = [255; 3];
        }
        let file = path(k, &p);
        let (mut img, info) = render_rgb(&p.grid, &p.field, p.particles.as_ref(), &params)?;
        if stamp {
            adapters::plot::stamp_text(&mut img, info.width, info.height, &format!("t = {}", time_label(p.time)))?;
        }
        write_rgb_png(&file, info.width, info.height, &img)?;
        written.push(file);
    }
    Ok(written)
}

/// A frame time as written on a movie frame: 4 significant digits, no round-off tail.
fn time_label(t: f64) -> String {
    let r: f64 = format!("{t:.3e}").parse().unwrap_or(t);
    format!("{r}")
}

/// The values the colour range is taken from: every `stride`-th one of each frame.
struct RangeSample {
    field: Field,
    stride: usize,
    values: Vec<f64>,
    max: f64,
}

impl RangeSample {
    fn new(field: Field) -> Self {
        Self { field, stride: 1, values: Vec::new(), max: 0.0 }
    }
    fn add(&mut self, v: &[f64]) {
        match self.field {
            Field::Vorticity | Field::Pressure => self.values.extend(v.iter().step_by(self.stride).map(|x| x.abs())),
            // the maximum of every value, not of a sample
            Field::Speed => self.max = v.iter().copied().fold(self.max, f64::max),
            Field::SolidFraction => {}
        }
    }
    /// One colour range for every drawn frame, so that a sequence is comparable: signed fields
    /// ±(the [`SIGNED_QUANTILE`] of |value|), speed from 0 to its maximum, solid fraction
    /// [0, 1].
    fn finish(mut self) -> (Colormap, [f64; 2]) {
        match self.field {
            Field::Vorticity | Field::Pressure => {
                let a = &mut self.values;
                let m = if a.is_empty() {
                    1.0
                } else {
                    let k = ((a.len() - 1) as f64 * SIGNED_QUANTILE).round() as usize;
                    *a.select_nth_unstable_by(k, f64::total_cmp).1
                };
                let m = if m > 0.0 { m } else { 1.0 };
                (Colormap::CoolWarm, [-m, m])
            }
            Field::Speed => (Colormap::Viridis, [0.0, if self.max > 0.0 { self.max } else { 1.0 }]),
            Field::SolidFraction => (Colormap::Viridis, [0.0, 1.0]),
        }
    }
}

/// A CSV of numbers: the header's column names and the rows.
struct Csv {
    columns: Vec<String>,
    rows: Vec<Vec<f64>>,
}

impl Csv {
    fn read(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
        let mut lines = text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty());
        let Some((_, head)) = lines.next() else { bail!("{}: empty file (expected a header line)", path.display()) };
        let columns: Vec<String> = head.split(',').map(|s| s.trim().to_string()).collect();
        let mut rows = Vec::new();
        for (ln, l) in lines {
            let row: Vec<f64> = l
                .split(',')
                .map(|s| s.trim().parse::<f64>())
                .collect::<Result<_, _>>()
                .map_err(|_| anyhow::anyhow!("{}:{}: expected numbers, got {l:?}", path.display(), ln + 1))?;
            if row.len() != columns.len() {
                bail!("{}:{}: {} values for the {} columns of the header", path.display(), ln + 1, row.len(), columns.len());
            }
            rows.push(row);
        }
        Ok(Self { columns, rows })
    }
    fn col(&self, path: &Path, name: &str) -> Result<usize> {
        self.columns
            .iter()
            .position(|c| c == name)
            .ok_or_else(|| anyhow::anyhow!("{}: column `{name}` missing from the header {:?}", path.display(), self.columns.join(",")))
    }
}

/// History plots: with particles (`history.csv` rows `time,id,x,y[,z],vx,vy[,vz],…`) the
/// height (last coordinate) and speed of each particle and the mean height against time; the
/// kinetic energy against time from the fluid history (`history.csv` without particles,
/// `fluid.csv` with them). Missing files are skipped. Each plot is titled with the run's title
/// (`summary.json`) when it has one; quantities are in the scene's units (the solver has none
/// of its own: cgs for the seed scenes, SI for ten Cate's).
fn plots(dir: &Path, out: &Path) -> Result<Vec<PathBuf>> {
    let mut written = Vec::new();
    let title = run_title(dir);
    let hist = dir.join("history.csv");
    let mut fluid = dir.join("fluid.csv");
    if hist.is_file() {
        let csv = Csv::read(&hist)?;
        if csv.columns.get(1).is_some_and(|c| c == "id") {
            written.extend(particle_plots(&hist, &csv, out, &title)?);
        } else {
            fluid = hist;
        }
    }
    if fluid.is_file() {
        let csv = Csv::read(&fluid)?;
        let (t, k) = (csv.col(&fluid, "time")?, csv.col(&fluid, "kinetic_energy")?);
        let line = Line::new(csv.rows.iter().map(|r| [r[t], r[k]]).collect(), palette(0));
        let path = out.join("kinetic_energy.png");
        plot_png(&path, &[line], &params(&title, "fluid kinetic energy per unit density", "½∫|u|² dV (scene units; dV is an area in 2D)"))?;
        written.push(path);
    }
    Ok(written)
}

/// The run's title from `summary.json`, if it has one (the plots are drawn without it otherwise).
fn run_title(dir: &Path) -> Option<String> {
    let text = std::fs::read_to_string(dir.join("summary.json")).ok()?;
    let v: serde_json::Value = serde_json::from_str(&text).ok()?;
    v.get("title")?.as_str().map(str::to_string)
}

/// Plot parameters: `what` after the run's title, time along x, `y` up.
fn params(title: &Option<String>, what: &str, y: &str) -> PlotParams {
    PlotParams {
        title: Some(match title {
            Some(t) => format!("{t}: {what}"),
            None => what[..1].to_uppercase() + &what[1..],
        }),
        x_label: Some("t (scene time unit)".into()),
        y_label: Some(y.into()),
        ..PlotParams::default()
    }
}

fn particle_plots(path: &Path, csv: &Csv, out: &Path, title: &Option<String>) -> Result<Vec<PathBuf>> {
    let d = if csv.columns.iter().any(|c| c == "z") { 3 } else { 2 };
    let ax = ["x", "y", "z"];
    let t = csv.col(path, "time")?;
    let id = csv.col(path, "id")?;
    let hcol = csv.col(path, ax[d - 1])?;
    let vcols: Vec<usize> = (0..d).map(|a| csv.col(path, &format!("v{}", ax[a]))).collect::<Result<_>>()?;
    // per particle: (time, height, speed); per time: heights summed for the mean
    let mut by_id: BTreeMap<u64, Vec<[f64; 3]>> = BTreeMap::new();
    let mut bed: Vec<(f64, f64, usize)> = Vec::new();
    for r in &csv.rows {
        let speed = vcols.iter().map(|&c| r[c] * r[c]).sum::<f64>().sqrt();
        by_id.entry(r[id] as u64).or_default().push([r[t], r[hcol], speed]);
        match bed.last_mut() {
            Some(b) if b.0 == r[t] => {
                b.1 += r[hcol];
                b.2 += 1;
            }
            _ => bed.push((r[t], r[hcol], 1)),
        }
    }
    // at most MAX_LINES particles, evenly spread over the ids
    let ids: Vec<&Vec<[f64; 3]>> = by_id.values().collect();
    let stride = ids.len().div_ceil(MAX_LINES).max(1);
    let chosen: Vec<&Vec<[f64; 3]>> = ids.iter().step_by(stride).copied().collect();
    let which = if stride > 1 {
        format!("{} of {} particles (one id in {stride})", chosen.len(), ids.len())
    } else {
        format!("{} particle{}", ids.len(), if ids.len() == 1 { "" } else { "s" })
    };
    let lines = |k: usize| -> Vec<Line> {
        chosen.iter().enumerate().map(|(i, v)| Line::new(v.iter().map(|p| [p[0], p[k]]).collect(), palette(i))).collect()
    };
    let h = ax[d - 1];
    let mut written = Vec::new();
    for (name, k, what, y) in [
        ("height", 1, format!("height of each particle, {which}"), format!("{h} (scene length unit)")),
        ("speed", 2, format!("speed of each particle, {which}"), "|V| (scene length unit / time unit)".to_string()),
    ] {
        let p = out.join(format!("{name}.png"));
        plot_png(&p, &lines(k), &params(title, &what, &y))?;
        written.push(p);
    }
    let p = out.join("bed_height.png");
    let line = Line::new(bed.iter().map(|b| [b.0, b.1 / b.2 as f64]).collect(), palette(0));
    let what = format!("mean height of the {} particles", ids.len());
    plot_png(&p, &[line], &params(title, &what, &format!("mean {h} (scene length unit)")))?;
    written.push(p);
    Ok(written)
}
