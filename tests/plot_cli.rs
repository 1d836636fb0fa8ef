//! `dlm plot` with the real binary: one line per group in order of first appearance, coloured
//! in that order, and a group count that does not make it quadratic.

use adapters::plot::palette;
use adapters::render::read_rgb_png;
use std::process::Command;

fn dlm(args: &[&str]) -> (i32, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_dlm")).args(args).output().expect("dlm runs");
    (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stderr).to_string())
}

/// Three groups whose rows interleave: three lines, listed as they first appear (b, a, c), and
/// the picture holds each line's colour (palette 0, 1, 2 in that order); `--where` keeps one
/// group; an unknown `--group` column is an error naming it and the columns.
#[test]
fn groups_in_order_of_first_appearance() {
    let tmp = tempfile::tempdir().unwrap();
    let csv = tmp.path().join("t.csv");
    let mut text = String::from("code,x,y\n");
    for i in 0..20 {
        for (g, off) in [("b", 0.0), ("a", 10.0), ("c", 20.0)] {
            text += &format!("{g},{i},{}\n", off + i as f64 * 0.1);
        }
    }
    std::fs::write(&csv, text).unwrap();
    let png = tmp.path().join("t.png");
    let (c, err) = dlm(&["plot", csv.to_str().unwrap(), "--x", "x", "--y", "y", "--out", png.to_str().unwrap()]);
    assert_eq!(c, 0, "{err}");
    assert!(err.contains("3 lines (b, a, c)"), "{err}");
    let (_, _, img) = read_rgb_png(&png).unwrap();
    for k in 0..3 {
        let col = palette(k);
        assert!(img.chunks(3).any(|p| p == col), "no pixel of line {k}'s colour {col:?}");
    }
    assert!(!img.chunks(3).any(|p| p == palette(3)), "a fourth line's colour");
    let (c, err) = dlm(&["plot", csv.to_str().unwrap(), "--x", "x", "--y", "y", "--where", "code=a", "--out", png.to_str().unwrap()]);
    assert_eq!(c, 0, "{err}");
    assert!(err.contains("1 lines (a)"), "{err}");
    let (c, err) = dlm(&["plot", csv.to_str().unwrap(), "--x", "x", "--y", "y", "--group", "case", "--out", png.to_str().unwrap()]);
    assert_ne!(c, 0);
    assert!(err.contains("\"case\"") && err.contains("code, x, y") && !err.contains("panicked"), "{err}");
}

/// 50 000 groups of two rows each (the second rows in reverse order): every group is one line
/// of two points, and the closing message lists the first 12 groups and counts the rest instead
/// of listing 50 000 names. (A linear search of the keys per row made 200 000 groups take
/// minutes; the lookup is now a hash map. Not timed here: a slow machine must not fail it.)
#[test]
fn many_groups() {
    let tmp = tempfile::tempdir().unwrap();
    let csv = tmp.path().join("many.csv");
    let n = 50_000;
    let mut text = String::with_capacity(40 * n);
    text += "run,t,v\n";
    for i in 0..n {
        text += &format!("g{i},0,{i}\n");
    }
    for i in (0..n).rev() {
        text += &format!("g{i},1,{}\n", i + 1);
    }
    std::fs::write(&csv, text).unwrap();
    let png = tmp.path().join("many.png");
    let (c, err) = dlm(&["plot", csv.to_str().unwrap(), "--x", "t", "--y", "v", "--group", "run", "--out", png.to_str().unwrap()]);
    assert_eq!(c, 0, "{err}");
    assert!(err.contains(&format!("{n} lines (g0, g1, g2,")), "{err}");
    assert!(err.contains(&format!("… {n} groups in all")), "{err}");
    assert!(err.len() < 1000, "the message lists every group: {} bytes", err.len());
}

/// The options that make a plot readable, through the real binary, checked in the SVG it
/// writes: the title and axis names given, a legend naming the groups (`dpm` renamed by
/// `--label`), markers on `ours` (a circle per row) and markers alone for `dpm` (no polyline
/// of its colour, palette 1 = #FF7F0E); the default title and axis names are the column names;
/// `--logy` leaves out, and counts, a row with y = 0. Bad options fail naming the option and
/// what was expected, before anything is written: a `.gif`, a `--markers` line that does not
/// exist (listing the lines), a reversed `--xrange`, a `--label` without `=`.
#[test]
fn readable_plot_options() {
    let tmp = tempfile::tempdir().unwrap();
    let csv = tmp.path().join("sweep.csv");
    let mut text = String::from("code,u,voidage,cost\n");
    for (i, u) in [0.0, 1.5, 3.0, 5.0, 6.5].iter().enumerate() {
        text += &format!("ours,{u},{},{}\n", 0.4 + 0.02 * i as f64, 10f64.powi(i as i32));
        text += &format!("dpm,{u},{},{}\n", 0.41 + 0.03 * i as f64, if i == 0 { 0.0 } else { 3.0 * 10f64.powi(i as i32) });
    }
    std::fs::write(&csv, text).unwrap();
    let c = csv.to_str().unwrap();
    let svg = tmp.path().join("voidage.svg");
    let s = svg.to_str().unwrap();
    let (code, err) = dlm(&[
        "plot", c, "--x", "u", "--y", "voidage", "--out", s, "--title", "Voidage against U", "--xlabel", "U (cm/s)", "--ylabel",
        "voidage ε", "--markers", "ours", "--points", "dpm", "--label", "dpm=DPMFoam v1912",
    ]);
    assert_eq!(code, 0, "{err}");
    let text = std::fs::read_to_string(&svg).unwrap();
    for t in ["Voidage against U", "U (cm/s)", "voidage ε", "\nours\n", "\nDPMFoam v1912\n"] {
        assert!(text.contains(t), "the SVG lacks {t:?}");
    }
    assert!(!text.contains("\ndpm\n"), "the legend still says dpm");
    let count = |element: &str, attr: &str| text.split('<').filter(|e| e.starts_with(element) && e.contains(attr)).count();
    assert_eq!(count("circle", "fill=\"#1F77B4\""), 5 + 1, "ours: a marker per row and one in the legend");
    assert_eq!(count("circle", "fill=\"#FF7F0E\""), 5 + 1, "dpm: a marker per row and one in the legend");
    assert_eq!(count("polyline", "stroke=\"#1F77B4\""), 2, "ours: its line and its legend sample");
    assert_eq!(count("polyline", "stroke=\"#FF7F0E\""), 0, "dpm is drawn joined");

    let (code, err) = dlm(&["plot", c, "--x", "u", "--y", "cost", "--logy", "--out", s]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("--logy: 1 points with y ≤ 0 left out"), "{err}");
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.contains("cost against u") && text.contains("\n1000\n"), "default title, decade labels");

    let png = tmp.path().join("x.gif");
    for (args, names) in [
        (vec!["--out", png.to_str().unwrap()], vec!["x.gif", ".png or .svg"]),
        (vec!["--out", s, "--markers", "nope"], vec!["--markers nope", "ours, dpm"]),
        (vec!["--out", s, "--xrange", "2,1"], vec!["--xrange", "LO < HI"]),
        (vec!["--out", s, "--label", "ours"], vec!["--label ours", "LINE=TEXT"]),
    ] {
        let mut a = vec!["plot", c, "--x", "u", "--y", "voidage"];
        a.extend(args);
        let (code, err) = dlm(&a);
        assert_ne!(code, 0, "{a:?} succeeded");
        assert!(!err.contains("panicked"), "{err}");
        for n in names {
            assert!(err.contains(n), "{a:?}: the message lacks {n:?}: {err}");
        }
    }
    assert!(!png.exists());
}
