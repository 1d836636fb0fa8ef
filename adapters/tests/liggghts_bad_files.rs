//! LIGGGHTS readers and packing validation on hand-made files: unit conversion, and every kind
//! of bad input gives an error naming the file, the line (or column) and the particle.

use adapters::AdapterError;
use adapters::liggghts::*;
use std::path::{Path, PathBuf};

fn write(dir: &Path, name: &str, s: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, s).unwrap();
    p
}

const HEAD: &str =
    "ITEM: TIMESTEP\n7\nITEM: NUMBER OF ATOMS\n3\nITEM: BOX BOUNDS ff ff ff\n0 1\n0 1\n0 2\n";

/// A cgs dump (cm, cm/s) with columns `radius z id y x vz vx vy` read with `Units::Cgs`
/// gives SI values to 1e-15 relative: x = 0.01·x_cm, r = 0.01·r_cm, v = 0.01·v_cm; atoms sorted
/// by id; `diameter` instead of `radius` halves; box-scaled `xs ys zs` are mapped into the box.
#[test]
fn cgs_any_order_diameter_and_scaled() {
    let dir = tempfile::tempdir().unwrap();
    let f = write(
        dir.path(),
        "cgs.dump",
        &format!(
            "{HEAD}ITEM: ATOMS radius z id y x vz vx vy \n0.1 0.5 3 0.25 0.75 1 2 3 \n0.2 1.5 1 0.5 0.5 0 0 -4 \n0.1 0.2 2 0.3 0.4 0 0 0 \n"
        ),
    );
    let p = read_dump(&f, Units::Cgs, Snapshot::Last).unwrap();
    assert_eq!(p.id, vec![1, 2, 3]);
    let close = |a: f64, b: f64| assert!((a - b).abs() <= 1e-15 * b.abs().max(1e-3), "{a} vs {b}");
    close(p.radius[0], 0.002);
    close(p.position[2][0], 0.0075);
    close(p.position[0][2], 0.015);
    close(p.velocity[2][1], 0.03);
    close(p.velocity[0][2], 0.0);
    close(p.velocity[0][1], -0.04);
    close(p.bounds[2][1], 0.02);
    assert_eq!(p.line, vec![11, 12, 10]);
    let f = write(
        dir.path(),
        "s.dump",
        &format!(
            "{HEAD}ITEM: ATOMS id xs ys zs diameter\n1 0.5 0.5 0.25 0.2\n2 0 0 1 0.2\n3 1 1 0.5 0.2\n"
        ),
    );
    let p = read_dump(&f, Units::Si, Snapshot::Last).unwrap();
    assert_eq!(p.position[0], [0.5, 0.5, 0.5]);
    assert_eq!(p.position[1], [0.0, 0.0, 2.0]);
    assert_eq!(p.radius, vec![0.1; 3]);
}

fn err_text(r: Result<Packing, AdapterError>) -> String {
    match r {
        Ok(_) => panic!("expected an error"),
        Err(e) => e.to_string(),
    }
}

/// Bad dumps: a missing `radius` column names the column; a wrong value count names line 11;
/// a non-number names the line and column; a truncated snapshot says how many atom lines were
/// found; a duplicate id names the particle and both lines; an unknown time step and a file
/// that is not a dump are errors; an incomplete `vx vy vz` triple names the missing column.
#[test]
fn bad_dumps_are_reported_with_line_and_column() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let e = err_text(read_dump(
        &write(
            d,
            "a",
            &format!("{HEAD}ITEM: ATOMS id x y z\n1 0 0 0\n2 0 0 0\n3 0 0 0\n"),
        ),
        Units::Si,
        Snapshot::Last,
    ));
    assert!(
        e.contains("`radius`") && e.contains("column missing"),
        "{e}"
    );
    let e = err_text(read_dump(
        &write(
            d,
            "b",
            &format!(
                "{HEAD}ITEM: ATOMS id x y z radius\n1 .1 .1 .1 .01\n2 .2 .2 .2\n3 .3 .3 .3 .01\n"
            ),
        ),
        Units::Si,
        Snapshot::Last,
    ));
    assert!(e.contains(":11:") && e.contains("expected 5 values"), "{e}");
    let e = err_text(read_dump(
        &write(
            d,
            "c",
            &format!(
                "{HEAD}ITEM: ATOMS id x y z radius\n1 .1 .1 .1 .01\n2 .2 abc .2 .01\n3 .3 .3 .3 .01\n"
            ),
        ),
        Units::Si,
        Snapshot::Last,
    ));
    assert!(
        e.contains(":11:") && e.contains("column y") && e.contains("\"abc\""),
        "{e}"
    );
    let e = err_text(read_dump(
        &write(
            d,
            "d",
            &format!("{HEAD}ITEM: ATOMS id x y z radius\n1 .1 .1 .1 .01\n"),
        ),
        Units::Si,
        Snapshot::Last,
    ));
    assert!(e.contains("ends after 1 of 3 atom lines"), "{e}");
    let e = err_text(read_dump(
        &write(
            d,
            "e",
            &format!(
                "{HEAD}ITEM: ATOMS id x y z radius\n1 .1 .1 .1 .01\n2 .2 .2 .2 .01\n1 .3 .3 .3 .01\n"
            ),
        ),
        Units::Si,
        Snapshot::Last,
    ));
    assert!(e.contains("particle 1") && e.contains("twice"), "{e}");
    let e = err_text(read_dump(
        &write(
            d,
            "f",
            &format!(
                "{HEAD}ITEM: ATOMS id x y z radius\n1 .1 .1 .1 .01\n2 .2 .2 .2 .01\n3 .3 .3 .3 .01\n"
            ),
        ),
        Units::Si,
        Snapshot::Timestep(8),
    ));
    assert!(e.contains("timestep 8"), "{e}");
    let e = err_text(read_dump(
        &write(d, "g", "hello\n"),
        Units::Si,
        Snapshot::Last,
    ));
    assert!(e.contains("not a LIGGGHTS/LAMMPS dump"), "{e}");
    let e = err_text(read_dump(
        &write(
            d,
            "h",
            &format!(
                "{HEAD}ITEM: ATOMS id x y z radius vx vz\n1 .1 .1 .1 .01 0 0\n2 .2 .2 .2 .01 0 0\n3 .3 .3 .3 .01 0 0\n"
            ),
        ),
        Units::Si,
        Snapshot::Last,
    ));
    assert!(e.contains("`vy`"), "{e}");
    let e = err_text(read_dump(&d.join("missing"), Units::Si, Snapshot::Last));
    assert!(e.contains("missing"), "{e}");
}

/// Bad `write_data` files: a 6-value atom line names line 9; an atom count that disagrees with
/// the header says both numbers; a missing box line names it.
#[test]
fn bad_data_files_are_reported() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let head = "LAMMPS data file via write_data, timestep = 5\n\n2 atoms\n0 1 xlo xhi\n0 1 ylo yhi\n0 1 zlo zhi\n\nAtoms\n";
    let ok = read_data(&write(d, "ok", &format!("{head}2 1 0.2 2500 .5 .5 .5 0 0 0\n1 1 0.2 2500 .2 .2 .2\n\nVelocities\n\n1 1 2 3 4 5 6\n")), Units::Si).unwrap();
    assert_eq!(ok.timestep, 5);
    assert_eq!(ok.id, vec![1, 2]);
    assert_eq!(ok.velocity[0], [1.0, 2.0, 3.0]);
    assert_eq!(ok.angular_velocity[0], [4.0, 5.0, 6.0]);
    assert_eq!(ok.velocity[1], [0.0; 3]);
    assert_eq!(ok.radius, vec![0.1, 0.1]);
    let e = err_text(read_data(
        &write(
            d,
            "a",
            &format!("{head}1 1 0.2 2500 .5 .5\n2 1 0.2 2500 .5 .5 .5\n"),
        ),
        Units::Si,
    ));
    assert!(e.contains(":9:") && e.contains("7 or 10 values"), "{e}");
    let e = err_text(read_data(
        &write(d, "b", &format!("{head}1 1 0.2 2500 .5 .5 .5\n")),
        Units::Si,
    ));
    assert!(
        e.contains("header says 2 atoms") && e.contains("has 1"),
        "{e}"
    );
    let e = err_text(read_data(
        &write(
            d,
            "c",
            "title\n\n1 atoms\n0 1 xlo xhi\n0 1 ylo yhi\n\nAtoms\n\n1 1 0.2 2500 .5 .5 .5\n",
        ),
        Units::Si,
    ));
    assert!(e.contains("zlo zhi"), "{e}");
}

/// Validation against a box: a centre outside the box, a wall penetration beyond 5 % of d, a
/// pair overlapping beyond 5 % of d (naming both particles and both lines), and a radius of
/// 3.175 read as SI (a dump in mm) are errors naming particle and line; a clean packing passes
/// and reports its overlap (2 % here, to 1e-12) and contact count (1).
#[test]
fn packing_validation_names_particle_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mk = |name: &str, rows: &str| {
        read_dump(
            &write(
                d,
                name,
                &format!("{HEAD}ITEM: ATOMS id x y z radius\n{rows}"),
            ),
            Units::Si,
            Snapshot::Last,
        )
        .unwrap()
    };
    let check = PackingCheck::new([0.0; 3], [1.0, 1.0, 2.0], Units::Si);
    let good = mk(
        "good",
        "1 0.3 0.5 0.5 0.1\n2 0.496 0.5 0.5 0.1\n3 0.8 0.8 0.8 0.1\n",
    );
    let rep = validate_packing(&good, &check).unwrap();
    assert_eq!(rep.contacts, 1);
    assert!(
        (rep.max_overlap - 0.02).abs() < 1e-12,
        "{}",
        rep.max_overlap
    );
    let e = validate_packing(
        &mk(
            "out",
            "1 0.3 0.5 0.5 0.1\n2 0.5 1.2 0.5 0.1\n3 0.8 0.8 0.8 0.1\n",
        ),
        &check,
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains(":11: particle 2") && e.contains("outside the box"),
        "{e}"
    );
    let e = validate_packing(
        &mk(
            "wall",
            "1 0.3 0.5 0.5 0.1\n2 0.5 0.5 0.5 0.1\n3 0.8 0.8 1.95 0.1\n",
        ),
        &check,
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains(":12: particle 3") && e.contains("penetrates"),
        "{e}"
    );
    let e = validate_packing(
        &mk(
            "ov",
            "1 0.3 0.5 0.5 0.1\n2 0.45 0.5 0.5 0.1\n3 0.8 0.8 0.8 0.1\n",
        ),
        &check,
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains(":10: particle 1") && e.contains("overlaps particle 2 (line 11) by 25.00 %"),
        "{e}"
    );
    let big = PackingCheck::new([0.0; 3], [100.0, 100.0, 200.0], Units::Si);
    let e = validate_packing(
        &mk(
            "mm",
            "1 30 50 50 3.175\n2 50 50 50 3.175\n3 80 80 80 3.175\n",
        ),
        &big,
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains(":10: particle 1") && e.contains("implausible") && e.contains("units si"),
        "{e}"
    );
}

/// `write_pour_script` refuses a bad bed (insertion region outside the box, dt above 0.2×
/// the Rayleigh time, a batch rate of 0 or a batch interval below dt) naming the field, and
/// writes nothing.
#[test]
fn bad_bed_description_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let mut b = BedDescription {
        box_lo: [0.0; 3],
        box_hi: [0.02, 0.02, 0.06],
        count: 10,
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
        insert_hi: [0.02, 0.02, 0.07],
        settle_time: 0.1,
        insert_speed: 0.0,
        gravity: 9.81,
        seed: 10007,
        units: Units::Si,
        dump_every: 0,
        batches: None,
    };
    let e = write_pour_script(dir.path(), &b).unwrap_err().to_string();
    assert!(e.contains("insert_lo"), "{e}");
    b.insert_hi[2] = 0.05;
    b.dt = 1e-3;
    let e = write_pour_script(dir.path(), &b).unwrap_err().to_string();
    assert!(
        e.contains("BedDescription.dt") && e.contains("Rayleigh"),
        "{e}"
    );
    assert!(!dir.path().join("in.pour").exists());
    b.dt = 2e-5;
    b.batches = Some((0.0, 0.01));
    let e = write_pour_script(dir.path(), &b).unwrap_err().to_string();
    assert!(e.contains("BedDescription.batches") && e.contains("positive rate"), "{e}");
    b.batches = Some((1000.0, 1e-6));
    let e = write_pour_script(dir.path(), &b).unwrap_err().to_string();
    assert!(e.contains("BedDescription.batches") && e.contains("interval"), "{e}");
    assert!(!dir.path().join("in.pour").exists());
    b.batches = None;
    let s = std::fs::read_to_string(write_pour_script(dir.path(), &b).unwrap()).unwrap();
    assert!(s.contains("particles_in_region 10") && s.contains("run             5000"));
}
