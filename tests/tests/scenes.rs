//! Every example scene in `scenes/` parses, and its pipeline assembles on a
//! small stand-in volume of the same type (the examples stay runnable).

use cube3_core::scene::{Scene, VolumeSource};
use std::path::Path;

#[test]
fn example_scenes_parse_and_assemble() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes");
    let mut n = 0;
    for e in std::fs::read_dir(&dir).unwrap() {
        let p = e.unwrap().path();
        if p.extension().and_then(|x| x.to_str()) != Some("toml") {
            continue;
        }
        let s = Scene::load(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        let bits = match &s.volume {
            VolumeSource::Sphere { bits, .. }
            | VolumeSource::MarschnerLobb { bits, .. }
            | VolumeSource::Phantom { bits, .. } => *bits,
            _ => 8,
        };
        let small = cube3_core::volume::builtin::phantom([12, 12, 10], bits).unwrap();
        cube3_sim::pipeline(&s, &small, cube3_sim::FrameOptions::default())
            .unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        let r = cube3_sim::render(
            &s,
            &small,
            cube3_sim::Model::Rtl,
            &cube3_sim::RenderOptions::default(),
        )
        .unwrap();
        assert_eq!(r.report.image, s.size, "{}", p.display());
        n += 1;
    }
    assert!(n >= 8, "only {n} scenes found in {}", dir.display());
}
