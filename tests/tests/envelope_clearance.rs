//! An HP amplitude above the clearance δ is never "healthy": the healthy
//! band is clipped at δ (`dualrub_core::envelope::clip_healthy`), on the
//! host (`EnvelopeSet::check_with_clearance`, `dualrub envelope check`) and
//! in the firmware's code path (a `Band` loaded from the file, the same
//! core functions).

use std::path::PathBuf;

use dualrub::cli::run_argv;
use dualrub::envelope::{CheckReport, EnvelopeSet};
use dualrub_core::envelope::{self as env, Band, BandId, Condition, EnvelopeFile, Kind, Rotor};
use dualrub_core::RotorParams;

fn envelope_bytes() -> Vec<u8> {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../firmware/data/envelope.bin");
    std::fs::read(p).unwrap()
}

#[test]
fn no_hp_point_above_delta_is_healthy_over_a_grid() {
    let delta = RotorParams::REFERENCE.delta;
    let bytes = envelope_bytes();
    let set = EnvelopeSet::from_bytes(&bytes).unwrap();
    // The firmware's path: bands loaded into fixed storage from the file.
    let file = EnvelopeFile::parse(&bytes).unwrap();
    let load = |kind| {
        let id = BandId::new(Rotor::Hp, kind);
        let mut b: Box<Band<f32, 8, 512>> = Box::new(Band::new(id));
        b.load(&file, id).unwrap();
        b
    };
    let (rub, healthy) = (load(Kind::Rub), load(Kind::Healthy));
    let (mut above, mut were_healthy, mut healthy_below) = (0usize, 0usize, 0usize);
    // 0 … 1600 rad/s every 2 rad/s, 0 … 0.6 mm every 2 µm (801 × 301 points).
    for i in 0..=800 {
        let w = 2.0 * i as f64;
        for j in 0..=300 {
            let r = 2e-6 * j as f64;
            let rep = set.check_with_clearance(Rotor::Hp, w, r, delta);
            let (vr, vh) = (rub.check(w, r), healthy.check(w, r));
            let fw = env::assess_with_clearance(vr, vh, Rotor::Hp, r, delta);
            assert_eq!(
                fw.code(),
                rep.condition,
                "firmware path vs host at ({w}, {r})"
            );
            if r > delta {
                above += 1;
                assert!(
                    fw != Condition::Healthy && fw != Condition::Both,
                    "({w} rad/s, {r} m) above delta is {fw:?}"
                );
                // Without the clip the healthy band admits some of them.
                if matches!(env::assess(vr, vh), Condition::Healthy | Condition::Both) {
                    were_healthy += 1;
                }
            } else if matches!(fw, Condition::Healthy | Condition::Both) {
                healthy_below += 1;
            }
        }
    }
    eprintln!(
        "{above} grid points above delta, {were_healthy} of them healthy/both without the clip; {healthy_below} healthy/both points below delta"
    );
    assert!(were_healthy > 100, "{were_healthy}");
    assert!(healthy_below > 1000);
}

#[test]
fn cli_check_at_1065_above_delta_is_not_healthy() {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../firmware/data/envelope.bin");
    let p = p.to_str().unwrap();
    let run = |extra: &[&str]| -> CheckReport {
        let mut argv = vec![
            "dualrub", "envelope", "check", p, "--omega", "1065", "--amp", "4e-4", "--json",
        ];
        argv.extend_from_slice(extra);
        let mut out = Vec::new();
        run_argv(&argv, &mut out).unwrap();
        serde_json::from_str(String::from_utf8(out).unwrap().trim()).unwrap()
    };
    let rep = run(&[]);
    assert_ne!(rep.condition, "healthy");
    assert_eq!(rep.healthy.as_ref().unwrap().verdict, "above");
    assert!((rep.healthy.as_ref().unwrap().above - 1.2e-4).abs() < 1e-12);
    // A larger clearance keeps the no-rub band's verdict.
    let rep = run(&["--delta", "5e-4"]);
    assert_eq!(rep.condition, "healthy");
}
