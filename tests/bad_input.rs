//! Every input a user can get wrong gets a clear answer: the corpus under `tests/data/bad/`
//! (scene and bed files and LIGGGHTS dumps, each with a line in its `INDEX`; each scene names in
//! its first line, `# expect: …`, a piece of the message it must produce) and bad command-line
//! values, each run through the real `dlm` binary.
//! Checked: non-zero exit, a message on stderr that starts with `error:` and names the file
//! (for files) and the expected key or line, and no panic.

use std::path::{Path, PathBuf};
use std::process::Command;

fn dlm(args: &[&str]) -> (i32, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_dlm")).args(args).output().expect("dlm runs");
    let stderr = String::from_utf8_lossy(&out.stderr).to_string();
    (out.status.code().unwrap_or(-1), stderr)
}

fn corpus_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/bad")
}

/// Every file of the corpus but its index, sorted.
fn corpus() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(corpus_dir())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.file_name().is_some_and(|n| n != "INDEX"))
        .collect();
    v.sort();
    v
}

/// The index: file name → what it checks (`FILE — text`, `#` lines are comments).
fn index() -> std::collections::BTreeMap<String, String> {
    let text = std::fs::read_to_string(corpus_dir().join("INDEX")).expect("tests/data/bad/INDEX");
    let mut m = std::collections::BTreeMap::new();
    for l in text.lines().filter(|l| !l.starts_with('#') && !l.trim().is_empty()) {
        let (name, what) = l.split_once(" — ").unwrap_or_else(|| panic!("INDEX line without ` — `: {l}"));
        assert!(!what.trim().is_empty(), "INDEX: {name} says nothing");
        assert!(m.insert(name.to_string(), what.to_string()).is_none(), "INDEX lists {name} twice");
    }
    m
}

fn assert_clean_failure(what: &str, code: i32, stderr: &str, expect: &[&str]) {
    assert_ne!(code, 0, "{what}: exit code 0; stderr:\n{stderr}");
    assert!(!stderr.contains("panicked"), "{what}: panic:\n{stderr}");
    assert!(stderr.starts_with("error:"), "{what}: message does not start with `error:`:\n{stderr}");
    for e in expect {
        assert!(stderr.contains(e), "{what}: message lacks `{e}`:\n{stderr}");
    }
}

/// Every file of the corpus (at least 90: scenes, bed files and LIGGGHTS dumps, each listed in
/// `INDEX`) goes through both `dlm check` and `dlm run`: both fail with exactly the same
/// message, which starts with `error:`, names the file and (for scenes) the piece of text its
/// `# expect:` line gives; no panic, and the run writes nothing. The exceptions are marked
/// `[run-time guard]` in the index: a guard that only stepping finds, which `dlm check` passes
/// and `dlm run` reports. `bed-*` files also go through `dlm bed`, whose message is checked.
#[test]
fn bad_file_corpus() {
    let files = corpus();
    let index = index();
    assert!(files.len() >= 90, "corpus has {} files", files.len());
    let names: Vec<String> = files.iter().map(|f| f.file_name().unwrap().to_string_lossy().to_string()).collect();
    for n in &names {
        assert!(index.contains_key(n), "{n} is not in tests/data/bad/INDEX");
    }
    for n in index.keys() {
        assert!(names.contains(n), "INDEX lists {n}, which is not in tests/data/bad");
    }
    let tmp = tempfile::tempdir().unwrap();
    for (f, name) in files.iter().zip(&names) {
        let text = String::from_utf8_lossy(&std::fs::read(f).unwrap()).to_string();
        let expect = if name.ends_with(".toml") {
            Some(text.lines().next().and_then(|l| l.strip_prefix("# expect: ")).unwrap_or_else(|| panic!("{name}: no `# expect:` line")))
        } else {
            None
        };
        let path = f.to_str().unwrap();
        let out = tmp.path().join(name);
        let (check_code, check_err) = dlm(&["check", path, "--threads", "1"]);
        // One step at most: a refused file never starts, and a run-time guard trips at step 1.
        let (run_code, run_err) = dlm(&["run", path, "--out", out.to_str().unwrap(), "--steps", "1", "--threads", "1"]);
        let mut want = vec![name.as_str()];
        want.extend(expect);
        if index[name].starts_with("[run-time guard]") {
            assert_eq!(check_code, 0, "{name}: dlm check fails on a run-time guard:\n{check_err}");
            assert_clean_failure(&format!("dlm run {name}"), run_code, &run_err, &want);
            continue;
        }
        if name.starts_with("bed-") {
            let bed_out = tmp.path().join(format!("bed-{name}"));
            let (code, stderr) = dlm(&["bed", path, "--out", bed_out.to_str().unwrap(), "--threads", "1"]);
            assert_clean_failure(&format!("dlm bed {name}"), code, &stderr, &want);
            want.truncate(1);
        }
        assert_clean_failure(&format!("dlm check {name}"), check_code, &check_err, &want);
        assert_clean_failure(&format!("dlm run {name}"), run_code, &run_err, &want);
        // (The memory check quotes the memory available at that moment, which moves between the
        // two commands.)
        assert_eq!(without_available_memory(&check_err), without_available_memory(&run_err), "{name}: dlm check and dlm run say different things");
        assert!(!out.exists(), "{name}: the failed run wrote {}", out.display());
    }
}

/// Bad command-line values and environments: a missing scene file, a malformed or invalid
/// `--set`, a thread count of 0, a negative end time, an output folder that cannot be created.
#[test]
fn bad_command_lines() {
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/default.toml");
    let scene = scene.to_str().unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("o");
    let out = out.to_str().unwrap();
    let cases: Vec<(Vec<&str>, Vec<&str>)> = vec![
        (vec!["run", "no/such/scene.toml"], vec!["no/such/scene.toml", "cannot read"]),
        (vec!["run", scene, "--out", out, "--set", "grid.h"], vec!["--set grid.h", "KEY=VALUE"]),
        (vec!["run", scene, "--out", out, "--set", "grid.cells=[0, 16]"], vec!["grid.cells"]),
        (vec!["run", scene, "--out", out, "--set", "fluid.viscosity=-1"], vec!["fluid.viscosity"]),
        (vec!["run", scene, "--out", out, "--set", "fluid.nonsense=1"], vec!["nonsense"]),
        (vec!["run", scene, "--out", out, "--until=-1"], vec!["--until"]),
        (vec!["run", scene, "--out", "/proc/no-such-dir/out", "--steps", "1"], vec!["/proc/no-such-dir/out"]),
        (vec!["check", scene, "--set", "time.dt=0"], vec!["time"]),
        // An endless stream is read up to the scene size limit, then refused.
        (vec!["check", "/dev/zero"], vec!["/dev/zero", "larger than"]),
        (vec!["run", "/dev/zero", "--out", out], vec!["/dev/zero", "larger than"]),
    ];
    for (args, expect) in cases {
        let (code, stderr) = dlm(&args);
        assert_clean_failure(&args.join(" "), code, &stderr, &expect);
    }
    // clap's own errors (here: --threads 0) exit with 2 and no panic.
    let (code, stderr) = dlm(&["run", scene, "--threads", "0"]);
    assert_ne!(code, 0);
    assert!(!stderr.contains("panicked") && stderr.contains("--threads"), "{stderr}");
}

/// `dlm check` counts the particles in its memory estimate: a scene of 400 particles of radius
/// 3 h on a 256² grid reports the same grid memory as the scene without them, a particle part at
/// least the lower bound of their footprints (each face inside a ball holds at least one f64
/// weight: N · D · π (R/h)² · 8 bytes = 0.18 MB), and a total that is the sum of both parts.
/// The same lattice refused for memory (1e8 × 1e8 particles) is corpus file 44.
#[test]
fn check_memory_includes_particles() {
    let tmp = tempfile::tempdir().unwrap();
    let fluid = "[grid]\nbox = [1.0, 1.0]\ncells = [256, 256]\n[fluid]\ndensity = 1.0\nviscosity = 0.05\ngravity = [0.0, -10.0]\n[time]\ndt = 0.001\nsteps = 2\n";
    let h = 1.0 / 256.0;
    let radius = 3.0 * h;
    let lattice = format!(
        "[particles]\nradius = {radius}\ndensity = 1.5\n[particles.lattice]\norigin = [0.05, 0.05]\nspacing = [0.045, 0.045]\ncount = [20, 20]\n"
    );
    let memory = |text: &str, name: &str| -> [f64; 3] {
        let path = tmp.path().join(name);
        std::fs::write(&path, text).unwrap();
        let out = Command::new(env!("CARGO_BIN_EXE_dlm")).args(["check", path.to_str().unwrap()]).output().unwrap();
        let stdout = String::from_utf8_lossy(&out.stdout).to_string();
        assert!(out.status.success(), "{name}: {}", String::from_utf8_lossy(&out.stderr));
        let line = stdout.lines().find(|l| l.starts_with("memory:")).unwrap_or_else(|| panic!("{name}: no memory line:\n{stdout}"));
        // memory:     about T MB (grid G MB, particles and footprints P MB)
        let nums: Vec<f64> = line.split(|c: char| !(c.is_ascii_digit() || c == '.')).filter_map(|w| w.parse().ok()).collect();
        assert_eq!(nums.len(), 3, "{line}");
        [nums[0], nums[1], nums[2]]
    };
    let [t0, g0, p0] = memory(fluid, "fluid.toml");
    let [t1, g1, p1] = memory(&format!("{fluid}{lattice}"), "particles.toml");
    assert_eq!(g0, g1);
    assert_eq!((p0, t0), (0.0, g0));
    let lower = 400.0 * 2.0 * std::f64::consts::PI * 9.0 * 8.0 / 1e6;
    assert!(p1 >= lower, "particles and footprints {p1} MB, below the footprint's lower bound {lower} MB");
    assert!((t1 - (g1 + p1)).abs() <= 0.1 + 1e-9, "total {t1} MB is not grid {g1} + particles {p1}");
}

/// `text` with the figure of "only N GB of memory is available" replaced by N.
fn without_available_memory(text: &str) -> String {
    match (text.find("only "), text.find(" GB of memory is available")) {
        (Some(a), Some(b)) if a < b => format!("{}only N{}", &text[..a], &text[b..]),
        _ => text.to_string(),
    }
}
