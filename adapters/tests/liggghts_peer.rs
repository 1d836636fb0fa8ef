//! LIGGGHTS adapter on files written by the real `liggghts` during the test: a 300-sphere
//! pour-and-settle run from `BedDescription` (about 1 s of wall time).

mod common;

use adapters::liggghts::*;
use common::require;

fn bed() -> BedDescription {
    BedDescription {
        box_lo: [0.0, 0.0, 0.0],
        box_hi: [0.02, 0.02, 0.06],
        count: 300,
        diameter: 0.002,
        density: 2500.0,
        material: Material {
            youngs_modulus: 5e6,
            poisson_ratio: 0.3,
            restitution: 0.5,
            friction: 0.3,
        },
        dt: 2e-5,
        insert_lo: [0.0, 0.0, 0.02],
        insert_hi: [0.02, 0.02, 0.058],
        settle_time: 0.4,
        insert_speed: 0.2,
        gravity: 9.81,
        seed: 32452867,
        units: Units::Si,
        dump_every: 5000,
        batches: None,
    }
}

/// The largest sphere speed of a packing.
fn max_speed(p: &Packing) -> f64 {
    p.velocity
        .iter()
        .map(|v| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt())
        .fold(0.0, f64::max)
}

/// The real LIGGGHTS pours and settles 300 spheres (d = 2 mm) from the generated script, and:
/// * `run_pour` returns all 300, ids 1..=300 sorted, radius 1 mm exactly, every centre in the
///   box, overlaps and wall penetrations below 5 % of d (`validate_packing`), the bed top
///   between 4 and 9 mm (300 spheres fill 3.1 mm of the 20×20 mm floor at solid fraction 1, so
///   5–6 mm at a random packing's 0.55–0.64) and every speed below 0.05 m/s (settled);
/// * the periodic dump (unsorted atoms, trailing spaces, 5 snapshots incl. step 0 with 0
///   atoms) read at its last snapshot equals the sorted final dump exactly; a chosen time step
///   (10000) reads that snapshot; `list_timesteps` gives 0, 5000, …, 20000;
/// * the same dump with its columns permuted by the test reads to identical values;
/// * the `write_data` file (granular: id type diameter density x y z ix iy iz + Velocities)
///   gives the same ids, radii and densities 2500 exactly and positions to 1e-5 relative (the
///   dump prints 6 significant digits).
#[test]
fn pour_and_read_real_liggghts_files() {
    require("liggghts", "liggghts");
    let dir = tempfile::tempdir().unwrap();
    let b = bed();
    let p = run_pour(dir.path(), &b).unwrap();
    assert_eq!(p.len(), 300);
    assert_eq!(p.id, (1..=300).collect::<Vec<u64>>());
    assert!(p.radius.iter().all(|&r| r == 0.001));
    let rep = validate_packing(&p, &PackingCheck::new(b.box_lo, b.box_hi, Units::Si)).unwrap();
    println!("{rep:?}");
    assert!(
        rep.bed_top > 0.004 && rep.bed_top < 0.009,
        "bed top {}",
        rep.bed_top
    );
    let vmax = max_speed(&p);
    assert!(vmax < 0.05, "not settled: max speed {vmax}");

    let periodic = dir.path().join(PERIODIC_DUMP);
    assert_eq!(
        list_timesteps(&periodic).unwrap(),
        vec![0, 5000, 10000, 15000, 20000]
    );
    let text = std::fs::read_to_string(&periodic).unwrap();
    assert!(
        text.lines().any(|l| l.ends_with(' ')),
        "expected LIGGGHTS' trailing spaces"
    );
    let last = read_dump(&periodic, Units::Si, Snapshot::Last).unwrap();
    assert_eq!(last.timestep, 20000);
    assert_eq!(
        (&last.id, &last.position, &last.radius, &last.velocity),
        (&p.id, &p.position, &p.radius, &p.velocity)
    );
    assert_eq!(last.angular_velocity, p.angular_velocity);
    let mid = read_dump(&periodic, Units::Si, Snapshot::Timestep(10000)).unwrap();
    assert_eq!((mid.timestep, mid.len()), (10000, 300));
    assert_ne!(mid.position, last.position);
    assert_eq!(
        read_dump(&periodic, Units::Si, Snapshot::First)
            .unwrap()
            .len(),
        0
    );

    // permute the columns of the whole file: new order = reversed
    let mut permuted = String::new();
    for l in text.lines() {
        if let Some(cols) = l.strip_prefix("ITEM: ATOMS ") {
            let c: Vec<&str> = cols.split_whitespace().rev().collect();
            permuted += &format!("ITEM: ATOMS {} \n", c.join(" "));
        } else if l.split_whitespace().count() == 12 {
            let c: Vec<&str> = l.split_whitespace().rev().collect();
            permuted += &format!("{}   \n", c.join(" "));
        } else {
            permuted += l;
            permuted += "\n";
        }
    }
    let pp = dir.path().join("permuted.dump");
    std::fs::write(&pp, permuted).unwrap();
    let q = read_dump(&pp, Units::Si, Snapshot::Last).unwrap();
    assert_eq!(
        (&q.id, &q.position, &q.radius, &q.velocity),
        (&p.id, &p.position, &p.radius, &p.velocity)
    );

    let d = read_data(&dir.path().join(FINAL_DATA), Units::Si).unwrap();
    assert_eq!(d.id, p.id);
    assert_eq!(d.radius, p.radius);
    assert!(d.density.as_ref().unwrap().iter().all(|&x| x == 2500.0));
    assert_eq!(
        d.bounds,
        [[0.0, 0.02], [0.0, 0.02], [0.0, 0.06]].map(|b| b.map(|x: f64| x))
    );
    for i in 0..300 {
        for a in 0..3 {
            let (x, y) = (d.position[i][a], p.position[i][a]);
            assert!(
                (x - y).abs() <= 1e-5 * y.abs().max(1e-3),
                "particle {} axis {a}: {x} vs {y}",
                p.id[i]
            );
        }
    }
}

/// The same bed poured by the real LIGGGHTS in `units cgs` (script in cm, g/cm³, Ba, cm/s²;
/// dumps in cm): `run_pour` converts back to SI, so all 300 radii are 1 mm to 1e-15 relative,
/// the packing validates against the SI box, and the bed top is within 20 % of the SI run's
/// (the two runs differ only by rounding, so they are different random packings of the same
/// grains). The `write_data` file read with `Units::Cgs` gives densities 2500 kg/m³ (to 1e-12).
#[test]
fn pour_in_cgs_units_reads_back_in_si() {
    require("liggghts", "liggghts");
    let (ds, dc) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let mut b = bed();
    b.dump_every = 0;
    let si = run_pour(ds.path(), &b).unwrap();
    b.units = Units::Cgs;
    let cgs = run_pour(dc.path(), &b).unwrap();
    let script = std::fs::read_to_string(dc.path().join("in.pour")).unwrap();
    assert!(
        script.contains("units           cgs") && script.contains("radius constant 1e-1"),
        "{script}"
    );
    assert_eq!(cgs.len(), 300);
    assert!(cgs.radius.iter().all(|&r| (r - 0.001).abs() < 1e-18));
    let check = PackingCheck::new(b.box_lo, b.box_hi, Units::Cgs);
    let (rs, rc) = (
        validate_packing(&si, &check).unwrap(),
        validate_packing(&cgs, &check).unwrap(),
    );
    println!("si {rs:?}\ncgs {rc:?}");
    assert!(
        (rc.bed_top - rs.bed_top).abs() < 0.2 * rs.bed_top,
        "bed tops {} vs {}",
        rc.bed_top,
        rs.bed_top
    );
    let d = read_data(&dc.path().join(FINAL_DATA), Units::Cgs).unwrap();
    assert!(
        d.density
            .unwrap()
            .iter()
            .all(|&x| (x - 2500.0).abs() < 1e-9)
    );
}

/// A bed whose insertion region cannot hold N = 3000 spheres (2 mm spheres in a 20×20×6 mm
/// region hold well under 1000): the real LIGGGHTS inserts fewer, and `run_pour` fails with a
/// `Peer` error saying how many of the 3000 were inserted and what to change (50 steps only).
#[test]
fn too_small_insertion_region_is_a_clear_error() {
    require("liggghts", "liggghts");
    let dir = tempfile::tempdir().unwrap();
    let mut b = bed();
    b.count = 3000;
    b.insert_lo[2] = 0.05;
    b.settle_time = 1e-3;
    b.dump_every = 0;
    let e = run_pour(dir.path(), &b).unwrap_err().to_string();
    assert!(
        e.contains("of 3000 spheres were inserted") && e.contains("enlarge the insertion region"),
        "{e}"
    );
}

/// Batch insertion (`BedDescription::batches`, `fix insert/rate/region`): 300 spheres into a
/// 6 mm tall region that holds far fewer at once. All at once (`insert/pack`) the real LIGGGHTS
/// inserts only part of them and `run_pour` says so; in batches of 60 every 0.02 s (the spheres
/// leave the region between batches) it inserts all 300, and the settled bed passes the same
/// checks as the one-shot pour above (overlaps below 5 % of d, bed top 4–9 mm, every speed below
/// 0.05 m/s).
#[test]
fn batch_insertion_fills_a_small_region() {
    require("liggghts", "liggghts");
    let mut b = bed();
    b.dump_every = 0;
    b.insert_lo[2] = 0.052;
    let once = tempfile::tempdir().unwrap();
    let e = run_pour(once.path(), &b).unwrap_err().to_string();
    assert!(e.contains("of 300 spheres were inserted"), "{e}");
    b.batches = Some((3000.0, 0.02));
    let dir = tempfile::tempdir().unwrap();
    let p = run_pour(dir.path(), &b).unwrap();
    let script = std::fs::read_to_string(dir.path().join("in.pour")).unwrap();
    assert!(
        script.contains("insert/rate/region") && script.contains("nparticles 300") && script.contains("insert_every 1000 "),
        "{script}"
    );
    assert_eq!(p.len(), 300);
    let rep = validate_packing(&p, &PackingCheck::new(b.box_lo, b.box_hi, Units::Si)).unwrap();
    println!("{rep:?}");
    assert!(rep.bed_top > 0.004 && rep.bed_top < 0.009, "bed top {}", rep.bed_top);
    let vmax = max_speed(&p);
    assert!(vmax < 0.05, "not settled: max speed {vmax}");
}
