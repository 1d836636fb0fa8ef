//! `dlm plot CSV --x COL --y COL[,COL…] --out FILE.png|FILE.svg`: line plot of columns of a CSV
//! file (one line per y column and per value of the `--group` column, in the order they first
//! appear; colours `adapters::plot::palette` in that order), e.g. the tables of
//! scripts/fluidization-study. A title, axis names (default: the column names; give the units
//! with `--xlabel`/`--ylabel`), a legend naming each line (the group value, the column, or
//! `group: column`; renamed by `--label`), markers on the lines named by `--markers` (or
//! markers alone, `--points`), and logarithmic axes (`--logx`, `--logy`).

use adapters::plot::{Line, PlotFormat, PlotParams, palette, plot_file};
use anyhow::{Context, Result, bail};
use std::collections::HashMap;
use std::path::PathBuf;

/// Group names listed in the closing message; beyond this the rest are counted.
const LISTED_GROUPS: usize = 12;

#[derive(clap::Args)]
pub struct PlotArgs {
    /// CSV file with a header line.
    csv: PathBuf,
    /// Column along x.
    #[arg(long)]
    x: String,
    /// Columns along y (comma-separated).
    #[arg(long, value_delimiter = ',', required = true)]
    y: Vec<String>,
    /// Picture to write: `.png` or `.svg` (the extension says which).
    #[arg(long)]
    out: PathBuf,
    /// Title (default: "Y against X" from the column names).
    #[arg(long)]
    title: Option<String>,
    /// Name of the x axis, with its unit, e.g. "t (s)" (default: the x column).
    #[arg(long)]
    xlabel: Option<String>,
    /// Name of the y axis, with its unit (default: the y columns).
    #[arg(long)]
    ylabel: Option<String>,
    /// Logarithmic x axis (points with x ≤ 0 are left out, and counted).
    #[arg(long)]
    logx: bool,
    /// Logarithmic y axis (points with y ≤ 0 are left out, and counted).
    #[arg(long)]
    logy: bool,
    /// Range of the x axis (default: the data's).
    #[arg(long, value_name = "LO,HI", value_delimiter = ',', allow_hyphen_values = true)]
    xrange: Option<Vec<f64>>,
    /// Range of the y axis (default: the data's).
    #[arg(long, value_name = "LO,HI", value_delimiter = ',', allow_hyphen_values = true)]
    yrange: Option<Vec<f64>>,
    /// Lines drawn with a marker on every point: group values, y columns or legend names
    /// (comma-separated; `all`: every line).
    #[arg(long, value_delimiter = ',', value_name = "LINE,...")]
    markers: Vec<String>,
    /// Lines drawn as markers alone, not joined (measured or digitised points); as `--markers`.
    #[arg(long, value_delimiter = ',', value_name = "LINE,...")]
    points: Vec<String>,
    /// Legend text of a line (its group value, y column or legend name), e.g.
    /// `--label "fig5=ten Cate et al. (2002), Fig. 5"` (repeatable).
    #[arg(long, value_name = "LINE=TEXT")]
    label: Vec<String>,
    /// One line per value of this column (default `code` when the file has it).
    #[arg(long)]
    group: Option<String>,
    /// Keep only rows whose COL equals VALUE (numerically when both are numbers; repeatable).
    #[arg(long = "where", value_name = "COL=VALUE")]
    filter: Vec<String>,
}

/// Run `dlm plot`.
pub fn run(a: PlotArgs) -> Result<()> {
    PlotFormat::from_path(&a.out).with_context(|| format!("--out {}", a.out.display()))?;
    let text = std::fs::read_to_string(&a.csv)
        .with_context(|| format!("cannot read {}", a.csv.display()))?;
    let mut lines = text.lines();
    let Some(header) = lines.next() else {
        bail!("{}: empty file, expected a header line", a.csv.display());
    };
    let cols: Vec<&str> = header.split(',').map(str::trim).collect();
    let col = |name: &str| -> Result<usize> {
        cols.iter().position(|c| *c == name).with_context(|| {
            format!(
                "{}: no column {name:?} (columns: {})",
                a.csv.display(),
                cols.join(", ")
            )
        })
    };
    let xi = col(&a.x)?;
    let yi: Vec<usize> = a.y.iter().map(|y| col(y)).collect::<Result<_>>()?;
    let group = match &a.group {
        Some(g) => Some(col(g)?),
        None => cols.iter().position(|c| *c == "code"),
    };
    let mut filters = Vec::new();
    for f in &a.filter {
        let Some((k, v)) = f.split_once('=') else {
            bail!("--where {f}: expected COL=VALUE");
        };
        filters.push((col(k)?, v.to_string()));
    }
    let same = |cell: &str, v: &str| match (cell.parse::<f64>(), v.parse::<f64>()) {
        (Ok(a), Ok(b)) => a == b,
        _ => cell == v,
    };
    // Group keys in order of first appearance, found by a hash map (O(1) per row: a linear
    // search of the keys made 200 000 groups take minutes).
    let mut keys: Vec<String> = Vec::new();
    let mut index: HashMap<String, usize> = HashMap::new();
    let mut series: Vec<Vec<Vec<[f64; 2]>>> = Vec::new();
    for (n, line) in lines.enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let cells: Vec<&str> = line.split(',').map(str::trim).collect();
        if cells.len() != cols.len() {
            bail!(
                "{}: line {}: {} fields, the header has {}",
                a.csv.display(),
                n + 2,
                cells.len(),
                cols.len()
            );
        }
        if !filters.iter().all(|(k, v)| same(cells[*k], v)) {
            continue;
        }
        let key = group.map_or("", |g| cells[g]);
        let gi = match index.get(key) {
            Some(&i) => i,
            None => {
                index.insert(key.to_string(), keys.len());
                keys.push(key.to_string());
                series.push(vec![Vec::new(); yi.len()]);
                keys.len() - 1
            }
        };
        let num = |i: usize| -> Result<f64> {
            let s = cells[i];
            if s.eq_ignore_ascii_case("nan") {
                return Ok(f64::NAN);
            }
            s.parse().with_context(|| {
                format!(
                    "{}: line {}: column {:?}: expected a number, got {s:?}",
                    a.csv.display(),
                    n + 2,
                    cols[i]
                )
            })
        };
        let x = num(xi)?;
        for (j, &y) in yi.iter().enumerate() {
            series[gi][j].push([x, num(y)?]);
        }
    }
    // One line per group and y column, named for the legend: the group value when there is one
    // y column, the column when there is no group, else `group: column`.
    let grouped = group.is_some();
    let mut out = Vec::new();
    let mut names: Vec<(String, String, String)> = Vec::new(); // (group, column, legend name)
    for (gi, s) in series.into_iter().enumerate() {
        for (j, pts) in s.into_iter().enumerate() {
            if pts.iter().any(|p| p[1].is_finite()) {
                let name = match (grouped, a.y.len()) {
                    (true, 1) => keys[gi].clone(),
                    (false, _) => a.y[j].clone(),
                    (true, _) => format!("{}: {}", keys[gi], a.y[j]),
                };
                names.push((keys[gi].clone(), a.y[j].clone(), name.clone()));
                out.push(Line::new(pts, palette(gi * a.y.len() + j)).labelled(name));
            }
        }
    }
    if out.is_empty() {
        bail!("{}: no rows with finite values to plot", a.csv.display());
    }
    // --markers, --points, --label: each name must pick at least one line
    let all_names = || names.iter().map(|n| n.2.as_str()).collect::<Vec<_>>().join(", ");
    let picks = |opt: &str, name: &str| -> Result<Vec<usize>> {
        let hit: Vec<usize> = (0..names.len())
            .filter(|&i| name == "all" || [&names[i].0, &names[i].1, &names[i].2].iter().any(|n| n.as_str() == name))
            .collect();
        if hit.is_empty() {
            bail!("{opt} {name}: no such line (the lines: {}; or a group value or y column)", all_names());
        }
        Ok(hit)
    };
    for m in &a.markers {
        for i in picks("--markers", m)? {
            out[i].markers = true;
        }
    }
    for m in &a.points {
        for i in picks("--points", m)? {
            out[i].markers = true;
            out[i].joined = false;
        }
    }
    let mut renamed = false;
    for l in &a.label {
        let Some((k, v)) = l.split_once('=') else {
            bail!("--label {l}: expected LINE=TEXT");
        };
        for i in picks("--label", k)? {
            out[i].label = Some(v.to_string());
        }
        renamed = true;
    }
    // a single line is named by its axis, not by a legend (unless renamed)
    if out.len() == 1 && !renamed {
        out[0].label = None;
    }
    for (log, axis, k) in [(a.logx, "x", 0), (a.logy, "y", 1)] {
        if log {
            let dropped = out.iter().flat_map(|l| &l.points).filter(|p| p[k].is_finite() && p[k] <= 0.0).count();
            if dropped > 0 {
                eprintln!("warning: --log{axis}: {dropped} points with {axis} ≤ 0 left out");
            }
        }
    }
    let range = |r: &Option<Vec<f64>>, opt: &str| -> Result<Option<[f64; 2]>> {
        match r.as_deref() {
            None => Ok(None),
            Some(&[lo, hi]) if lo.is_finite() && hi.is_finite() && lo < hi => Ok(Some([lo, hi])),
            Some(v) => bail!("{opt}: LO,HI with LO < HI, got {v:?}"),
        }
    };
    let params = PlotParams {
        x_range: range(&a.xrange, "--xrange")?,
        y_range: range(&a.yrange, "--yrange")?,
        title: Some(a.title.clone().unwrap_or_else(|| format!("{} against {}", a.y.join(", "), a.x))),
        x_label: Some(a.xlabel.clone().unwrap_or_else(|| a.x.clone())),
        y_label: Some(a.ylabel.clone().unwrap_or_else(|| a.y.join(", "))),
        log_x: a.logx,
        log_y: a.logy,
        ..PlotParams::default()
    };
    plot_file(&a.out, &out, &params).with_context(|| format!("cannot write {}", a.out.display()))?;
    let names: &[String] = if grouped { &keys } else { &a.y };
    let mut listed = names.iter().take(LISTED_GROUPS).cloned().collect::<Vec<_>>().join(", ");
    if keys.len() > LISTED_GROUPS {
        listed += &format!(", … {} groups in all", keys.len());
    }
    eprintln!("{}: {} lines ({listed}) → {}", a.csv.display(), out.len(), a.out.display());
    Ok(())
}
