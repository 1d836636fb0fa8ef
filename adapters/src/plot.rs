//! Line plots (histories against time, tables of studies) as PNG or SVG, drawn with `plotters`.
//!
//! A plot is a white picture with a title, a framed plot area with grid lines at "nice" tick
//! values, tick labels, axis names (the caller puts the units in them: `"t (s)"`), one polyline
//! per [`Line`] (optionally with a marker on every point, or markers alone for measured or
//! digitised points), and a legend naming each labelled line, placed where it covers the fewest
//! data (a corner, the middle of a side, or the centre). Either axis may be logarithmic (base
//! 10).
//!
//! Text is DejaVu Sans, bundled in `adapters/fonts/` (its licence beside it) and registered with
//! plotters' `ab_glyph` text renderer, so nothing is needed at run time. A PNG is drawn by
//! plotters' bitmap backend into an RGB buffer and written by the `png` crate; an SVG is
//! plotters' SVG text (its text elements name the family `sans-serif`, which the viewer
//! supplies). Both are written atomically. [`plot_file`] picks the format by the extension.
//!
//! Ticks: on a linear axis multiples of 1, 2 or 5 × 10ᵏ, about six along x and five along y; on
//! a logarithmic axis the decades (every n-th when there are many), with 2 and 5 × 10ᵏ labelled
//! too when the range spans fewer than three, the linear ones when that still labels fewer than
//! three values, and light grid lines at 1…9 × 10ᵏ.

use crate::AdapterError;
use crate::atomic_write;
use crate::render::write_rgb_png;
use plotters::coord::Shift;
use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint};
use plotters::prelude::*;
use std::path::Path;
use std::sync::OnceLock;

/// DejaVu Sans 2.37 (Debian's fonts-dejavu-core; licence in `adapters/fonts/LICENSE`).
static FONT: &[u8] = include_bytes!("../fonts/DejaVuSans.ttf");
/// The family name every text style here asks for.
const FAMILY: &str = "sans-serif";

/// One polyline: points `(x, y)` in data units, drawn in `color`. Non-finite points (and, on a
/// logarithmic axis, values ≤ 0) break the line.
#[derive(Clone, Debug, PartialEq)]
pub struct Line {
    /// The points, in drawing order.
    pub points: Vec<[f64; 2]>,
    /// Line colour.
    pub color: [u8; 3],
    /// Name in the legend; `None`: the line has no legend entry.
    pub label: Option<String>,
    /// A filled circle on every point (measured points, a coarse sampling).
    pub markers: bool,
    /// The points joined by straight segments (`false` with `markers`: markers alone).
    pub joined: bool,
}

impl Line {
    /// A joined line without markers or legend entry.
    pub fn new(points: Vec<[f64; 2]>, color: [u8; 3]) -> Self {
        Self { points, color, label: None, markers: false, joined: true }
    }
    /// The same line named `label` in the legend.
    pub fn labelled(mut self, label: impl Into<String>) -> Self {
        self.label = Some(label.into());
        self
    }
    /// The same line with a marker on every point.
    pub fn with_markers(mut self) -> Self {
        self.markers = true;
        self
    }
    /// Markers on the points, not joined (digitised or measured data).
    pub fn points_only(mut self) -> Self {
        self.markers = true;
        self.joined = false;
        self
    }
}

/// How to draw.
#[derive(Clone, Debug, PartialEq)]
pub struct PlotParams {
    /// Picture width (pixels).
    pub width: usize,
    /// Picture height (pixels).
    pub height: usize,
    /// Data range along x; `None`: the data's, padded by 3 % (of the logarithm's range on a log
    /// axis).
    pub x_range: Option<[f64; 2]>,
    /// Data range along y; `None`: the data's, padded by 5 %.
    pub y_range: Option<[f64; 2]>,
    /// Line width (pixels, ≥ 1).
    pub line_width: usize,
    /// Title above the plot area (`None`: none).
    pub title: Option<String>,
    /// Name of the x axis, with its unit (`None`: none).
    pub x_label: Option<String>,
    /// Name of the y axis, with its unit (`None`: none).
    pub y_label: Option<String>,
    /// Logarithmic x axis (base 10).
    pub log_x: bool,
    /// Logarithmic y axis (base 10).
    pub log_y: bool,
}

impl Default for PlotParams {
    /// 800 × 500 pixels (readable on a screen and in a report), automatic linear ranges,
    /// 2-pixel lines, no title or axis names.
    fn default() -> Self {
        Self {
            width: 800,
            height: 500,
            x_range: None,
            y_range: None,
            line_width: 2,
            title: None,
            x_label: None,
            y_label: None,
            log_x: false,
            log_y: false,
        }
    }
}

/// What was drawn.
#[derive(Clone, Debug, PartialEq)]
pub struct PlotInfo {
    /// Picture width (pixels).
    pub width: usize,
    /// Picture height (pixels).
    pub height: usize,
    /// Data range along x.
    pub x_range: [f64; 2],
    /// Data range along y.
    pub y_range: [f64; 2],
    /// The plot area in pixels: left, top, right, bottom (the first and last pixel columns and
    /// rows the data map to).
    pub area: [usize; 4],
    /// Logarithmic x axis.
    pub log_x: bool,
    /// Logarithmic y axis.
    pub log_y: bool,
    /// Entries in the legend (0: no legend drawn).
    pub legend_entries: usize,
}

impl PlotInfo {
    /// Pixel position (column, row; fractional) of the data point `(x, y)`.
    pub fn to_pixel(&self, x: f64, y: f64) -> [f64; 2] {
        let [l, t, r, b] = self.area.map(|v| v as f64);
        let f = |v: f64, range: [f64; 2], log: bool| {
            let a = |v: f64| if log { v.log10() } else { v };
            (a(v) - a(range[0])) / (a(range[1]) - a(range[0]))
        };
        [l + f(x, self.x_range, self.log_x) * (r - l), b - f(y, self.y_range, self.log_y) * (b - t)]
    }
}

/// The picture formats.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlotFormat {
    /// 8-bit RGB PNG.
    Png,
    /// SVG (vector; text as text).
    Svg,
}

impl PlotFormat {
    /// The format named by the extension of `path` (`.png` or `.svg`, any case).
    pub fn from_path(path: &Path) -> Result<Self, AdapterError> {
        match path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
            Some("png") => Ok(Self::Png),
            Some("svg") => Ok(Self::Svg),
            _ => Err(AdapterError::input(
                "plot file",
                format!("{}: the extension says the format: .png or .svg", path.display()),
            )),
        }
    }
}

/// A colour for line `i`: matplotlib's ten "tab" colours, repeated.
pub fn palette(i: usize) -> [u8; 3] {
    const TAB10: [[u8; 3]; 10] = [
        [31, 119, 180],
        [255, 127, 14],
        [44, 160, 44],
        [214, 39, 40],
        [148, 103, 189],
        [140, 86, 75],
        [227, 119, 194],
        [127, 127, 127],
        [188, 189, 34],
        [23, 190, 207],
    ];
    TAB10[i % 10]
}

/// Smallest picture (pixels): room for the title, the tick labels and a plot area.
const MIN_SIZE: [usize; 2] = [240, 160];
/// Largest picture side (pixels).
const MAX_SIDE: usize = 1 << 14;
/// Legend entries drawn; the lines beyond are counted in one last entry (a legend of thousands
/// of names would cover the plot and say nothing).
pub const MAX_LEGEND_ENTRIES: usize = 12;
const GRID_COLOR: RGBColor = RGBColor(215, 215, 215);
const LIGHT_GRID_COLOR: RGBColor = RGBColor(238, 238, 238);
const TEXT_COLOR: RGBColor = RGBColor(30, 30, 30);

/// Register the bundled font with plotters once; an error if it does not parse.
fn register_font() -> Result<(), AdapterError> {
    static DONE: OnceLock<bool> = OnceLock::new();
    let ok = *DONE.get_or_init(|| plotters::style::register_font(FAMILY, FontStyle::Normal, FONT).is_ok());
    if ok { Ok(()) } else { Err(AdapterError::input("plot font", "the bundled DejaVu Sans did not parse")) }
}

/// One axis, in axis units (log10 of the data on a logarithmic axis).
#[derive(Clone, Debug)]
struct Axis {
    lo: f64,
    hi: f64,
    log: bool,
    /// Labelled ticks (axis units).
    bold: Vec<f64>,
    /// Light grid lines (axis units).
    light: Vec<f64>,
    /// Tick spacing of a linear axis (data units), for the labels.
    step: f64,
}

impl Axis {
    /// The axis value of the data value `v`, if it can be drawn.
    fn of(log: bool, v: f64) -> Option<f64> {
        match (log, v.is_finite()) {
            (_, false) => None,
            (true, true) if v > 0.0 => Some(v.log10()),
            (true, true) => None,
            (false, true) => Some(v),
        }
    }
    fn data(&self, u: f64) -> f64 {
        if self.log { 10f64.powf(u) } else { u }
    }
    fn label(&self, u: f64) -> String {
        if self.log { log_label(self.data(u)) } else { linear_label(u, self.step) }
    }
    /// Fraction of the way along the axis.
    fn frac(&self, u: f64) -> f64 {
        (u - self.lo) / (self.hi - self.lo)
    }

    /// The axis of `which` ("x" or "y") from the given range or the data's (axis values
    /// `values`), padded by `pad` of its length, with about `target` labelled ticks.
    fn new(which: &str, range: Option<[f64; 2]>, log: bool, values: &[f64], pad: f64, target: usize) -> Result<Self, AdapterError> {
        let what = format!("{which}_range");
        let (lo, hi) = match range {
            Some(r) if !(r[0].is_finite() && r[1].is_finite() && r[1] > r[0]) => {
                return Err(AdapterError::input(what, format!("finite [lo, hi] with lo < hi, got {r:?}")));
            }
            Some(r) if log && !(r[0] > 0.0) => {
                return Err(AdapterError::input(what, format!("a logarithmic axis needs lo > 0, got {r:?}")));
            }
            Some(r) => (Self::of(log, r[0]).unwrap_or(0.0), Self::of(log, r[1]).unwrap_or(1.0)),
            None => {
                let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
                let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                if !lo.is_finite() {
                    if log {
                        return Err(AdapterError::input(
                            format!("log_{which}"),
                            format!("no point with a positive {which} to draw on a logarithmic axis"),
                        ));
                    }
                    (0.0, 1.0)
                } else if hi - lo <= 1e-12 * lo.abs().max(hi.abs()) {
                    // one value: a range around it (a decade on a log axis)
                    let d = if log { 0.5 } else if lo == 0.0 { 1.0 } else { 0.1 * lo.abs() };
                    (lo - d, hi + d)
                } else {
                    let d = pad * (hi - lo);
                    (lo - d, hi + d)
                }
            }
        };
        let mut axis = Self { lo, hi, log, bold: Vec::new(), light: Vec::new(), step: 1.0 };
        if log {
            axis.log_ticks(target);
        } else {
            let (t, step) = ticks([lo, hi], target);
            axis.bold = t;
            axis.step = step;
        }
        Ok(axis)
    }

    fn log_ticks(&mut self, target: usize) {
        let (lo, hi) = (self.lo, self.hi);
        let inside = |u: f64| u >= lo - 1e-9 * (hi - lo) && u <= hi + 1e-9 * (hi - lo);
        let (k0, k1) = (lo.ceil() as i64, hi.floor() as i64);
        let decades = (k1 - k0 + 1).max(0) as usize;
        let every = decades.div_ceil(target.max(1) + 2).max(1) as i64;
        let mut bold: Vec<f64> = (k0..=k1).filter(|k| k.rem_euclid(every) == 0).map(|k| k as f64).collect();
        if decades < 3 {
            // 1, 2 and 5 × 10ᵏ
            bold = (lo.floor() as i64..=hi.ceil() as i64)
                .flat_map(|k| [1.0, 2.0, 5.0].map(|m| (m * 10f64.powi(k as i32)).log10()))
                .filter(|&u| inside(u))
                .collect();
        }
        if bold.len() < 3 {
            // a range of less than a decade or so: nice linear steps of the data
            let (t, _) = ticks([10f64.powf(lo), 10f64.powf(hi)], target);
            bold = t.into_iter().filter(|&v| v > 0.0).map(f64::log10).filter(|&u| inside(u)).collect();
        }
        self.bold = bold;
        if hi - lo <= 8.0 {
            self.light = (lo.floor() as i64..=hi.ceil() as i64)
                .flat_map(|k| (1..10).map(move |m| (m as f64 * 10f64.powi(k as i32)).log10()))
                .filter(|&u| inside(u))
                .collect();
        }
    }
}

/// The axis as a plotters coordinate: linear in axis units, with its own ticks (plotters' own
/// logarithmic axis labels nothing on a range within one decade).
impl Ranged for Axis {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;
    /// plotters' linear map (`RangedCoordf64`): the first pixel at `lo`, the last at `hi`.
    fn map(&self, v: &f64, limit: (i32, i32)) -> i32 {
        let f = self.frac(*v);
        let n = f64::from(limit.1 - limit.0);
        if n >= 0.0 { limit.0 + (n * f + 1e-3).floor() as i32 } else { limit.0 + (n * f - 1e-3).ceil() as i32 }
    }
    fn key_points<H: KeyPointHint>(&self, hint: H) -> Vec<f64> {
        if hint.weight().allow_light_points() { self.light.clone() } else { self.bold.clone() }
    }
    fn range(&self) -> std::ops::Range<f64> {
        self.lo..self.hi
    }
}

/// Tick values: multiples of a nice step (1, 2 or 5 × 10ᵏ) inside `r`, about `target` of them.
fn ticks(r: [f64; 2], target: usize) -> (Vec<f64>, f64) {
    let raw = (r[1] - r[0]) / target as f64;
    let p = 10f64.powf(raw.log10().floor());
    // the nice step nearest to `raw` on a log scale
    let step = [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * p)
        .min_by(|a, b| (a / raw).ln().abs().total_cmp(&(b / raw).ln().abs()))
        .expect("four candidates");
    let first = (r[0] / step).ceil() as i64;
    let last = (r[1] / step).floor() as i64;
    ((first..=last).map(|k| k as f64 * step).collect(), step)
}

/// A short label for tick `v` on a linear axis of tick spacing `step`.
fn linear_label(v: f64, step: f64) -> String {
    if v.abs() < 1e-9 * step {
        return "0".into();
    }
    let big = v.abs().max(step);
    if big >= 1e5 || step < 1e-3 {
        // one more significant digit than the step needs
        let digits = ((v.abs().log10().floor() - step.log10().floor()).max(0.0) as usize).min(6);
        format!("{v:.digits$e}")
    } else {
        let decimals = (-step.log10().floor()).max(0.0) as usize;
        format!("{v:.decimals$}")
    }
}

/// A label for tick `v` on a logarithmic axis: three significant digits at most, plain between
/// 10⁻³ and 10⁵, else `1e-5`.
fn log_label(v: f64) -> String {
    let r: f64 = format!("{v:.2e}").parse().unwrap_or(v);
    if (1e-3..1e5).contains(&r.abs()) { format!("{r}") } else { format!("{r:e}") }
}

/// A point in axis units.
type Point = (f64, f64);

/// The part of the segment a → b inside the box `[x0, x1] × [y0, y1]` (Liang–Barsky): its ends
/// and whether each was cut.
fn clip(a: Point, b: Point, bx: [f64; 4]) -> Option<(Point, Point, bool, bool)> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [(-dx, a.0 - bx[0]), (dx, bx[1] - a.0), (-dy, a.1 - bx[2]), (dy, bx[3] - a.1)] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let t = q / p;
            if p < 0.0 {
                if t > t1 {
                    return None;
                }
                t0 = t0.max(t);
            } else {
                if t < t0 {
                    return None;
                }
                t1 = t1.min(t);
            }
        }
    }
    // the uncut ends exactly (a + 1·(b − a) need not be b)
    let at = |t: f64| if t == 0.0 { a } else if t == 1.0 { b } else { (a.0 + t * dx, a.1 + t * dy) };
    Some((at(t0), at(t1), t0 > 0.0, t1 < 1.0))
}

/// Everything resolved before drawing: the axes and each line's points in axis units.
struct Layout {
    x: Axis,
    y: Axis,
    /// Per line: its points in axis units (`None` where a point cannot be drawn).
    points: Vec<Vec<Option<(f64, f64)>>>,
}

impl Layout {
    fn new(lines: &[Line], params: &PlotParams) -> Result<Self, AdapterError> {
        let points: Vec<Vec<Option<(f64, f64)>>> = lines
            .iter()
            .map(|l| {
                l.points
                    .iter()
                    .map(|p| Some((Axis::of(params.log_x, p[0])?, Axis::of(params.log_y, p[1])?)))
                    .collect()
            })
            .collect();
        let all = || points.iter().flatten().flatten();
        let xs: Vec<f64> = all().map(|p| p.0).collect();
        let ys: Vec<f64> = all().map(|p| p.1).collect();
        let x = Axis::new("x", params.x_range, params.log_x, &xs, 0.03, 6)?;
        let y = Axis::new("y", params.y_range, params.log_y, &ys, 0.05, 5)?;
        Ok(Self { x, y, points })
    }

    fn bounds(&self) -> [f64; 4] {
        [self.x.lo, self.x.hi, self.y.lo, self.y.hi]
    }

    /// The visible runs of line `i`, clipped to the plot area (axis units).
    fn runs(&self, i: usize) -> Vec<Vec<(f64, f64)>> {
        let bx = self.bounds();
        let inside = |p: (f64, f64)| p.0 >= bx[0] && p.0 <= bx[1] && p.1 >= bx[2] && p.1 <= bx[3];
        let mut out: Vec<Vec<(f64, f64)>> = Vec::new();
        let mut prev: Option<(f64, f64)> = None;
        let mut open = false;
        for &p in &self.points[i] {
            match (prev, p) {
                (_, None) => open = false,
                (None, Some(q)) => {
                    open = inside(q);
                    if open {
                        out.push(vec![q]);
                    }
                }
                (Some(a), Some(q)) => match clip(a, q, bx) {
                    Some((s, e, s_cut, e_cut)) => {
                        if !open || s_cut {
                            out.push(vec![s]);
                        }
                        out.last_mut().expect("a run was just opened or is open").push(e);
                        open = !e_cut;
                    }
                    None => open = false,
                },
            }
            prev = p;
        }
        out
    }

    /// Where the legend, a box of `fw` × `fh` of the plot area (fractions of its width and
    /// height), covers the fewest data (points, and segments sampled every 1/40 of the area):
    /// the first with the fewest of upper right, upper left, lower right, lower left, the
    /// middles of the right, left, top and bottom sides, and the centre.
    fn legend_position(&self, fw: f64, fh: f64) -> SeriesLabelPosition {
        use SeriesLabelPosition::*;
        let (fw, fh) = (fw.min(1.0), fh.min(1.0));
        let span = |at: u8, size: f64| match at {
            0 => (0.0, size),
            1 => (0.5 - 0.5 * size, 0.5 + 0.5 * size),
            _ => (1.0 - size, 1.0),
        };
        // (position, x place, y place): 0 low/left, 1 middle, 2 high/right
        let places = [
            (UpperRight, 2, 2),
            (UpperLeft, 0, 2),
            (LowerRight, 2, 0),
            (LowerLeft, 0, 0),
            (MiddleRight, 2, 1),
            (MiddleLeft, 0, 1),
            (UpperMiddle, 1, 2),
            (LowerMiddle, 1, 0),
            (MiddleMiddle, 1, 1),
        ];
        let boxes: Vec<((f64, f64), (f64, f64))> = places.iter().map(|&(_, x, y)| (span(x, fw), span(y, fh))).collect();
        let mut count = vec![0usize; places.len()];
        let mut add = |fx: f64, fy: f64| {
            for (k, (bx, by)) in boxes.iter().enumerate() {
                count[k] += usize::from(fx >= bx.0 && fx <= bx.1 && fy >= by.0 && fy <= by.1);
            }
        };
        for i in 0..self.points.len() {
            for run in self.runs(i) {
                let f = |p: (f64, f64)| (self.x.frac(p.0), self.y.frac(p.1));
                let mut prev: Option<(f64, f64)> = None;
                for &p in &run {
                    let q = f(p);
                    if let Some(a) = prev {
                        let n = (((q.0 - a.0).abs().max((q.1 - a.1).abs())) * 40.0).ceil().clamp(1.0, 80.0) as usize;
                        for k in 1..=n {
                            let t = k as f64 / n as f64;
                            add(a.0 + t * (q.0 - a.0), a.1 + t * (q.1 - a.1));
                        }
                    } else {
                        add(q.0, q.1);
                    }
                    prev = Some(q);
                }
            }
        }
        let best = (0..places.len()).min_by_key(|&k| count[k]).expect("nine places");
        places[best].0.clone()
    }
}

fn drawing<E: std::fmt::Display>(e: E) -> AdapterError {
    AdapterError::input("plot", format!("drawing failed: {e}"))
}

fn check_params(params: &PlotParams) -> Result<(), AdapterError> {
    let (w, h) = (params.width, params.height);
    if w < MIN_SIZE[0] || h < MIN_SIZE[1] || w > MAX_SIDE || h > MAX_SIDE {
        return Err(AdapterError::input(
            "plot size",
            format!("at least {} × {} and at most {MAX_SIDE} pixels per side, got {w} × {h}", MIN_SIZE[0], MIN_SIZE[1]),
        ));
    }
    if params.line_width == 0 {
        return Err(AdapterError::input("line_width", "≥ 1 pixel"));
    }
    Ok(())
}

/// Draw the plot on `root` (any plotters backend).
fn draw<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, lines: &[Line], params: &PlotParams, lay: &Layout) -> Result<PlotInfo, AdapterError> {
    register_font()?;
    root.fill(&WHITE).map_err(drawing)?;
    // text sizes for 800 × 500, scaled with the picture
    let s = (params.width.min(params.height * 8 / 5) as f64 / 800.0).clamp(0.5, 8.0);
    let px = |p: f64| (p * s).round().max(8.0);
    let tick_font = || (FAMILY, px(15.0)).into_font().color(&TEXT_COLOR);
    let desc_font = || (FAMILY, px(17.0)).into_font().color(&TEXT_COLOR);
    let xfmt = |u: &f64| lay.x.label(*u);
    let yfmt = |u: &f64| lay.y.label(*u);
    // room for the longest y tick label (DejaVu digits are 0.64 em wide) and the axis name
    let longest = lay.y.bold.iter().map(|&u| lay.y.label(u).chars().count()).max().unwrap_or(1);
    let y_area = 0.64 * px(15.0) * longest as f64 + if params.y_label.is_some() { 1.6 * px(17.0) } else { 0.0 } + 12.0 * s;
    let x_area = 1.4 * px(15.0) + if params.x_label.is_some() { 1.5 * px(17.0) } else { 0.0 } + 10.0 * s;
    let mut builder = ChartBuilder::on(root);
    builder
        .margin_top((12.0 * s) as u32)
        .margin_right((22.0 * s) as u32)
        .margin_left((6.0 * s) as u32)
        .margin_bottom((6.0 * s) as u32)
        .x_label_area_size(x_area as u32)
        .y_label_area_size(y_area as u32);
    if let Some(t) = &params.title {
        // 20 px at 800 × 500, smaller (to 10 px) when the title would not fit the width
        let room = params.width as f64 - 24.0 * s;
        let (tw, _) = root.estimate_text_size(t, &(FAMILY, px(20.0)).into_font().color(&TEXT_COLOR)).map_err(drawing)?;
        let size = if tw as f64 > room { (px(20.0) * room / tw as f64).floor().max(10.0) } else { px(20.0) };
        builder.caption(t, (FAMILY, size).into_font().color(&TEXT_COLOR));
    }
    let mut chart = builder.build_cartesian_2d(lay.x.clone(), lay.y.clone()).map_err(drawing)?;
    let mut mesh = chart.configure_mesh();
    mesh.x_label_formatter(&xfmt)
        .y_label_formatter(&yfmt)
        .bold_line_style(GRID_COLOR)
        .light_line_style(LIGHT_GRID_COLOR)
        .axis_style(BLACK)
        .label_style(tick_font())
        .axis_desc_style(desc_font());
    if let Some(l) = &params.x_label {
        mesh.x_desc(l);
    }
    if let Some(l) = &params.y_label {
        mesh.y_desc(l);
    }
    mesh.draw().map_err(drawing)?;

    let lw = params.line_width as u32;
    let radius = (3.0 * s).round() as i32 + (lw as i32) / 2;
    let bx = lay.bounds();
    let labelled = lines.iter().filter(|l| l.label.is_some()).count();
    let mut entries = 0;
    for (i, line) in lines.iter().enumerate() {
        let c = RGBColor(line.color[0], line.color[1], line.color[2]);
        let stroke = ShapeStyle { color: c.to_rgba(), filled: false, stroke_width: lw };
        if line.joined {
            for run in lay.runs(i) {
                if run.len() > 1 {
                    chart.draw_series(LineSeries::new(run, stroke)).map_err(drawing)?;
                }
            }
        }
        if line.markers {
            let visible = lay.points[i]
                .iter()
                .flatten()
                .filter(|p| p.0 >= bx[0] && p.0 <= bx[1] && p.1 >= bx[2] && p.1 <= bx[3])
                .map(|&p| Circle::new(p, radius, c.filled()));
            chart.draw_series(visible).map_err(drawing)?;
        }
        let Some(label) = &line.label else { continue };
        if entries == MAX_LEGEND_ENTRIES {
            continue;
        }
        entries += 1;
        let (join, mark) = (line.joined, line.markers);
        let text = if entries == MAX_LEGEND_ENTRIES && labelled > MAX_LEGEND_ENTRIES {
            format!("{label} … ({} more lines)", labelled - MAX_LEGEND_ENTRIES + 1)
        } else {
            label.clone()
        };
        let len = (24.0 * s) as i32;
        chart
            .draw_series(std::iter::empty::<PathElement<(f64, f64)>>())
            .map_err(drawing)?
            .label(text)
            .legend(move |(x, y)| {
                let hidden = ShapeStyle { color: c.mix(0.0), filled: false, stroke_width: 0 };
                EmptyElement::at((x, y))
                    + PathElement::new(vec![(0, 0), (len, 0)], if join { stroke } else { hidden })
                    + Circle::new((len / 2, 0), if mark { radius } else { 0 }, if mark { c.filled() } else { hidden })
            });
    }
    // the frame (plotters draws the left and bottom axes only)
    chart
        .plotting_area()
        .draw(&Rectangle::new([(lay.x.lo, lay.y.lo), (lay.x.hi, lay.y.hi)], BLACK.stroke_width(1)))
        .map_err(drawing)?;
    if entries > 0 {
        // the legend box as plotters draws it: a sample 30 px wide and the widest label, a row
        // of about 1.4 font sizes per entry, margins of 8 px
        let font = tick_font();
        let mut widest = 0u32;
        for l in lines.iter().filter_map(|l| l.label.as_ref()).take(MAX_LEGEND_ENTRIES) {
            widest = widest.max(root.estimate_text_size(l, &font).map_err(drawing)?.0);
        }
        let (xr, yr) = chart.plotting_area().get_pixel_range();
        let fw = (f64::from(widest) + 30.0 * s + 24.0 * s) / f64::from((xr.end - xr.start).max(1));
        let fh = (entries as f64 * 1.4 * px(15.0) + 24.0 * s) / f64::from((yr.end - yr.start).max(1));
        chart
            .configure_series_labels()
            .position(lay.legend_position(fw, fh))
            .margin((8.0 * s) as u32)
            .legend_area_size((30.0 * s) as u32)
            .background_style(WHITE.mix(0.88))
            .border_style(RGBColor(160, 160, 160))
            .label_font(tick_font())
            .draw()
            .map_err(drawing)?;
    }
    let (xr, yr) = chart.plotting_area().get_pixel_range();
    let pix = |v: i32| v.max(0) as usize;
    Ok(PlotInfo {
        width: params.width,
        height: params.height,
        x_range: [lay.x.data(lay.x.lo), lay.x.data(lay.x.hi)],
        y_range: [lay.y.data(lay.y.lo), lay.y.data(lay.y.hi)],
        area: [pix(xr.start), pix(yr.start), pix(xr.end - 1), pix(yr.end - 1)],
        log_x: params.log_x,
        log_y: params.log_y,
        legend_entries: entries,
    })
}

/// Draw `lines` into an 8-bit RGB picture (rows top to bottom) and return it with its info (no
/// file written).
pub fn plot_rgb(lines: &[Line], params: &PlotParams) -> Result<(Vec<u8>, PlotInfo), AdapterError> {
    check_params(params)?;
    let lay = Layout::new(lines, params)?;
    let mut img = vec![255u8; 3 * params.width * params.height];
    let info = {
        let root = BitMapBackend::with_buffer(&mut img, (params.width as u32, params.height as u32)).into_drawing_area();
        let info = draw(&root, lines, params, &lay)?;
        root.present().map_err(drawing)?;
        info
    };
    Ok((img, info))
}

/// Draw `lines` as an SVG document and return its text with the info (no file written).
pub fn plot_svg(lines: &[Line], params: &PlotParams) -> Result<(String, PlotInfo), AdapterError> {
    check_params(params)?;
    let lay = Layout::new(lines, params)?;
    let mut svg = String::new();
    let info = {
        let root = SVGBackend::with_string(&mut svg, (params.width as u32, params.height as u32)).into_drawing_area();
        let info = draw(&root, lines, params, &lay)?;
        root.present().map_err(drawing)?;
        info
    };
    Ok((svg, info))
}

/// Plot as [`plot_rgb`] and write an 8-bit RGB PNG atomically (whatever the extension).
pub fn plot_png(path: &Path, lines: &[Line], params: &PlotParams) -> Result<PlotInfo, AdapterError> {
    let (img, info) = plot_rgb(lines, params)?;
    write_rgb_png(path, info.width, info.height, &img)?;
    Ok(info)
}

/// Plot and write `path` atomically as PNG or SVG, by its extension ([`PlotFormat::from_path`]).
pub fn plot_file(path: &Path, lines: &[Line], params: &PlotParams) -> Result<PlotInfo, AdapterError> {
    match PlotFormat::from_path(path)? {
        PlotFormat::Png => plot_png(path, lines, params),
        PlotFormat::Svg => {
            let (svg, info) = plot_svg(lines, params)?;
            atomic_write(path, svg.as_bytes())?;
            Ok(info)
        }
    }
}

/// Write `text` in the top-left corner of the 8-bit RGB picture `img` (`width × height`, rows
/// top to bottom), dark on a white box, at 1/25 of the shorter side (10 to 48 pixels): e.g. the
/// time on a movie frame.
pub fn stamp_text(img: &mut [u8], width: usize, height: usize, text: &str) -> Result<(), AdapterError> {
    if img.len() != 3 * width * height || width == 0 || height == 0 {
        return Err(AdapterError::input("stamp_text", format!("a {width} × {height} RGB picture of {} bytes, got {}", 3 * width * height, img.len())));
    }
    register_font()?;
    let px = (width.min(height) as f64 / 25.0).clamp(10.0, 48.0);
    let root = BitMapBackend::with_buffer(img, (width as u32, height as u32)).into_drawing_area();
    let font = (FAMILY, px).into_font().color(&TEXT_COLOR);
    let (tw, th) = root.estimate_text_size(text, &font).map_err(drawing)?;
    let pad = (0.3 * px).round() as i32;
    root.draw(&Rectangle::new([(0, 0), (tw as i32 + 2 * pad, th as i32 + 2 * pad)], WHITE.mix(0.85).filled())).map_err(drawing)?;
    root.draw(&Text::new(text.to_string(), (pad, pad), font)).map_err(drawing)?;
    root.present().map_err(drawing)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Tick labels: linear steps give as many decimals as the step needs; log labels are
    /// plain between 10⁻³ and 10⁵ and in exponent form beyond, without round-off digits.
    #[test]
    fn tick_labels() {
        assert_eq!(linear_label(0.30000000000000004, 0.1), "0.3");
        assert_eq!(linear_label(2.0, 0.5), "2.0");
        assert_eq!(linear_label(1e-12, 0.2), "0");
        assert_eq!(log_label(10f64.powf(-2.0)), "0.01");
        assert_eq!(log_label(10f64.powf(2f64.log10() + 4.0)), "20000");
        assert_eq!(log_label(1e-5), "1e-5");
        assert_eq!(log_label(10f64.powf(6.0)), "1e6");
    }

    /// Log ticks: decades over a wide range (every n-th, at most 8 for 6 asked: 24 decades give
    /// every fourth), 1-2-5 within two decades, nice linear values where 1-2-5 labels fewer
    /// than three; light lines at m·10ᵏ.
    #[test]
    fn log_ticks() {
        let axis = |lo: f64, hi: f64| Axis::new("x", Some([lo, hi]), true, &[], 0.0, 6).unwrap();
        let labels = |a: &Axis| a.bold.iter().map(|&u| a.label(u)).collect::<Vec<_>>();
        assert_eq!(labels(&axis(1e-3, 1e2)), ["0.001", "0.01", "0.1", "1", "10", "100"]);
        assert_eq!(labels(&axis(1.5, 60.0)), ["2", "5", "10", "20", "50"]);
        assert_eq!(labels(&axis(1e-12, 1e12)), ["1e-12", "1e-8", "1e-4", "1", "10000", "1e8", "1e12"]);
        assert_eq!(labels(&axis(3.0, 5.0)), ["3", "3.5", "4", "4.5", "5"]);
        assert_eq!(labels(&axis(18.0, 70.0)), ["20", "30", "40", "50", "60", "70"]);
        assert!(axis(1.0, 100.0).light.iter().any(|&u| (u - 3f64.log10()).abs() < 1e-12));
    }

    /// Clipping: a segment through the box is cut at both sides, one inside is kept whole, one
    /// outside is dropped.
    #[test]
    fn clipping() {
        let b = [0.0, 1.0, 0.0, 1.0];
        let (s, e, sc, ec) = clip((-1.0, 0.5), (2.0, 0.5), b).unwrap();
        assert!((s.0 - 0.0).abs() < 1e-15 && (e.0 - 1.0).abs() < 1e-15 && sc && ec);
        assert_eq!(clip((0.2, 0.2), (0.8, 0.9), b), Some(((0.2, 0.2), (0.8, 0.9), false, false)));
        assert_eq!(clip((2.0, 2.0), (3.0, 0.5), b), None);
    }
}
