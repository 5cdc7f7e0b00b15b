//! Parser fuzzing (proptest): arbitrary bytes and mutations of valid files
//! (bit flips, byte writes, insertions, deletions, truncation, chunk
//! duplication, "interesting" integers and floats written over fields),
//! half of them with the length field and the CRC repaired so that the
//! structural validation behind the CRC is reached. Whatever the input,
//! `EnvelopeFile::parse` returns (no panic, no out-of-bounds read: a panic
//! fails the test); whenever it accepts, loading and checking the bands
//! works and agrees between in-place and copied storage.
//!
//! Seeds: the committed corpus `tests/fuzz_corpus/*.bin` (two small files
//! written by `dualrub envelope export --from-sweep`, ~1.5 KB each) plus two
//! files built here. Case counts: `fuzz_parser` runs `PROPTEST_CASES` cases
//! (default 2000) in the normal test run; the dedicated run
//!
//! ```sh
//! cargo test -p dualrub-core --test fuzz_envelope -- --ignored
//! ```
//!
//! runs 100 000 cases of each property (`.ci/run` does this).

use std::f64::consts::PI;

use dualrub_core::envelope::crc::crc32;
use dualrub_core::envelope::format::{encode, encode_v2, encoded_len, encoded_len_v2};
use dualrub_core::envelope::{
    check, check_indicator, locate, omega_range, Band, BandId, BandSource, EnvelopeFile, Extension,
    IndicatorSlices, IndicatorSource, Kind, Precision, Rotor, SectorParams, SectorSource,
};
use proptest::prelude::*;
use proptest::test_runner::{Config, FileFailurePersistence, TestRunner};

fn seeds() -> Vec<Vec<u8>> {
    let mut out = Vec::new();
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fuzz_corpus");
    let mut paths: Vec<_> = std::fs::read_dir(dir)
        .expect("corpus directory")
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "bin"))
        .collect();
    paths.sort();
    for p in paths {
        let bytes = std::fs::read(&p).unwrap();
        EnvelopeFile::parse(&bytes).unwrap_or_else(|e| panic!("corpus {}: {e}", p.display()));
        out.push(bytes);
    }
    assert!(out.len() >= 2, "corpus missing");
    // Two built here: a 3-sector band in f64 and two bands in f32.
    let p = SectorParams {
        omega0: 1000.0,
        r0: 1e-4,
        a_scale: 5e5,
    };
    let mut a: Band<f64, 4, 64> = Band::new(BandId::new(Rotor::Lp, Kind::Healthy));
    a.push_sector(p, &[0.0, 1.0, 2.0, 3.0], &[1.0; 4], &[3.0; 4])
        .unwrap();
    a.push_sector(p, &[-3.0, -1.5, 0.0], &[0.0; 3], &[5.0; 3])
        .unwrap();
    a.push_sector(p, &[-PI, -0.5, 2.0, 3.0], &[2.0; 4], &[2.0; 4])
        .unwrap();
    let mut b: Band<f64, 4, 64> = Band::new(BandId::new(Rotor::Hp, Kind::Rub));
    b.push_sector(p, &[0.5, 1.0], &[1.0, 2.0], &[4.0, 4.5])
        .unwrap();
    for (precision, bands) in [(Precision::F64, vec![&a]), (Precision::F32, vec![&a, &b])] {
        let mut buf = vec![0u8; encoded_len(precision, &bands).unwrap()];
        encode(precision, &bands, &mut buf).unwrap();
        out.push(buf);
    }
    // A version-2 file: guard bands and a rub-indicator table.
    let bands = [&a, &b];
    let ext = Extension {
        guard_bands: &[0.0, 1e-5],
        threshold: 3e-7,
        indicator: Some(IndicatorSlices {
            edges: &[0.0, 800.0, 900.0, 1500.0],
            lo: &[0.0, 1e-4, 0.0],
            hi: &[0.0, 2e-3, 0.0],
        }),
    };
    let mut buf = vec![0u8; encoded_len_v2(Precision::F32, &bands, &ext).unwrap()];
    encode_v2(Precision::F32, &bands, &ext, &mut buf).unwrap();
    out.push(buf);
    out
}

/// One mutation.
#[derive(Clone, Debug)]
enum Mutation {
    FlipBit(usize, u8),
    SetByte(usize, u8),
    Insert(usize, Vec<u8>),
    Delete(usize, usize),
    Truncate(usize),
    Duplicate(usize, usize, usize),
    U16(usize, u16),
    U32(usize, u32),
    F32(usize, f32),
    F64(usize, f64),
}

fn interesting_u32() -> impl Strategy<Value = u32> {
    prop_oneof![
        Just(0u32),
        Just(1),
        Just(2),
        Just(3),
        Just(4),
        Just(8),
        Just(16),
        Just(17),
        Just(64),
        Just(65),
        Just(0xFFFF),
        Just(1 << 20),
        Just((1 << 20) + 1),
        Just(64 << 20),
        Just(u32::MAX),
        Just(u32::MAX - 3),
        any::<u32>(),
    ]
}

fn interesting_f64() -> impl Strategy<Value = f64> {
    prop_oneof![
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(f64::NEG_INFINITY),
        Just(0.0),
        Just(-0.0),
        Just(f64::MIN_POSITIVE),
        Just(5e-324),
        Just(f64::MAX),
        Just(-1.0),
        Just(PI),
        Just(-PI),
        Just(2.0 * PI),
        Just(4.0 * PI),
        Just(1e300),
        any::<f64>(),
        -20.0f64..20.0,
    ]
}

fn mutation() -> impl Strategy<Value = Mutation> {
    // Positions are reduced modulo the current length when applied.
    let pos = any::<usize>();
    prop_oneof![
        (pos, 0u8..8).prop_map(|(p, b)| Mutation::FlipBit(p, b)),
        (pos, any::<u8>()).prop_map(|(p, v)| Mutation::SetByte(p, v)),
        (pos, prop::collection::vec(any::<u8>(), 1..16)).prop_map(|(p, v)| Mutation::Insert(p, v)),
        (pos, 1usize..64).prop_map(|(p, n)| Mutation::Delete(p, n)),
        pos.prop_map(Mutation::Truncate),
        (pos, pos, 1usize..64).prop_map(|(a, b, n)| Mutation::Duplicate(a, b, n)),
        (pos, any::<u16>()).prop_map(|(p, v)| Mutation::U16(p, v)),
        (pos, interesting_u32()).prop_map(|(p, v)| Mutation::U32(p, v)),
        (pos, interesting_f64()).prop_map(|(p, v)| Mutation::F32(p, v as f32)),
        (pos, interesting_f64()).prop_map(|(p, v)| Mutation::F64(p, v)),
    ]
}

fn put(b: &mut [u8], at: usize, v: &[u8]) {
    if b.len() >= v.len() {
        let at = at % (b.len() - v.len() + 1);
        b[at..at + v.len()].copy_from_slice(v);
    }
}

fn apply(b: &mut Vec<u8>, m: &Mutation) {
    let len = b.len();
    match m {
        Mutation::FlipBit(p, bit) if len > 0 => b[p % len] ^= 1 << bit,
        Mutation::SetByte(p, v) if len > 0 => b[p % len] = *v,
        Mutation::Insert(p, v) => {
            let at = p % (len + 1);
            b.splice(at..at, v.iter().copied());
        }
        Mutation::Delete(p, n) if len > 0 => {
            let at = p % len;
            let end = (at + n).min(len);
            b.drain(at..end);
        }
        Mutation::Truncate(p) => b.truncate(p % (len + 1)),
        Mutation::Duplicate(from, to, n) if len > 0 => {
            let a = from % len;
            let chunk: Vec<u8> = b[a..(a + n).min(len)].to_vec();
            let at = to % (len + 1);
            b.splice(at..at, chunk);
        }
        Mutation::U16(p, v) => put(b, *p, &v.to_le_bytes()),
        Mutation::U32(p, v) => put(b, *p, &v.to_le_bytes()),
        Mutation::F32(p, v) => put(b, *p, &v.to_le_bytes()),
        Mutation::F64(p, v) => put(b, *p, &v.to_le_bytes()),
        _ => {}
    }
}

/// Makes the length field and the CRC consistent with the bytes.
fn repair(b: &mut [u8]) {
    let n = b.len();
    if n >= 12 {
        b[8..12].copy_from_slice(&(n as u32).to_le_bytes());
    }
    if n >= 4 {
        let c = crc32(&b[..n - 4]);
        b[n - 4..].copy_from_slice(&c.to_le_bytes());
    }
}

/// Parses; on success, loads and checks every band.
fn exercise(bytes: &[u8]) -> Result<bool, TestCaseError> {
    let Ok(file) = EnvelopeFile::parse(bytes) else {
        return Ok(false);
    };
    prop_assert!(file.band_count() >= 1);
    let mut total = 0;
    for i in 0..file.band_count() {
        let fb = file.band(i);
        prop_assert!(fb.is_some(), "band {} of an accepted file", i);
        let fb = fb.unwrap();
        prop_assert_eq!(file.find(fb.id()).map(|b| b.id()), Some(fb.id()));
        let mut b64: Box<Band<f64, 64, 4096>> = Box::new(Band::new(fb.id()));
        let loaded = b64.load(&file, fb.id()).is_ok();
        let mut b32: Box<Band<f32, 64, 4096>> = Box::new(Band::new(fb.id()));
        let loaded32 = b32.load(&file, fb.id()).is_ok();
        prop_assert!(!loaded32 || file.precision() == Precision::F32);
        let range = omega_range(&fb);
        prop_assert!(range.is_some());
        let (lo, hi) = range.unwrap();
        for k in 0..fb.sector_count() {
            let s = fb.sector(k);
            prop_assert!(s.is_some());
            let s = s.unwrap();
            total += s.len();
            let p = s.params();
            // Points on, inside and around the sector's samples.
            for j in [0, s.len() / 2, s.len() - 1] {
                let q = s.sample(j).unwrap();
                for rho in [q.rho_lo, 0.5 * (q.rho_lo + q.rho_hi), q.rho_hi * 1.01 + 1.0] {
                    let (w, r) = p.to_plane(q.alpha, rho);
                    for (w, r) in [(w, r), (lo, r), (hi, r), (0.5 * (lo + hi), p.r0)] {
                        let v = check(&fb, w, r);
                        let l = locate(&fb, w, r);
                        if loaded {
                            prop_assert_eq!(check(&*b64, w, r), v);
                            prop_assert_eq!(locate(&*b64, w, r), l);
                        }
                        if loaded32 {
                            prop_assert_eq!(check(&*b32, w, r), v);
                        }
                    }
                }
            }
        }
        prop_assert_eq!(total <= file.sample_total(), true);
    }
    prop_assert_eq!(total, file.sample_total());
    // Version 2: guard bands and the indicator table of an accepted file
    // are valid and can be checked against.
    for i in 0..file.band_count() + 1 {
        let g = file.guard_band(i);
        prop_assert!(g.is_finite() && g >= 0.0);
    }
    if let Some(t) = file.indicator() {
        prop_assert!(file.version() == 2 && t.cell_count() >= 1);
        for j in 0..t.cell_count() {
            let c = t.cell(j);
            prop_assert!(c.is_some());
            let c = c.unwrap();
            prop_assert!(c.omega_lo < c.omega_hi && c.lo <= c.hi);
            let w = 0.5 * (c.omega_lo + c.omega_hi);
            prop_assert!(check_indicator(&t, w, c.lo).is_inside());
        }
    }
    Ok(true)
}

fn config(cases: u32) -> Config {
    Config {
        cases,
        failure_persistence: Some(Box::new(FileFailurePersistence::Direct(
            "tests/proptest-regressions/fuzz_envelope.txt",
        ))),
        ..Config::default()
    }
}

fn env_cases(default: u32) -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

fn run_arbitrary(cases: u32) {
    let mut runner = TestRunner::new(config(cases));
    runner
        .run(&prop::collection::vec(any::<u8>(), 0..2048), |bytes| {
            exercise(&bytes).map(|_| ())
        })
        .unwrap();
}

/// Arbitrary bytes behind a valid header prefix (magic, version) and with
/// a repaired length and CRC, so that header-field and structure checks
/// are reached.
fn run_framed(cases: u32) {
    let mut runner = TestRunner::new(config(cases));
    runner
        .run(
            &(prop::collection::vec(any::<u8>(), 24..1024), 0usize..4),
            |(mut bytes, variant)| {
                bytes[..4].copy_from_slice(b"DREV");
                bytes[4..6].copy_from_slice(&1u16.to_le_bytes());
                bytes[6] = [4, 8, 4, 8][variant];
                bytes[7] = 1 + (bytes[7] % 3);
                repair(&mut bytes);
                exercise(&bytes).map(|_| ())
            },
        )
        .unwrap();
}

fn run_mutations(cases: u32) -> u32 {
    let seeds = seeds();
    let n = seeds.len();
    let accepted = std::cell::Cell::new(0u32);
    let mut runner = TestRunner::new(config(cases));
    runner
        .run(
            &(0..n, prop::collection::vec(mutation(), 1..8), any::<bool>()),
            |(seed, muts, fix)| {
                let mut b = seeds[seed].clone();
                for m in &muts {
                    apply(&mut b, m);
                }
                if fix {
                    repair(&mut b);
                }
                if exercise(&b)? {
                    accepted.set(accepted.get() + 1);
                }
                Ok(())
            },
        )
        .unwrap();
    // Some mutated files must still be valid (values changed within the
    // rules), or the property above was never exercised.
    if cases >= 1000 {
        assert!(accepted.get() > 0, "no mutated file was accepted");
    }
    accepted.get()
}

#[test]
fn corpus_and_seeds_parse() {
    for s in seeds() {
        assert!(exercise(&s).unwrap());
    }
}

#[test]
fn fuzz_parser() {
    let cases = env_cases(2000);
    run_arbitrary(cases);
    run_framed(cases);
    run_mutations(cases);
}

/// The dedicated run: 100 000 cases (or `PROPTEST_CASES` if larger) of
/// each of the three properties.
#[test]
#[ignore = "long: run by .ci/run with --ignored"]
fn fuzz_parser_100k() {
    let cases = env_cases(100_000).max(100_000);
    let t = std::time::Instant::now();
    run_arbitrary(cases);
    run_framed(cases);
    let accepted = run_mutations(cases);
    eprintln!(
        "fuzz_parser_100k: 3 x {cases} cases in {:.1} s ({accepted} mutated files accepted and checked)",
        t.elapsed().as_secs_f64()
    );
}
