//! What `dlm render` builds on: the VTK readers round-trip the writers, a 3D field cut by a
//! plane normal to any axis, and the line plots (PNG and SVG: title, axis names, legend,
//! markers, log axes).

use adapters::plot::{Line, PlotParams, palette, plot_file, plot_png, plot_rgb, plot_svg, stamp_text};
use adapters::render::{PlaneCut, SlicePlane, slice_3d};
use adapters::vtk::read::{read_image_data, read_image_data_arrays, read_poly_data, read_series};
use adapters::vtk::{SeriesWriter, write_image_data};
use adapters::{AdapterError, CellField, ParticleFrame};
use dlm_core::grid::MacGrid;
use dlm_core::{D2, D3, Dim};

/// A smooth, sign-changing test value for cell `c`, component `k`.
fn value(c: usize, k: usize) -> f64 {
    ((c as f64) * 0.37 + k as f64).sin() * 10f64.powi(k as i32 - 1) + 1e-7 * c as f64
}

fn particles() -> ParticleFrame {
    let n = 5;
    let v3 = |i: usize, s: f64| [s * i as f64 + 0.1, -s * 0.3 * i as f64, s * 1e-9 + 0.2];
    ParticleFrame {
        id: vec![0, 7, u64::MAX - 3, 2, 1 << 60],
        position: (0..n).map(|i| v3(i, 0.013)).collect(),
        radius: (0..n).map(|i| 0.01 + 1e-3 * i as f64).collect(),
        velocity: (0..n).map(|i| v3(i, -1.7)).collect(),
        angular_velocity: (0..n).map(|i| v3(i, 3.1e4)).collect(),
        force: (0..n).map(|i| v3(i, 1e-12)).collect(),
    }
}

/// Fields written by `SeriesWriter::write_fields` (velocity with D components, pressure,
/// vorticity with 1 (2D) or 3 (3D) components, solid fraction) read back through the `.pvd`
/// with the same grid (n, h, origin) and every value within 1e-12 (relative to max(1, |v|));
/// 2D velocity reads as 3 components with a zero third one.
fn fields_round_trip<D: Dim>() {
    let dir = tempfile::tempdir().unwrap();
    let n = [7, 5, 3];
    let grid = MacGrid::<D>::new(&n, 0.0123, &[-0.5, 0.25, 1.0 / 3.0]);
    let nc = grid.num_cells();
    let comp = |k: usize| -> Vec<f64> { (0..nc).map(|c| value(c, k)).collect() };
    let (u, v, w, p, a) = (comp(0), comp(1), comp(2), comp(3), comp(4));
    let (wx, wy) = (comp(5), comp(6));
    let mut fields = vec![if D::N == 2 {
        CellField::vector2("velocity", [&u, &v])
    } else {
        CellField::vector3("velocity", [&u, &v, &w])
    }];
    fields.push(CellField::scalar("pressure", &p));
    fields.push(if D::N == 2 {
        CellField::scalar("vorticity", &a)
    } else {
        CellField::vector3("vorticity", [&wx, &wy, &a])
    });
    fields.push(CellField::scalar("solid_fraction", &w));
    let mut s = SeriesWriter::new(dir.path().join("vtk"), "fluid").unwrap();
    s.write_fields(0.0, &grid, &fields).unwrap();
    s.write_fields(0.125, &grid, &fields).unwrap();
    let series = read_series(&dir.path().join("vtk/fluid.pvd")).unwrap();
    assert_eq!(series.len(), 2);
    assert_eq!((series[1].index, series[1].time), (1, 0.125));
    let img = read_image_data(&series[1].path).unwrap();
    assert_eq!(img.dimension, D::N);
    let g = img.grid::<D>().unwrap();
    assert_eq!((g.n, g.h, g.origin), (grid.n, grid.h, grid.origin));
    assert!(img.grid::<D3>().is_err() || D::N == 3);
    let close = |a: &[f64], b: &[f64], what: &str| {
        assert_eq!(a.len(), b.len(), "{what}");
        for (i, (x, y)) in a.iter().zip(b).enumerate() {
            assert!(
                (x - y).abs() <= 1e-12 * y.abs().max(1.0),
                "{what}[{i}]: {x} vs {y}"
            );
        }
    };
    let vel = img.field("velocity").unwrap();
    assert_eq!(vel.components, 3);
    close(&vel.component(0), &u, "u");
    close(&vel.component(1), &v, "v");
    let zero = vec![0.0; nc];
    close(&vel.component(2), if D::N == 2 { &zero } else { &w }, "w");
    close(&img.field("pressure").unwrap().values, &p, "p");
    close(
        &img.field("solid_fraction").unwrap().values,
        &w,
        "solid_fraction",
    );
    let vort = img.field("vorticity").unwrap();
    if D::N == 2 {
        assert_eq!(vort.components, 1);
        close(&vort.values, &a, "vorticity");
    } else {
        assert_eq!(vort.components, 3);
        close(&vort.component(0), &wx, "wx");
        close(&vort.component(1), &wy, "wy");
        close(&vort.component(2), &a, "wz");
    }
    let speed: Vec<f64> = (0..nc)
        .map(|c| (u[c] * u[c] + v[c] * v[c] + if D::N == 3 { w[c] * w[c] } else { 0.0 }).sqrt())
        .collect();
    close(&vel.magnitude(), &speed, "speed");
    let only = read_image_data_arrays(&series[1].path, &["pressure"]).unwrap();
    assert_eq!(only.cell_data.len(), 1);
    close(&only.field("pressure").unwrap().values, &p, "p (alone)");
    let e = read_image_data_arrays(&series[1].path, &["nope"])
        .unwrap_err()
        .to_string();
    assert!(e.contains("fluid_000001.vti") && e.contains("nope"), "{e}");
    let e = img.field("nope").unwrap_err().to_string();
    assert!(e.contains("fluid_000001.vti") && e.contains("nope"), "{e}");
}

#[test]
fn fields_round_trip_2d() {
    fields_round_trip::<D2>();
}

#[test]
fn fields_round_trip_3d() {
    fields_round_trip::<D3>();
}

/// Particles written by `SeriesWriter::write_particles` read back identical: ids exactly
/// (including ones above 2⁵³), positions, radii, velocities, angular velocities and forces to
/// 1e-12 (relative); an empty frame reads back empty.
#[test]
fn particles_round_trip() {
    let dir = tempfile::tempdir().unwrap();
    let p = particles();
    let mut s = SeriesWriter::new(dir.path(), "particles").unwrap();
    s.write_particles(0.5, &p).unwrap();
    s.write_particles(0.75, &ParticleFrame::default()).unwrap();
    let series = read_series(&dir.path().join("particles.pvd")).unwrap();
    let q = read_poly_data(&series[0].path).unwrap();
    assert_eq!(q.id, p.id);
    let close = |a: &[[f64; 3]], b: &[[f64; 3]]| {
        for (x, y) in a.iter().flatten().zip(b.iter().flatten()) {
            assert!((x - y).abs() <= 1e-12 * y.abs().max(1e-300), "{x} vs {y}");
        }
    };
    close(&q.position, &p.position);
    close(&q.velocity, &p.velocity);
    close(&q.angular_velocity, &p.angular_velocity);
    close(&q.force, &p.force);
    assert_eq!(q.radius, p.radius);
    assert!(read_poly_data(&series[1].path).unwrap().is_empty());
}

fn expect_err(r: Result<impl std::fmt::Debug, AdapterError>, names: &[&str]) {
    let e = r.expect_err("an error").to_string();
    for n in names {
        assert!(e.contains(n), "message lacks `{n}`: {e}");
    }
}

/// Bad files give errors naming the file (and the array or attribute): a `.vti` truncated
/// anywhere in its appended data or head, a missing file, a `.vtp` read as `.vti`, an empty or
/// missing `.pvd`.
#[test]
fn bad_files_name_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let grid = MacGrid::<D2>::new(&[6, 4], 0.1, &[0.0, 0.0]);
    let p = vec![1.5; 24];
    let path = dir.path().join("f.vti");
    write_image_data(
        &path,
        &grid,
        &[
            CellField::scalar("pressure", &p),
            CellField::scalar("vorticity", &p),
        ],
    )
    .unwrap();
    let bytes = std::fs::read(&path).unwrap();
    let cut = dir.path().join("cut.vti");
    // cut inside the second array, inside the first, just after `_`, and inside the head
    for keep in [
        bytes.len() - 40,
        bytes.len() - 250,
        bytes.len() - 2 * 200 - 30,
        100,
    ] {
        std::fs::write(&cut, &bytes[..keep]).unwrap();
        expect_err(read_image_data(&cut), &["cut.vti"]);
    }
    std::fs::write(&cut, &bytes[..bytes.len() - 40]).unwrap();
    expect_err(
        read_image_data(&cut),
        &["cut.vti", "vorticity", "truncated"],
    );
    expect_err(
        read_image_data(&dir.path().join("missing.vti")),
        &["missing.vti"],
    );
    let vtp = dir.path().join("p.vtp");
    adapters::vtk::write_poly_data(&vtp, &particles()).unwrap();
    expect_err(read_image_data(&vtp), &["p.vtp", "ImageData"]);
    expect_err(read_poly_data(&path), &["f.vti", "PolyData"]);
    let pvd = dir.path().join("empty.pvd");
    std::fs::write(
        &pvd,
        "<VTKFile type=\"Collection\"><Collection>\n</Collection></VTKFile>\n",
    )
    .unwrap();
    expect_err(read_series(&pvd), &["empty.pvd"]);
    expect_err(read_series(&dir.path().join("none.pvd")), &["none.pvd"]);
}

/// Slicing a 3D field f = i + 10 j + 100 k (cell indices) by planes normal to x, y and z
/// gives the cell layer containing the plane, with the picture axes (y, z), (x, z), (x, y);
/// a sphere of radius 0.1 at distance 0.06 from the plane becomes a disk of radius 0.08 at its
/// in-plane position; spheres farther than their radius are dropped; the default plane is
/// the mid-plane normal to the thinnest axis; a plane outside the box is an error.
#[test]
fn slices_normal_to_each_axis() {
    let g = MacGrid::<D3>::new(&[8, 6, 4], 0.05, &[1.0, 2.0, 3.0]);
    let f: Vec<f64> = (0..g.num_cells())
        .map(|c| {
            let [i, j, k] = MacGrid::<D3>::unidx(g.n, c);
            (i + 10 * j + 100 * k) as f64
        })
        .collect();
    let centre = [1.2, 2.15, 3.1];
    let p = ParticleFrame::at_rest(vec![centre, [1.0, 2.0, 3.0]], vec![0.1, 0.01]);
    for axis in 0..3 {
        let value = centre[axis] + 0.06;
        let PlaneCut {
            grid: g2,
            field: f2,
            particles: q,
        } = slice_3d(&g, &f, Some(&p), SlicePlane { axis, value }).unwrap();
        let [ax, ay] = SlicePlane { axis, value }.picture_axes();
        assert_eq!(g2.n, [g.n[ax], g.n[ay], 1]);
        assert_eq!(
            (g2.origin[0], g2.origin[1], g2.h),
            (g.origin[ax], g.origin[ay], g.h)
        );
        let layer = ((value - g.origin[axis]) / g.h).floor() as usize;
        for j in 0..g2.n[1] {
            for i in 0..g2.n[0] {
                let mut c = [0; 3];
                c[ax] = i;
                c[ay] = j;
                c[axis] = layer;
                assert_eq!(f2[i + g2.n[0] * j], (c[0] + 10 * c[1] + 100 * c[2]) as f64);
            }
        }
        let q = q.unwrap();
        assert_eq!(q.len(), 1, "axis {axis}");
        assert!((q.radius[0] - 0.08).abs() < 1e-12);
        assert_eq!(q.position[0], [centre[ax], centre[ay], 0.0]);
    }
    let mid = SlicePlane::thinnest_mid_plane(&g);
    assert!(mid.axis == 2 && (mid.value - 3.1).abs() < 1e-12, "{mid:?}");
    assert!(
        slice_3d(
            &g,
            &f,
            None,
            SlicePlane {
                axis: 0,
                value: 0.9
            }
        )
        .is_err()
    );
    assert!(
        slice_3d(
            &g,
            &f[1..],
            None,
            SlicePlane {
                axis: 0,
                value: 1.1
            }
        )
        .is_err()
    );
}

/// The colour of pixel (column, row) of an RGB picture `w` pixels wide.
fn pixel(img: &[u8], w: usize, c: usize, r: usize) -> [u8; 3] {
    let i = 3 * (r * w + c);
    [img[i], img[i + 1], img[i + 2]]
}

/// Whether a pixel within `reach` pixels of the fractional point `p` has colour `c` (the
/// rasterised line may sit a pixel off the exact point).
fn near(img: &[u8], w: usize, p: [f64; 2], reach: i64, c: [u8; 3]) -> bool {
    let (c0, r0) = (p[0].round() as i64, p[1].round() as i64);
    (-reach..=reach).any(|dy| (-reach..=reach).any(|dx| pixel(img, w, (c0 + dx) as usize, (r0 + dy) as usize) == c))
}

/// Dark (text) pixels in the rows `rows` and columns `cols` of a picture `w` wide.
fn dark(img: &[u8], w: usize, rows: std::ops::Range<usize>, cols: std::ops::Range<usize>) -> usize {
    rows.flat_map(|r| cols.clone().map(move |c| (c, r))).filter(|&(c, r)| pixel(img, w, c, r).iter().all(|&v| v < 100)).count()
}

/// A plot has the requested size; the line y = 2x from (0, 0) to (1, 2) with fixed ranges
/// lights the pixels at `to_pixel` of its points (checked at 9 points inside the frame, within a
/// pixel) and leaves a point far from it (and from the grid lines) white; a bad size is an
/// error.
#[test]
fn line_plot_draws_where_the_data_are() {
    let line = Line::new((0..=10).map(|i| [i as f64 * 0.1, i as f64 * 0.2]).collect(), [200, 0, 0]);
    let params = PlotParams {
        width: 640,
        height: 400,
        x_range: Some([0.0, 1.0]),
        y_range: Some([0.0, 2.0]),
        line_width: 2,
        ..Default::default()
    };
    let (img, info) = plot_rgb(std::slice::from_ref(&line), &params).unwrap();
    assert_eq!((info.width, info.height, img.len()), (640, 400, 640 * 400 * 3));
    for k in 1..10 {
        let x = k as f64 * 0.1;
        assert!(near(&img, 640, info.to_pixel(x, 2.0 * x), 1, [200, 0, 0]), "point {k}");
    }
    let [c, r] = info.to_pixel(0.75, 0.3);
    assert_eq!(pixel(&img, 640, c.round() as usize, r.round() as usize), [255, 255, 255]);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("p.png");
    plot_png(&path, std::slice::from_ref(&line), &PlotParams::default()).unwrap();
    let dec = png::Decoder::new(std::fs::File::open(&path).unwrap()).read_info().unwrap();
    assert_eq!((dec.info().width, dec.info().height), (800, 500));
    assert!(plot_rgb(&[line], &PlotParams { width: 10, ..Default::default() }).is_err());
}

/// What makes a plot readable: the title and both axis names are drawn as text (dark pixels
/// above the plot area, none without a title; more dark pixels below and left of the plot area
/// than without the axis names, whose tick labels are the same); a labelled line and a
/// labelled set of markers give a legend of two entries, drawn in the corner the data leave
/// free (the data fill the upper right, so the legend box, grey border (160, 160, 160), sits
/// in the upper left); markers are filled disks around their points and are not joined (the
/// midpoint between two far markers stays white); a line clipped by a fixed range draws
/// nothing outside the plot area.
#[test]
fn title_axis_names_legend_and_markers() {
    // a curve in the upper right half, and measured points on it
    let curve = Line::new((0..=50).map(|i| [0.5 + i as f64 * 0.01, 0.5 + i as f64 * 0.01]).collect(), palette(0)).labelled("model");
    let measured = Line::new(vec![[0.55, 0.9], [0.95, 0.6]], palette(1)).labelled("measured").points_only();
    let base = PlotParams { x_range: Some([0.0, 1.0]), y_range: Some([0.0, 1.0]), ..Default::default() };
    let named = PlotParams {
        title: Some("Settling of one sphere".into()),
        x_label: Some("t (s)".into()),
        y_label: Some("gap / d".into()),
        ..base.clone()
    };
    let lines = [curve, measured];
    let (img, info) = plot_rgb(&lines, &named).unwrap();
    let (bare, binfo) = plot_rgb(&lines, &base).unwrap();
    let [l, t, r, b] = info.area;
    let w = 800;
    assert!(dark(&img, w, 0..t - 2, l..r) > 100, "no title text above the plot area");
    assert_eq!(dark(&bare, w, 0..binfo.area[1] - 2, binfo.area[0]..binfo.area[2]), 0, "text above the plot area without a title");
    let [bl, _, br, bb] = binfo.area;
    let (x_named, x_bare) = (dark(&img, w, b + 1..500, l..r), dark(&bare, w, bb + 1..500, bl..br));
    let (y_named, y_bare) = (dark(&img, w, 0..500, 0..l - 1), dark(&bare, w, 0..500, 0..bl - 1));
    assert!(x_named > x_bare + 20, "no x axis name: {x_named} dark pixels below the area against {x_bare}");
    assert!(y_named > y_bare + 20, "no y axis name: {y_named} dark pixels left of the area against {y_bare}");
    assert_eq!(info.legend_entries, 2);
    let grey = [160, 160, 160];
    let count = |cols: std::ops::Range<usize>, rows: std::ops::Range<usize>| {
        rows.flat_map(|y| cols.clone().map(move |x| (x, y))).filter(|&(x, y)| pixel(&img, w, x, y) == grey).count()
    };
    let (mx, my) = ((l + r) / 2, (t + b) / 2);
    assert!(count(l..mx, t..my) > 100, "no legend box in the upper left");
    assert_eq!(count(mx..r, t..b) + count(l..mx, my..b), 0, "a legend border outside the upper left");
    // markers: a filled disk around each point (its centre and 2 px off in each direction)
    for p in [[0.55, 0.9], [0.95, 0.6]] {
        let [c, rr] = info.to_pixel(p[0], p[1]);
        for (dx, dy) in [(0.0, 0.0), (2.0, 0.0), (-2.0, 0.0), (0.0, 2.0), (0.0, -2.0)] {
            assert!(near(&img, w, [c + dx, rr + dy], 0, palette(1)), "marker at {p:?}, offset ({dx}, {dy})");
        }
    }
    let [c, rr] = info.to_pixel(0.75, 0.75);
    assert!(!near(&img, w, [c, rr], 2, palette(1)), "the markers are joined");
    // clipping: y = x from -1 to 2 in the range [0, 1]²
    let long = Line::new(vec![[-1.0, -1.0], [2.0, 2.0]], [200, 0, 0]);
    let (img, info) = plot_rgb(&[long], &base).unwrap();
    let [l, t, r, b] = info.area;
    for row in 0..500 {
        for col in 0..800 {
            if pixel(&img, w, col, row) == [200, 0, 0] {
                assert!(col + 2 >= l && col <= r + 2 && row + 2 >= t && row <= b + 2, "line pixel ({col}, {row}) outside the area {:?}", info.area);
            }
        }
    }
    assert!(near(&img, w, info.to_pixel(0.5, 0.5), 1, [200, 0, 0]));
}

/// Log axes: y = 10ˣ over x = 0…4 on a log y axis is a straight line (each point where
/// `to_pixel` puts it, within a pixel, and `to_pixel` of y = 10ᵏ is evenly spaced); the
/// labelled ticks are the decades, where plotters draws its grid lines (the grid colour
/// (215, 215, 215) in the row of y = 100, away from the data); no positive value on a log axis,
/// or a range reaching 0, is an error naming the axis.
#[test]
fn logarithmic_axes() {
    let line = Line::new((0..=40).map(|i| [i as f64 * 0.1, 10f64.powf(i as f64 * 0.1)]).collect(), [200, 0, 0]);
    let params = PlotParams { log_y: true, y_label: Some("y".into()), ..Default::default() };
    let (img, info) = plot_rgb(std::slice::from_ref(&line), &params).unwrap();
    assert!(info.log_y && !info.log_x);
    assert!(info.y_range[0] > 0.0 && info.y_range[0] < 1.0 && info.y_range[1] > 1e4, "{:?}", info.y_range);
    for i in [3, 10, 20, 30, 37] {
        let x = i as f64 * 0.1;
        assert!(near(&img, 800, info.to_pixel(x, 10f64.powf(x)), 1, [200, 0, 0]), "point {i}");
    }
    let rows: Vec<f64> = (0..5).map(|k| info.to_pixel(0.0, 10f64.powi(k))[1]).collect();
    for k in 1..4 {
        assert!(((rows[k + 1] - rows[k]) - (rows[k] - rows[k - 1])).abs() < 1e-9, "decades evenly spaced");
    }
    // the grid line of y = 100 in the right third (the line is at 100 near x = 2)
    let row = rows[2].round() as usize;
    let [_, _, r, _] = info.area;
    let grid = (r - 150..r - 5).filter(|&c| pixel(&img, 800, c, row) == [215, 215, 215]).count();
    assert!(grid > 100, "no grid line at y = 100 (row {row}): {grid} grid pixels");
    let e = plot_rgb(&[Line::new(vec![[0.0, -1.0], [1.0, 0.0]], [0; 3])], &params).unwrap_err().to_string();
    assert!(e.contains("log_y") && e.contains("positive"), "{e}");
    let e = plot_rgb(&[line], &PlotParams { log_x: true, x_range: Some([0.0, 4.0]), ..Default::default() }).unwrap_err().to_string();
    assert!(e.contains("x_range") && e.contains("lo > 0"), "{e}");
}

/// SVG output: `plot_file` on `.svg` writes an SVG document of the requested size holding the
/// title (escaped: `<` and `&` as entities), the axis names and the legend names as text, one
/// polyline per joined line and a circle per marker; `.png` writes a PNG; another extension is
/// an error naming the file; with more than 12 labelled lines the legend has 12 entries and
/// says how many lines it leaves out.
#[test]
fn svg_and_formats() {
    let dir = tempfile::tempdir().unwrap();
    let lines = [
        Line::new(vec![[0.0, 1.0], [1.0, 2.0], [2.0, 1.5]], palette(0)).labelled("ours").with_markers(),
        Line::new(vec![[0.0, 1.2], [2.0, 1.7]], palette(1)).labelled("DPMFoam"),
    ];
    let params = PlotParams {
        width: 640,
        height: 400,
        title: Some("bed height: a < b & c".into()),
        x_label: Some("U (cm/s)".into()),
        y_label: Some("H (cm)".into()),
        ..Default::default()
    };
    let svg_path = dir.path().join("p.svg");
    let info = plot_file(&svg_path, &lines, &params).unwrap();
    assert_eq!(info.legend_entries, 2);
    let svg = std::fs::read_to_string(&svg_path).unwrap();
    assert!(svg.starts_with("<svg width=\"640\" height=\"400\""), "{}", &svg[..100]);
    for text in ["bed height: a &lt; b &amp; c", "U (cm/s)", "H (cm)", "ours", "DPMFoam"] {
        assert!(svg.contains(text), "the SVG lacks {text:?}");
    }
    // palette 0 = #1F77B4, palette 1 = #FF7F0E
    let count = |element: &str, attr: &str| svg.split('<').filter(|e| e.starts_with(element) && e.contains(attr)).count();
    assert_eq!(count("polyline", "stroke=\"#1F77B4\""), 2, "the line with markers and its legend sample");
    assert_eq!(count("polyline", "stroke=\"#FF7F0E\""), 2, "the plain line and its legend sample");
    assert_eq!(count("circle", "fill=\"#1F77B4\""), 3 + 1, "three markers and one in the legend");
    assert_eq!(count("circle", "fill=\"#FF7F0E\""), 0, "markers on the plain line");
    let (text, _) = plot_svg(&lines, &params).unwrap();
    assert_eq!(text, svg);
    let png_path = dir.path().join("p.png");
    plot_file(&png_path, &lines, &params).unwrap();
    let dec = png::Decoder::new(std::fs::File::open(&png_path).unwrap()).read_info().unwrap();
    assert_eq!((dec.info().width, dec.info().height), (640, 400));
    let e = plot_file(&dir.path().join("p.gif"), &lines, &params).unwrap_err().to_string();
    assert!(e.contains("p.gif") && e.contains(".png or .svg"), "{e}");
    assert!(!dir.path().join("p.gif").exists());
    let many: Vec<Line> = (0..30).map(|i| Line::new(vec![[0.0, i as f64], [1.0, i as f64]], palette(i)).labelled(format!("line {i}"))).collect();
    let (svg, info) = plot_svg(&many, &params).unwrap();
    assert_eq!(info.legend_entries, 12);
    assert!(svg.contains("line 11 … (19 more lines)") && !svg.contains("line 12<") && !svg.contains(">line 12"), "legend of 30 lines");
}

/// `stamp_text` writes dark text on a white box into the top-left corner of a picture and
/// leaves the rest untouched; a buffer of the wrong size is an error.
#[test]
fn stamped_text() {
    let (w, h) = (200, 120);
    let mut img = [0u8, 0, 160].repeat(w * h);
    stamp_text(&mut img, w, h, "t = 0.125").unwrap();
    let corner = (0..20).flat_map(|r| (0..80).map(move |c| (c, r))).filter(|&(c, r)| pixel(&img, w, c, r)[0] > 200).count();
    assert!(corner > 200, "no white box in the corner");
    assert!((0..20).flat_map(|r| (0..80).map(move |c| (c, r))).any(|(c, r)| pixel(&img, w, c, r).iter().all(|&v| v < 80)), "no dark text");
    assert!((30..h).all(|r| (0..w).all(|c| pixel(&img, w, c, r) == [0, 0, 160])), "pixels below the stamp changed");
    assert!(stamp_text(&mut img[..30], w, h, "x").is_err());
}
