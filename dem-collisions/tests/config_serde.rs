//! Scene-table parsing of the collision configuration through serde: the `model` tag and its
//! kebab-case names, defaults, and rejection of unknown keys (`deny_unknown_fields`). The crate
//! has no format dependency, so the tables are fed through a minimal in-test deserializer of
//! (key, value) pairs — the same serde data model a TOML or JSON reader drives.

use dem_collisions::force::{ShortRangeUnits, ShortRangeWall};
use dem_collisions::{CollisionsConfig, ContactModel, SubStepConfig};
use serde::Deserialize;
use serde::de::value::{Error, MapDeserializer};
use serde::de::{self, IntoDeserializer, Visitor};

#[derive(Clone, Copy)]
enum V {
    S(&'static str),
    F(f64),
}

impl<'de> de::Deserializer<'de> for V {
    type Error = Error;
    fn deserialize_any<W: Visitor<'de>>(self, v: W) -> Result<W::Value, Error> {
        match self {
            V::S(s) => v.visit_borrowed_str(s),
            V::F(x) => v.visit_f64(x),
        }
    }
    fn deserialize_option<W: Visitor<'de>>(self, v: W) -> Result<W::Value, Error> {
        v.visit_some(self)
    }
    serde::forward_to_deserialize_any! {
        bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string
        bytes byte_buf unit unit_struct newtype_struct seq tuple
        tuple_struct map struct enum identifier ignored_any
    }
}

impl<'de> IntoDeserializer<'de, Error> for V {
    type Deserializer = V;
    fn into_deserializer(self) -> V {
        self
    }
}

fn parse<T: for<'de> Deserialize<'de>>(table: &[(&'static str, V)]) -> Result<T, Error> {
    T::deserialize(MapDeserializer::new(table.iter().copied()))
}

/// Each model name parses into its variant with the documented defaults
/// (ε_w = ε_p, units = force, wall = image; spring–dashpot friction 0, k_t/k_n = 2/7).
#[test]
fn models_parse_with_defaults() {
    let c: CollisionsConfig = parse(&[
        ("model", V::S("short-range")),
        ("security_zone", V::F(0.06858)),
        ("stiffness", V::F(5e-7)),
    ])
    .unwrap();
    match c.validate("collisions").unwrap() {
        ContactModel::ShortRange(p) => {
            assert_eq!(p.wall_stiffness, 5e-7);
            assert_eq!(p.units, ShortRangeUnits::Force);
            assert_eq!(p.wall, ShortRangeWall::Image);
        }
        m => panic!("wrong model {m:?}"),
    }
    let c: CollisionsConfig = parse(&[
        ("model", V::S("short-range")),
        ("security_zone", V::F(0.06858)),
        ("stiffness", V::F(5e-7)),
        ("units", V::S("per-unit-mass")),
        ("wall", V::S("distance")),
    ])
    .unwrap();
    assert!(matches!(
        c,
        CollisionsConfig::ShortRange {
            units: ShortRangeUnits::PerUnitMass,
            wall: ShortRangeWall::Distance,
            damping: None,
            ..
        }
    ));
    let c: CollisionsConfig = parse(&[
        ("model", V::S("spring-dashpot")),
        ("restitution", V::F(0.9)),
        ("contact_time", V::F(1e-3)),
    ])
    .unwrap();
    match c.validate("collisions").unwrap() {
        ContactModel::SpringDashpot(p) => {
            assert_eq!(p.friction, 0.0);
            assert!((p.kt_ratio - 2.0 / 7.0).abs() < 1e-15);
        }
        m => panic!("wrong model {m:?}"),
    }
    let c: CollisionsConfig = parse(&[
        ("model", V::S("hertz-mindlin")),
        ("youngs_modulus", V::F(1e7)),
        ("poisson_ratio", V::F(0.3)),
        ("restitution", V::F(0.3)),
        ("friction", V::F(0.3)),
    ])
    .unwrap();
    assert_eq!(c.validate("collisions").unwrap().name(), "hertz-mindlin");
    let s: SubStepConfig = parse(&[("dt", V::F(2e-5))]).unwrap();
    assert_eq!(
        s.validate("collisions.substep").unwrap().max_overlap_ratio,
        0.25
    );
}

/// Unknown keys, unknown model names and missing required keys are errors that name them.
#[test]
fn unknown_and_missing_keys_are_rejected() {
    let e = parse::<CollisionsConfig>(&[
        ("model", V::S("spring-dashpot")),
        ("restitution", V::F(0.9)),
        ("contact_time", V::F(1e-3)),
        ("stifness", V::F(1.0)),
    ])
    .unwrap_err();
    assert!(e.to_string().contains("stifness"), "{e}");
    let e = parse::<CollisionsConfig>(&[("model", V::S("hertz")), ("restitution", V::F(0.9))])
        .unwrap_err();
    assert!(e.to_string().contains("hertz"), "{e}");
    let e =
        parse::<CollisionsConfig>(&[("model", V::S("hertz-mindlin")), ("restitution", V::F(0.9))])
            .unwrap_err();
    assert!(e.to_string().contains("youngs_modulus"), "{e}");
    let e = parse::<SubStepConfig>(&[("dt", V::F(1e-5)), ("substeps", V::F(3.0))]).unwrap_err();
    assert!(e.to_string().contains("substeps"), "{e}");
}

/// Nested tables and arrays: a full `[bed]` table (the seed S1 packing of the bed module doc)
/// parses, and an unknown key inside `[bed.insertion]` is rejected by name.
#[test]
fn bed_table_parses_and_rejects_unknown_keys() {
    use dem_collisions::BedConfig;
    #[derive(Clone, Copy)]
    enum W {
        S(&'static str),
        F(f64),
        A(&'static [f64]),
        M(&'static [(&'static str, W)]),
    }
    impl<'de> de::Deserializer<'de> for W {
        type Error = Error;
        fn deserialize_any<X: Visitor<'de>>(self, v: X) -> Result<X::Value, Error> {
            match self {
                W::S(s) => v.visit_borrowed_str(s),
                W::F(x) => {
                    if x.fract() == 0.0 && x >= 0.0 {
                        v.visit_u64(x as u64)
                    } else {
                        v.visit_f64(x)
                    }
                }
                W::A(a) => v.visit_seq(de::value::SeqDeserializer::new(a.iter().copied())),
                W::M(m) => v.visit_map(MapDeserializer::new(m.iter().copied())),
            }
        }
        fn deserialize_option<X: Visitor<'de>>(self, v: X) -> Result<X::Value, Error> {
            v.visit_some(self)
        }
        fn deserialize_f64<X: Visitor<'de>>(self, v: X) -> Result<X::Value, Error> {
            match self {
                W::F(x) => v.visit_f64(x),
                other => other.deserialize_any(v),
            }
        }
        serde::forward_to_deserialize_any! {
            bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 char str string
            bytes byte_buf unit unit_struct newtype_struct seq tuple
            tuple_struct map struct enum identifier ignored_any
        }
    }
    impl<'de> IntoDeserializer<'de, Error> for W {
        type Deserializer = W;
        fn into_deserializer(self) -> W {
            self
        }
    }
    const INS: &[(&str, W)] = &[
        ("lo", W::A(&[0.0, 0.0, 0.25])),
        ("hi", W::A(&[0.006858, 0.203997, 0.44])),
        ("velocity", W::A(&[0.0, 0.0, -0.5])),
        ("rate", W::F(4000.0)),
        ("every", W::F(0.08)),
    ];
    const COLL: &[(&str, W)] = &[
        ("model", W::S("hertz-mindlin")),
        ("youngs_modulus", W::F(1e7)),
        ("poisson_ratio", W::F(0.3)),
        ("restitution", W::F(0.3)),
        ("friction", W::F(0.3)),
    ];
    const BED: &[(&str, W)] = &[
        ("n_particles", W::F(1204.0)),
        ("diameter", W::F(0.00635)),
        ("density", W::F(2500.0)),
        ("box_lo", W::A(&[0.0, 0.0, 0.0])),
        ("box_hi", W::A(&[0.006858, 0.203997, 0.44577])),
        ("gravity", W::A(&[0.0, 0.0, -9.81])),
        ("dt", W::F(2e-5)),
        ("ke_threshold", W::F(1e-8)),
        ("max_time", W::F(1.5)),
        ("seed", W::F(32452867.0)),
        ("insertion", W::M(INS)),
        ("collisions", W::M(COLL)),
    ];
    let cfg =
        BedConfig::deserialize(MapDeserializer::<_, Error>::new(BED.iter().copied())).unwrap();
    assert_eq!(cfg.n_particles, 1204);
    assert_eq!(cfg.insertion.rate, Some(4000.0));
    assert!(cfg.periodic.is_empty());
    assert!(dem_collisions::Pour::<dem_collisions::D3>::new(&cfg).is_ok());
    const INS_BAD: &[(&str, W)] = &[
        ("lo", W::A(&[0.0, 0.0, 0.25])),
        ("hi", W::A(&[0.006858, 0.203997, 0.44])),
        ("ratee", W::F(4000.0)),
    ];
    let mut bad: Vec<(&str, W)> = BED.to_vec();
    bad[10] = ("insertion", W::M(INS_BAD));
    let e = BedConfig::deserialize(MapDeserializer::<_, Error>::new(bad.into_iter())).unwrap_err();
    assert!(e.to_string().contains("ratee"), "{e}");
}
