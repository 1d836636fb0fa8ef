//! `dlm render` on tiny runs made here with the real binary: picture sizes, particle disks
//! where the particles are, frame selection by time, history plots, and clean errors.

use adapters::render::{read_rgb_png, world_to_pixel};
use adapters::vtk::read::{read_image_data, read_poly_data, read_series};
use dlm_core::grid::MacGrid;
use dlm_core::D2;
use std::path::Path;
use std::process::Command;

fn dlm(args: &[&str]) -> (i32, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_dlm")).args(args).output().expect("dlm runs");
    (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stderr).to_string())
}

fn ok(args: &[&str]) {
    let (code, err) = dlm(args);
    assert_eq!(code, 0, "dlm {args:?} failed:\n{err}");
}

fn fails(args: &[&str], names: &[&str]) {
    let (code, err) = dlm(args);
    assert_ne!(code, 0, "dlm {args:?} succeeded:\n{err}");
    assert!(!err.contains("panicked"), "dlm {args:?} panicked:\n{err}");
    for n in names {
        assert!(err.contains(n), "dlm {args:?}: message lacks `{n}`:\n{err}");
    }
}

/// Two disks (r = 0.1) settling in a closed 1 × 1.5 box of 40 × 60 cells; frames every 0.01.
const SCENE_2D: &str = r#"
title = "render test: two disks"
[grid]
box = [1.0, 1.5]
cells = [40, 60]
[fluid]
density = 1.0
viscosity = 0.01
gravity = [0.0, -981.0]
[boundaries]
default = { type = "wall" }
[time]
dt = 0.001
steps = 20
[output]
interval = 0.005
frames = 0.01
[particles]
radius = 0.1
density = 1.1
kind = "free"
[[particles.list]]
position = [0.35, 1.0]
[[particles.list]]
position = [0.65, 0.7]
"#;

/// One sphere (r = 0.15) in a 1 × 1 × 0.5 box of 16 × 16 × 8 cells; frames every step.
const SCENE_3D: &str = r#"
title = "render test: one sphere"
[grid]
box = [1.0, 1.0, 0.5]
cells = [16, 16, 8]
[fluid]
density = 1.0
viscosity = 0.01
gravity = [0.0, 0.0, -981.0]
[boundaries]
default = { type = "wall" }
[time]
dt = 0.001
steps = 2
[output]
interval = 0.001
frames = 0.001
[particles]
radius = 0.15
density = 1.1
kind = "free"
[[particles.list]]
position = [0.45, 0.55, 0.25]
"#;

fn make_run(dir: &Path, scene: &str, steps: &str) -> std::path::PathBuf {
    let file = dir.join("scene.toml");
    std::fs::write(&file, scene).unwrap();
    let run = dir.join("run");
    ok(&["run", file.to_str().unwrap(), "--out", run.to_str().unwrap(), "--steps", steps]);
    run
}

/// Checks the disks of `particles` in the picture `img` (`w × h`, drawn at `ppc` on `grid`):
/// every pixel whose centre is more than 1.5 px inside a circle is the particle colour
/// (white), every pixel more than 1.5 px outside every circle is not (the colour maps have no
/// white), and each disk covers π r² pixels to 5 %.
fn check_disks(img: &[u8], w: usize, h: usize, grid: &MacGrid<D2>, ppc: usize, circles: &[([f64; 2], f64)]) {
    let circles: Vec<([f64; 2], f64)> =
        circles.iter().map(|(c, r)| (world_to_pixel(grid, ppc, c[0], c[1]), r * ppc as f64 / grid.h)).collect();
    let mut count = vec![0usize; circles.len()];
    for row in 0..h {
        for col in 0..w {
            let i = 3 * (row * w + col);
            let white = img[i..i + 3] == [255, 255, 255];
            let (x, y) = (col as f64 + 0.5, row as f64 + 0.5);
            let mut gap = f64::MAX;
            for (k, (c, r)) in circles.iter().enumerate() {
                let d = ((x - c[0]).powi(2) + (y - c[1]).powi(2)).sqrt() - r;
                gap = gap.min(d);
                if d < -1.5 {
                    count[k] += 1;
                }
            }
            if gap < -1.5 {
                assert!(white, "pixel ({col}, {row}) inside a disk is not white");
            }
            if gap > 1.5 {
                assert!(!white, "pixel ({col}, {row}) outside every disk is white");
            }
        }
    }
    for (k, (_, r)) in circles.iter().enumerate() {
        let want = std::f64::consts::PI * (r - 1.5).powi(2);
        assert!((count[k] as f64 - want).abs() < 0.05 * want, "disk {k}: {} px vs {want}", count[k]);
    }
}

/// 2D: `--field speed --times 0.004,0.019 --pixels-per-cell 5` writes exactly the frames
/// nearest those times (0 and 2 of 0, 0.01, 0.02) as 200 × 300 PNGs with the two disks where
/// the frame's particles are; the default field (vorticity) writes every frame; the history
/// plots (particle height, speed, bed height, kinetic energy) are 800 × 500 PNGs, also alone
/// with `--plots`.
#[test]
fn render_2d_run() {
    let tmp = tempfile::tempdir().unwrap();
    let run = make_run(tmp.path(), SCENE_2D, "20");
    let r = run.to_str().unwrap();
    ok(&["render", r, "--field", "speed", "--times", "0.004,0.019", "--pixels-per-cell", "5"]);
    let png = run.join("png");
    assert!(png.join("speed_000000.png").is_file() && png.join("speed_000002.png").is_file());
    assert!(!png.join("speed_000001.png").exists());
    let parts = read_series(&run.join("vtk/particles.pvd")).unwrap();
    let fluid = read_series(&run.join("vtk/fluid.pvd")).unwrap();
    assert_eq!(fluid.len(), 3);
    let grid: MacGrid<D2> = read_image_data(&fluid[2].path).unwrap().grid().unwrap();
    let (w, h, img) = read_rgb_png(&png.join("speed_000002.png")).unwrap();
    assert_eq!((w, h), (200, 300));
    let p = read_poly_data(&parts[2].path).unwrap();
    assert_eq!(parts[2].time, fluid[2].time);
    assert!(p.position[1][1] < 0.7, "the disks have moved: {:?}", p.position);
    let circles: Vec<([f64; 2], f64)> = (0..2).map(|i| ([p.position[i][0], p.position[i][1]], p.radius[i])).collect();
    check_disks(&img, w, h, &grid, 5, &circles);

    ok(&["render", r, "--out", tmp.path().join("all").to_str().unwrap()]);
    for i in 0..3 {
        let (w, h, _) = read_rgb_png(&tmp.path().join(format!("all/vorticity_{i:06}.png"))).unwrap();
        assert_eq!((w, h), (13 * 40, 13 * 60), "default: 800 / 60 = 13 px per cell");
    }
    for name in ["height", "speed", "bed_height", "kinetic_energy"] {
        let (w, h, _) = read_rgb_png(&tmp.path().join(format!("all/{name}.png"))).unwrap();
        assert_eq!((w, h), (800, 500), "{name}");
    }
    let only = tmp.path().join("plots");
    ok(&["render", r, "--plots", "--out", only.to_str().unwrap()]);
    let names: Vec<String> = std::fs::read_dir(&only).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into()).collect();
    assert_eq!(names.len(), 4, "{names:?}");
}

/// 3D: the default slice is the mid-plane normal to z (the thinnest axis), a 64 × 64 picture
/// at 4 px/cell with the sphere's cut disk at its (x, y); `--slice y=0.55` gives the x–z
/// picture (64 × 32) with the full-radius disk at (x, z).
#[test]
fn render_3d_run() {
    let tmp = tempfile::tempdir().unwrap();
    let run = make_run(tmp.path(), SCENE_3D, "2");
    let r = run.to_str().unwrap();
    ok(&["render", r, "--field", "speed", "--pixels-per-cell", "4", "--times", "0.002"]);
    let fluid = read_series(&run.join("vtk/fluid.pvd")).unwrap();
    let last = fluid.len() - 1;
    let p = read_poly_data(&read_series(&run.join("vtk/particles.pvd")).unwrap()[last].path).unwrap();
    let (w, h, img) = read_rgb_png(&run.join(format!("png/speed_{last:06}.png"))).unwrap();
    assert_eq!((w, h), (64, 64));
    let grid = MacGrid::<D2>::new(&[16, 16], 1.0 / 16.0, &[0.0, 0.0]);
    let dz = p.position[0][2] - 0.25;
    let rc = (p.radius[0].powi(2) - dz * dz).sqrt();
    check_disks(&img, w, h, &grid, 4, &[([p.position[0][0], p.position[0][1]], rc)]);

    ok(&["render", r, "--field", "speed", "--pixels-per-cell", "4", "--times", "0.002", "--slice", "y=0.55", "--out", tmp.path().join("y").to_str().unwrap()]);
    let (w, h, img) = read_rgb_png(&tmp.path().join(format!("y/speed_{last:06}.png"))).unwrap();
    assert_eq!((w, h), (64, 32));
    let grid = MacGrid::<D2>::new(&[16, 8], 1.0 / 16.0, &[0.0, 0.0]);
    let dy = p.position[0][1] - 0.55;
    let rc = (p.radius[0].powi(2) - dy * dy).sqrt();
    check_disks(&img, w, h, &grid, 4, &[([p.position[0][0], p.position[0][2]], rc)]);
}

/// A lid-driven cavity (32², no particles): one kinetic-energy plot from history.csv and
/// speed frames of 32·16 = 512 pixels (at most 16 px per cell by default); `solid_fraction` is an error naming the frame file.
const SCENE_FLUID: &str = r#"
[grid]
box = [1.0, 1.0]
cells = [32, 32]
[fluid]
density = 1.0
viscosity = 0.01
[boundaries]
default = { type = "wall" }
y-hi = { type = "wall", velocity = [1.0, 0.0] }
[time]
dt = 0.01
steps = 10
[output]
interval = 0.05
frames = 0.05
"#;

#[test]
fn render_fluid_only_run() {
    let tmp = tempfile::tempdir().unwrap();
    let run = make_run(tmp.path(), SCENE_FLUID, "10");
    let r = run.to_str().unwrap();
    ok(&["render", r, "--field", "speed"]);
    let mut names: Vec<String> = std::fs::read_dir(run.join("png")).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into()).collect();
    names.sort();
    assert_eq!(names, ["kinetic_energy.png", "speed_000000.png", "speed_000001.png", "speed_000002.png"]);
    let (w, h, _) = read_rgb_png(&run.join("png/speed_000002.png")).unwrap();
    assert_eq!((w, h), (512, 512));
    let (w, h, _) = read_rgb_png(&run.join("png/kinetic_energy.png")).unwrap();
    assert_eq!((w, h), (800, 500));
    fails(&["render", r, "--field", "solid_fraction"], &["error:", "fluid_000000.vti", "solid_fraction"]);
}

/// Bad input: a missing run folder, an unknown field, a truncated `.vti`, a run without
/// frames, a malformed `--slice`, a slice of a 2D run and `--times` outside the frames (frames
/// at 0 and 0.01: 0.02 is more than half a frame interval after the last, -0.006 before the
/// first) each fail with a message naming the folder, file or value, and no panic; 0.014, within
/// half an interval of the last frame, draws it.
#[test]
fn bad_input() {
    let tmp = tempfile::tempdir().unwrap();
    let missing = tmp.path().join("no-such-run");
    fails(&["render", missing.to_str().unwrap()], &["error:", "no-such-run"]);
    let run = make_run(tmp.path(), SCENE_2D, "10");
    let r = run.to_str().unwrap();
    fails(&["render", r, "--field", "enstrophy"], &["enstrophy", "vorticity"]);
    fails(&["render", r, "--slice", "w=1"], &["--slice", "w=1"]);
    fails(&["render", r, "--slice", "z=0.5"], &["--slice", "2D"]);
    fails(&["render", r, "--times", "0.004,0.02"], &["--times 0.02", "after the last frame", "fluid.pvd", "0.01"]);
    fails(&["render", r, "--times=-0.006"], &["--times -0.006", "before the first frame"]);
    let out = tmp.path().join("near-end");
    ok(&["render", r, "--times", "0.014", "--out", out.to_str().unwrap()]);
    assert!(out.join("vorticity_000001.png").is_file(), "0.014 draws the frame at 0.01");
    let vti = run.join("vtk/fluid/fluid_000001.vti");
    let bytes = std::fs::read(&vti).unwrap();
    std::fs::write(&vti, &bytes[..bytes.len() / 2]).unwrap();
    fails(&["render", r], &["error:", "fluid_000001.vti", "truncated"]);
    std::fs::remove_dir_all(run.join("vtk")).unwrap();
    fails(&["render", r], &["error:", "fluid.pvd"]);
    ok(&["render", r, "--plots"]);
    std::fs::write(run.join("history.csv"), "time,id,x,y,vx,vy\n0,0,1,2,x,4\n").unwrap();
    fails(&["render", r, "--plots"], &["history.csv:2"]);
}

/// Two disks in a box of 25 × 37 cells (odd sides), frames at seven listed times.
const SCENE_MOVIE: &str = r#"
title = "movie test: two disks"
[grid]
box = [1.0, 1.48]
cells = [25, 37]
[fluid]
density = 1.0
viscosity = 0.01
gravity = [0.0, -981.0]
[boundaries]
default = { type = "wall" }
[time]
dt = 0.001
steps = 60
[output]
interval = 0.005
frame_times = [0.0, 0.01, 0.02, 0.03, 0.04, 0.05, 0.06]
[particles]
radius = 0.1
density = 1.1
kind = "free"
[[particles.list]]
position = [0.35, 1.0]
[[particles.list]]
position = [0.65, 0.7]
"#;

/// ffprobe's codec, width, height and decoded frame count of a movie's video stream.
fn ffprobe(path: &Path) -> (String, usize, usize, usize) {
    let out = Command::new("ffprobe")
        .args(["-v", "error", "-select_streams", "v:0", "-count_frames", "-show_entries", "stream=codec_name,width,height,nb_read_frames", "-of", "csv=p=0"])
        .arg(path)
        .output()
        .expect("ffprobe runs (scripts/test installs Debian's ffmpeg)");
    assert!(out.status.success(), "ffprobe {}: {}", path.display(), String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout).trim().to_string();
    let f: Vec<&str> = text.split(',').collect();
    assert_eq!(f.len(), 4, "ffprobe said {text:?}");
    let n = |s: &str| s.parse::<usize>().unwrap_or_else(|_| panic!("ffprobe said {text:?}"));
    (f[0].to_string(), n(f[1]), n(f[2]), n(f[3]))
}

/// `--movie` on a tiny run through the real `dlm run`: ffprobe finds in the MP4 an H.264
/// stream and in the WebM a VP9 one, each with one frame per frame of the run (7, as its
/// `frame_times` and its `fluid.pvd` say) and the size of the pictures (25 × 37 cells at 3 and
/// 4 pixels per cell: 75 × 111 padded to the even 76 × 112, and 100 × 148); `--times` picks 2
/// frames; nothing else is left in the movie's folder (no frames, no temporary movie). Without
/// ffmpeg on PATH the error names ffmpeg and how to install it, and no movie is written; an
/// unknown extension is an error naming the formats.
#[test]
fn render_movie() {
    let tmp = tempfile::tempdir().unwrap();
    let run = make_run(tmp.path(), SCENE_MOVIE, "60");
    let r = run.to_str().unwrap();
    assert_eq!(read_series(&run.join("vtk/fluid.pvd")).unwrap().len(), 7);
    let movies = tmp.path().join("movies");
    std::fs::create_dir(&movies).unwrap();
    for (name, codec, ppc, size) in [("s.mp4", "h264", "3", (76, 112)), ("s.webm", "vp9", "4", (100, 148))] {
        let file = movies.join(name);
        ok(&["render", r, "--movie", file.to_str().unwrap(), "--pixels-per-cell", ppc, "--fps", "5"]);
        assert_eq!(ffprobe(&file), (codec.to_string(), size.0, size.1, 7), "{name}");
    }
    let two = movies.join("two.mp4");
    ok(&["render", r, "--movie", two.to_str().unwrap(), "--times", "0.01,0.05", "--pixels-per-cell", "2"]);
    assert_eq!(ffprobe(&two), ("h264".to_string(), 50, 74, 2));
    let mut names: Vec<String> = std::fs::read_dir(&movies).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into()).collect();
    names.sort();
    assert_eq!(names, ["s.mp4", "s.webm", "two.mp4"]);
    assert!(!run.join("png").exists(), "--movie writes no PNGs into the run");

    let empty = tmp.path().join("no-programs");
    std::fs::create_dir(&empty).unwrap();
    let lost = movies.join("lost.mp4");
    let out = Command::new(env!("CARGO_BIN_EXE_dlm"))
        .args(["render", r, "--movie", lost.to_str().unwrap()])
        .env("PATH", &empty)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && !err.contains("panicked"), "{err}");
    assert!(err.contains("ffmpeg") && err.contains("apt-get install ffmpeg"), "{err}");
    assert!(!lost.exists() && std::fs::read_dir(&movies).unwrap().count() == 3, "something was written without ffmpeg");
    fails(&["render", r, "--movie", movies.join("s.avi").to_str().unwrap()], &["s.avi", ".mp4", ".webm"]);
    fails(&["render", r, "--movie", movies.join("s.mp4").to_str().unwrap(), "--plots"], &["--plots", "--movie"]);
}
