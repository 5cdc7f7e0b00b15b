//! Envelope bands: check semantics on bands with known geometry, the
//! format's validation (one test per error variant), storage variants.

use std::f64::consts::{FRAC_PI_2, PI, TAU};

use dualrub_core::envelope::crc::{crc32, Crc32};
use dualrub_core::envelope::format::{self, encode, encoded_len, HEADER_LEN};
use dualrub_core::envelope::{
    assess, check, locate, omega_range, Band, BandId, BandSource, Condition, Count, EnvelopeFile,
    FormatError, Kind, Precision, Rotor, SectorParams, ValueError, Verdict,
};

type B64 = Band<f64, 8, 4096>;
type B32 = Band<f32, 8, 4096>;

const HP_RUB: BandId = BandId::new(Rotor::Hp, Kind::Rub);
const HP_OK: BandId = BandId::new(Rotor::Hp, Kind::Healthy);

/// Origin of the test bands: (1000 rad/s, 1e-4 m), A = 5e5.
const P: SectorParams = SectorParams {
    omega0: 1000.0,
    r0: 1e-4,
    a_scale: 5e5,
};

fn grid(a0: f64, a1: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|j| {
            if j + 1 == n {
                a1
            } else {
                a0 + (a1 - a0) * j as f64 / (n - 1) as f64
            }
        })
        .collect()
}

/// Half annulus 20 ≤ ρ ≤ 30 above the origin (α ∈ [0, π]).
fn half_ring(n: usize) -> B64 {
    let mut b = B64::new(HP_RUB);
    let a = grid(0.0, PI, n);
    b.push_sector(P, &a, &vec![20.0; n], &vec![30.0; n])
        .unwrap();
    b
}

/// Full annulus 20 ≤ ρ ≤ 30 as two sectors (upper, lower).
fn full_ring(n: usize) -> B64 {
    let mut b = half_ring(n);
    let a = grid(-PI, 0.0, n);
    b.push_sector(P, &a, &vec![20.0; n], &vec![30.0; n])
        .unwrap();
    b
}

fn bytes_of<B: BandSource>(precision: Precision, bands: &[B]) -> Vec<u8> {
    let mut out = vec![0u8; encoded_len(precision, bands).unwrap()];
    encode(precision, bands, &mut out).unwrap();
    out
}

/// Rewrites the CRC after a deliberate change.
fn fix_crc(bytes: &mut [u8]) {
    let n = bytes.len();
    let c = crc32(&bytes[..n - 4]);
    bytes[n - 4..].copy_from_slice(&c.to_le_bytes());
}

/// Amplitude of the scaled ordinate y.
fn r_of(y: f64) -> f64 {
    P.r0 + y / P.a_scale
}

/// Tolerance for chord-vs-circle differences: sagitta of a 30-radius arc
/// over one step of a 181-sample half circle, in metres.
const CHORD_TOL: f64 = 30.0 * (1.0 - 0.9998477) / 5e5 * 2.0;

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

// ---------------------------------------------------------------------------
// CRC
// ---------------------------------------------------------------------------

#[test]
fn crc32_known_check_values() {
    assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
    assert_eq!(crc32(b""), 0x0000_0000);
    assert_eq!(crc32(&[0u8; 32]), 0x190A_55AD);
    assert_eq!(crc32(&[0xFFu8; 32]), 0xFF6C_AB0B);
    let mut c = Crc32::new();
    c.update(b"1234");
    c.update(b"56789");
    assert_eq!(c.finish(), 0xCBF4_3926);
}

// ---------------------------------------------------------------------------
// Check semantics
// ---------------------------------------------------------------------------

#[test]
fn verdicts_on_a_half_ring() {
    let b = half_ring(181);
    // Straight above the origin (x = 0, α = π/2 is a sample): [20, 30] exactly.
    assert_eq!(check(&b, 1000.0, r_of(25.0)), Verdict::Inside);
    assert_eq!(check(&b, 1000.0, r_of(20.0)), Verdict::Inside); // closed
    assert_eq!(check(&b, 1000.0, r_of(30.0)), Verdict::Inside);
    let Verdict::Above { margin } = check(&b, 1000.0, r_of(40.0)) else {
        panic!("expected Above")
    };
    assert!(close(margin, 10.0 / 5e5, 1e-15), "{margin}");
    let Verdict::Below { margin } = check(&b, 1000.0, r_of(5.0)) else {
        panic!("expected Below")
    };
    assert!(close(margin, 15.0 / 5e5, 1e-15), "{margin}");
    // x = 10: y in [sqrt(300), sqrt(800)] (up to the chords).
    let Verdict::Above { margin } = check(&b, 1010.0, r_of(40.0)) else {
        panic!()
    };
    assert!(
        close(margin, (40.0 - 800f64.sqrt()) / 5e5, CHORD_TOL),
        "{margin}"
    );
    let Verdict::Below { margin } = check(&b, 1010.0, r_of(0.0)) else {
        panic!()
    };
    assert!(close(margin, 300f64.sqrt() / 5e5, CHORD_TOL), "{margin}");
    // x = 25 > 20: from the ray α = 0 (y = 0) up to the outer circle.
    assert_eq!(check(&b, 1025.0, r_of(0.0)), Verdict::Inside);
    let Verdict::Below { margin } = check(&b, 1025.0, r_of(-1.0)) else {
        panic!()
    };
    assert!(close(margin, 1.0 / 5e5, 1e-15), "{margin}");
    // Outside the band's speed range.
    assert_eq!(check(&b, 1030.5, r_of(1.0)), Verdict::OutOfRange);
    assert_eq!(check(&b, 969.0, r_of(1.0)), Verdict::OutOfRange);
    assert_eq!(check(&b, -5.0, 0.0), Verdict::OutOfRange);
    // Non-finite input.
    for (w, r) in [(f64::NAN, 1e-4), (1000.0, f64::NAN), (f64::INFINITY, 1e-4)] {
        assert_eq!(check(&b, w, r), Verdict::InvalidInput);
        assert_eq!(locate(&b, w, r), None);
    }
    let (lo, hi) = omega_range(&b).unwrap();
    assert!(
        close(lo, 970.0, 1e-9) && close(hi, 1030.0, 1e-9),
        "{lo} {hi}"
    );
    // An empty band answers OutOfRange everywhere.
    assert_eq!(check(&B64::new(HP_RUB), 1000.0, 1e-4), Verdict::OutOfRange);
    assert_eq!(omega_range(&B64::new(HP_RUB)), None);
}

#[test]
fn full_ring_is_multivalued_and_gives_between() {
    let b = full_ring(181);
    let (above, below) = match check(&b, 1010.0, r_of(0.0)) {
        Verdict::Between { above, below } => (above, below),
        v => panic!("expected Between, got {v:?}"),
    };
    let d = 300f64.sqrt() / 5e5;
    assert!(close(above, d, CHORD_TOL) && close(below, d, CHORD_TOL));
    assert_eq!(check(&b, 1010.0, r_of(-25.0)), Verdict::Inside);
    assert_eq!(check(&b, 1010.0, r_of(25.0)), Verdict::Inside);
    assert!(matches!(
        check(&b, 1010.0, r_of(35.0)),
        Verdict::Above { .. }
    ));
    assert!(matches!(
        check(&b, 1010.0, r_of(-35.0)),
        Verdict::Below { .. }
    ));
    assert_eq!(
        Verdict::Between {
            above: 1.0,
            below: 2.0
        }
        .distances(),
        (1.0, 2.0)
    );
    // The point at y = 0, x = 25 lies on both sectors' α = 0 rays.
    assert_eq!(check(&b, 1025.0, r_of(0.0)), Verdict::Inside);
}

#[test]
fn a_single_sector_may_span_the_full_circle() {
    let n = 361;
    let mut b = B64::new(HP_RUB);
    let a = grid(-PI, PI - 1e-9, n);
    b.push_sector(P, &a, &vec![20.0; n], &vec![30.0; n])
        .unwrap();
    assert!(matches!(
        check(&b, 1010.0, r_of(0.0)),
        Verdict::Between { .. }
    ));
    // θ = π (left on the r0 line) is inside the span only after −2π unwrapping… or not at all:
    // the gap of 1e-9 rad leaves a sliver, the rest of the left side is covered.
    assert_eq!(check(&b, 975.0, r_of(0.5)), Verdict::Inside);
    let loc = locate(&b, 975.0, r_of(-0.5)).unwrap();
    assert!(loc.alpha < -PI + 0.1, "{loc:?}");
}

#[test]
fn union_of_sectors_with_different_origins() {
    let mut b = half_ring(91);
    let p2 = SectorParams {
        omega0: 1200.0,
        r0: 2e-4,
        a_scale: 1e6,
    };
    let a = grid(-FRAC_PI_2, FRAC_PI_2, 91);
    b.push_sector(p2, &a, &vec![0.0; 91], &vec![10.0; 91])
        .unwrap();
    // Second sector: half disc of radius 10 to the right of (1200, 2e-4), A = 1e6.
    assert_eq!(check(&b, 1205.0, 2e-4 + 5e-6), Verdict::Inside);
    assert_eq!(check(&b, 1205.0, 2e-4 - 5e-6), Verdict::Inside);
    // Just right of the origin (exactly at x = 0 only the apex is in the
    // computed band: cos(π/2) is 6e-17, not 0, so the edge ray lies a hair
    // to the right).
    let Verdict::Above { margin } = check(&b, 1200.0 + 1e-6, 2e-4 + 2e-5) else {
        panic!()
    };
    assert!(close(margin, 1e-5, 1e-11), "{margin}");
    assert!(matches!(
        check(&b, 1200.0, 2e-4 + 2e-5),
        Verdict::Above { .. }
    ));
    // Between the two sectors' speed ranges.
    assert_eq!(check(&b, 1100.0, 2e-4), Verdict::OutOfRange);
    let loc = locate(&b, 1205.0, 2e-4 + 5e-6).unwrap();
    assert_eq!(loc.sector, 1);
    assert!(close(loc.alpha, (5.0f64).atan2(5.0), 1e-12), "{loc:?}");
    assert!(close(loc.rho, 50f64.sqrt(), 1e-9));
    assert!(loc.rho_lo == 0.0 && close(loc.rho_hi, 10.0, 1e-2));
}

/// xorshift64*: deterministic, dependency-free.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.next()
    }
}

#[test]
fn locate_and_check_agree_and_margins_are_vertical_distances() {
    // A wobbly band: ρ_lo, ρ_hi vary with α.
    let n = 97;
    let a = grid(-PI, PI * 0.999, n);
    let lo: Vec<f64> = a.iter().map(|x| 10.0 + 3.0 * (3.0 * x).sin()).collect();
    let hi: Vec<f64> = a.iter().map(|x| 22.0 + 5.0 * (2.0 * x).cos()).collect();
    let mut b = B64::new(HP_RUB);
    b.push_sector(P, &a, &lo, &hi).unwrap();
    let mut rng = Rng(0x1234_5678_9abc_def1);
    let mut counts = [0usize; 4];
    for _ in 0..20_000 {
        let w = rng.range(960.0, 1040.0);
        let r = r_of(rng.range(-35.0, 35.0));
        let v = check(&b, w, r);
        let l = locate(&b, w, r);
        if let Some(l) = l {
            // Skip points within rounding of an edge.
            if (l.rho - l.rho_lo).abs() > 1e-9 && (l.rho_hi - l.rho).abs() > 1e-9 {
                assert_eq!(v, Verdict::Inside, "({w}, {r}): {l:?}");
            }
        }
        match v {
            Verdict::Inside => {
                counts[0] += 1;
            }
            Verdict::Above { margin } => {
                counts[1] += 1;
                assert!(margin > 0.0);
                assert_eq!(check(&b, w, r - margin - 1e-12), Verdict::Inside);
                assert!(!check(&b, w, r - margin + 1e-12).is_inside());
            }
            Verdict::Below { margin } => {
                counts[2] += 1;
                assert!(margin > 0.0);
                assert_eq!(check(&b, w, r + margin + 1e-12), Verdict::Inside);
                assert!(!check(&b, w, r + margin - 1e-12).is_inside());
            }
            Verdict::Between { above, below } => {
                counts[3] += 1;
                assert_eq!(check(&b, w, r - above - 1e-12), Verdict::Inside);
                assert_eq!(check(&b, w, r + below + 1e-12), Verdict::Inside);
                assert!(!check(&b, w, r - above + 1e-12).is_inside());
                assert!(!check(&b, w, r + below - 1e-12).is_inside());
            }
            Verdict::OutOfRange => assert!(!(970.0..=1030.0).contains(&w) || l.is_none()),
            Verdict::InvalidInput => panic!(),
        }
        if v.is_inside() && l.is_none() {
            // Only on an edge (within rounding): nudge inwards is not
            // possible generically, so require the point to be close to it.
            let d = [1e-10, -1e-10]
                .iter()
                .any(|&e| !check(&b, w, r + e).is_inside());
            assert!(d, "inside by check, not located: ({w}, {r})");
        }
    }
    assert!(counts.iter().all(|&c| c > 100), "{counts:?}");
}

#[test]
fn assess_combines_rub_and_healthy() {
    use Verdict::*;
    let a = Above { margin: 1e-6 };
    assert_eq!(assess(Inside, Inside), Condition::Both);
    assert_eq!(assess(Inside, a), Condition::Rub);
    assert_eq!(assess(Inside, OutOfRange), Condition::Rub);
    assert_eq!(assess(a, Inside), Condition::Healthy);
    assert_eq!(assess(a, Below { margin: 1e-6 }), Condition::Anomalous);
    assert_eq!(assess(OutOfRange, a), Condition::Anomalous);
    assert_eq!(assess(OutOfRange, OutOfRange), Condition::OutOfRange);
    assert_eq!(assess(InvalidInput, Inside), Condition::InvalidInput);
    assert_eq!(Condition::Rub.code(), "rub");
}

// ---------------------------------------------------------------------------
// Storage and round trip
// ---------------------------------------------------------------------------

#[test]
fn encode_parse_load_round_trip_f64_and_f32() {
    let rub = full_ring(33);
    let mut ok = half_ring(17);
    ok.clear(HP_OK);
    ok.push_sector(P, &grid(0.0, 3.0, 5), &[1.0; 5], &[2.0; 5])
        .unwrap();
    for precision in [Precision::F64, Precision::F32] {
        let bytes = bytes_of(precision, &[&rub, &ok]);
        let file = EnvelopeFile::parse(&bytes).unwrap();
        assert_eq!(file.precision(), precision);
        assert_eq!(file.band_count(), 2);
        assert_eq!(file.sector_total(), 3);
        assert_eq!(file.sample_total(), 33 + 33 + 5);
        assert_eq!(file.ids()[..3], [Some(HP_RUB), Some(HP_OK), None]);
        let mut b64 = B64::new(HP_RUB);
        b64.load(&file, HP_RUB).unwrap();
        let fb = file.find(HP_RUB).unwrap();
        let mut b32 = B32::new(HP_RUB);
        let r32 = b32.load(&file, HP_RUB);
        if precision == Precision::F64 {
            assert_eq!(r32, Err(FormatError::PrecisionLoss));
            assert_eq!(b32.sector_count(), 0);
        } else {
            r32.unwrap();
        }
        let mut rng = Rng(7);
        for _ in 0..2000 {
            let w = rng.range(960.0, 1040.0);
            let r = r_of(rng.range(-35.0, 35.0));
            let v = check(&b64, w, r);
            assert_eq!(check(&fb, w, r), v);
            assert_eq!(locate(&fb, w, r), locate(&b64, w, r));
            if precision == Precision::F64 {
                // The file holds exactly the band's values.
                assert_eq!(v, check(&rub, w, r));
            } else {
                assert_eq!(check(&b32, w, r), v);
            }
        }
    }
}

#[test]
fn capacity_and_missing_band_errors() {
    let rub = full_ring(33);
    let bytes = bytes_of(Precision::F64, &[&rub]);
    let file = EnvelopeFile::parse(&bytes).unwrap();
    let mut small: Band<f64, 1, 4096> = Band::new(HP_RUB);
    assert_eq!(
        small.load(&file, HP_RUB),
        Err(FormatError::Capacity {
            what: Count::Sectors,
            needed: 2,
            capacity: 1
        })
    );
    let mut short: Band<f64, 4, 40> = Band::new(HP_RUB);
    assert_eq!(
        short.load(&file, HP_RUB),
        Err(FormatError::Capacity {
            what: Count::Samples,
            needed: 66,
            capacity: 40
        })
    );
    let mut b = B64::new(HP_RUB);
    assert_eq!(
        b.load(&file, HP_OK),
        Err(FormatError::NoSuchBand { id: HP_OK })
    );
    assert_eq!(
        b.load_bytes(&bytes[..10], HP_RUB),
        Err(FormatError::Truncated {
            needed: 28,
            found: 10
        })
    );
    b.load_bytes(&bytes, HP_RUB).unwrap();
    assert_eq!(b.sample_count(), 66);
    // push_sector beyond the capacity leaves the band unchanged.
    let mut one: Band<f64, 1, 64> = Band::new(HP_RUB);
    one.push_sector(P, &[0.0, 1.0], &[1.0; 2], &[2.0; 2])
        .unwrap();
    assert!(matches!(
        one.push_sector(P, &[0.0, 1.0], &[1.0; 2], &[2.0; 2]),
        Err(FormatError::Capacity {
            what: Count::Sectors,
            ..
        })
    ));
    assert_eq!(one.sector_count(), 1);
}

#[test]
fn in_memory_validation() {
    let mut b = B64::new(HP_RUB);
    let bad = |b: &mut B64, p: SectorParams, a: &[f64], lo: &[f64], hi: &[f64]| match b
        .push_sector(p, a, lo, hi)
    {
        Err(FormatError::BadValue { sample, what, .. }) => (sample, what),
        other => panic!("{other:?}"),
    };
    let a = [0.0, 0.5, 1.0];
    let one = [1.0; 3];
    let two = [2.0; 3];
    let q = |omega0, r0, a_scale| SectorParams {
        omega0,
        r0,
        a_scale,
    };
    assert_eq!(
        bad(&mut b, q(f64::NAN, 0.0, 1.0), &a, &one, &two).1,
        ValueError::Omega0
    );
    assert_eq!(
        bad(&mut b, q(0.0, f64::INFINITY, 1.0), &a, &one, &two).1,
        ValueError::R0
    );
    assert_eq!(
        bad(&mut b, q(0.0, 0.0, 0.0), &a, &one, &two).1,
        ValueError::AScale
    );
    assert_eq!(
        bad(&mut b, q(0.0, 0.0, -1.0), &a, &one, &two).1,
        ValueError::AScale
    );
    assert_eq!(
        bad(&mut b, P, &[0.0, 0.5, 0.5], &one, &two),
        (2, ValueError::AlphaNotIncreasing)
    );
    assert_eq!(
        bad(&mut b, P, &[0.0, 0.5, f64::NAN], &one, &two),
        (2, ValueError::Alpha)
    );
    assert_eq!(
        bad(&mut b, P, &[0.0, 20.0, 21.0], &one, &two),
        (1, ValueError::Alpha)
    );
    assert_eq!(
        bad(&mut b, P, &[0.0, PI, 4.0], &one, &two),
        (1, ValueError::AlphaStep)
    );
    assert_eq!(
        bad(&mut b, P, &[0.0, 3.0, 6.0, 6.3], &[1.0; 4], &[2.0; 4]),
        (3, ValueError::AlphaSpan)
    );
    assert_eq!(
        bad(&mut b, P, &a, &[1.0, -1.0, 1.0], &two),
        (1, ValueError::RhoLo)
    );
    assert_eq!(
        bad(&mut b, P, &a, &one, &[2.0, 0.5, 2.0]),
        (1, ValueError::RhoHi)
    );
    assert_eq!(
        bad(&mut b, P, &a, &one, &[2.0, f64::NAN, 2.0]),
        (1, ValueError::RhoHi)
    );
    assert_eq!(bad(&mut b, P, &a, &one, &[2.0; 2]).1, ValueError::Missing);
    assert!(matches!(
        b.push_sector(P, &[0.0], &[1.0], &[2.0]),
        Err(FormatError::BadCount {
            what: Count::Samples,
            found: 1
        })
    ));
    assert_eq!(b.sector_count(), 0);
    // A span of exactly 2π and a step just below π are fine.
    b.push_sector(P, &[-PI, 0.0 - 1e-9, PI - 2e-9], &one, &two)
        .unwrap();
    b.push_sector(P, &[0.0, TAU - 1e-12], &[1.0; 2], &[2.0; 2])
        .unwrap_err();
}

// ---------------------------------------------------------------------------
// Format: one test per error variant
// ---------------------------------------------------------------------------

fn sample_file() -> Vec<u8> {
    let rub = full_ring(9);
    let mut ok = B64::new(HP_OK);
    ok.push_sector(P, &grid(0.0, 3.0, 4), &[1.0; 4], &[2.0; 4])
        .unwrap();
    bytes_of(Precision::F64, &[&rub, &ok])
}

fn parse_err(bytes: &[u8]) -> FormatError {
    EnvelopeFile::parse(bytes).expect_err("must be rejected")
}

#[test]
fn layout_matches_the_spec() {
    let f = sample_file();
    // 24 header + 2 bands × 8 + sectors (8 + (3 + 3n)·8) + 4 CRC.
    let expect = 24 + 16 + 2 * (8 + 30 * 8) + (8 + 15 * 8) + 4;
    assert_eq!(f.len(), expect);
    assert_eq!(&f[..4], b"DREV");
    assert_eq!(u16::from_le_bytes([f[4], f[5]]), 1);
    assert_eq!(f[6], 8);
    assert_eq!(f[7], 2);
    assert_eq!(
        u32::from_le_bytes(f[8..12].try_into().unwrap()) as usize,
        f.len()
    );
    assert_eq!(u32::from_le_bytes(f[12..16].try_into().unwrap()), 3);
    assert_eq!(u32::from_le_bytes(f[16..20].try_into().unwrap()), 9 + 9 + 4);
    assert_eq!(&f[24..28], &[1, 0, 2, 0]); // hp, rub, 2 sectors
    assert_eq!(u32::from_le_bytes(f[32..36].try_into().unwrap()), 9);
    assert_eq!(f64::from_le_bytes(f[40..48].try_into().unwrap()), 1000.0);
    assert_eq!(f64::from_le_bytes(f[48..56].try_into().unwrap()), 1e-4);
    assert_eq!(f64::from_le_bytes(f[56..64].try_into().unwrap()), 5e5);
    assert_eq!(f64::from_le_bytes(f[64..72].try_into().unwrap()), 0.0); // α_0
    let n = f.len();
    assert_eq!(
        u32::from_le_bytes(f[n - 4..].try_into().unwrap()),
        crc32(&f[..n - 4])
    );
    assert_eq!(format::sector_len(9, 8), Some(8 + 30 * 8));
}

#[test]
fn every_truncation_and_every_bit_flip_is_rejected() {
    let f = sample_file();
    for len in 0..f.len() {
        assert!(EnvelopeFile::parse(&f[..len]).is_err(), "prefix {len}");
    }
    for i in 0..f.len() {
        for bit in 0..8 {
            let mut g = f.clone();
            g[i] ^= 1 << bit;
            assert!(EnvelopeFile::parse(&g).is_err(), "byte {i} bit {bit}");
        }
    }
}

#[test]
fn header_errors() {
    let f = sample_file();
    assert_eq!(
        parse_err(&f[..20]),
        FormatError::Truncated {
            needed: 28,
            found: 20
        }
    );
    assert_eq!(
        parse_err(b"PNG\x89 and more bytes of nonsense"),
        FormatError::BadMagic
    );
    assert_eq!(parse_err(b"XYZW"), FormatError::BadMagic);
    let mut g = f.clone();
    // Versions 1 and 2 are read (issue 14: format v2); 3 is unknown.
    g[4] = 3;
    assert_eq!(parse_err(&g), FormatError::UnsupportedVersion { found: 3 });
    let mut g = f.clone();
    g.push(0);
    assert!(matches!(parse_err(&g), FormatError::TrailingBytes { .. }));
    assert!(matches!(
        parse_err(&f[..f.len() - 1]),
        FormatError::Truncated { .. }
    ));
    let mut g = f.clone();
    g[100] ^= 0x40;
    assert!(matches!(parse_err(&g), FormatError::BadCrc { .. }));
    let mut g = f.clone();
    g[8..12].copy_from_slice(&(100u32 << 20).to_le_bytes());
    assert!(matches!(parse_err(&g), FormatError::TooLarge { .. }));
    // Everything below is past the CRC check: fix the CRC after the change.
    let with = |off: usize, val: &[u8]| {
        let mut g = f.clone();
        g[off..off + val.len()].copy_from_slice(val);
        fix_crc(&mut g);
        parse_err(&g)
    };
    assert_eq!(with(6, &[5]), FormatError::BadValueWidth { found: 5 });
    assert_eq!(
        with(7, &[0]),
        FormatError::BadCount {
            what: Count::Bands,
            found: 0
        }
    );
    assert_eq!(
        with(7, &[17]),
        FormatError::BadCount {
            what: Count::Bands,
            found: 17
        }
    );
    assert_eq!(
        with(12, &4u32.to_le_bytes()),
        FormatError::TotalMismatch {
            what: Count::Sectors,
            declared: 4,
            found: 3
        }
    );
    assert_eq!(
        with(16, &0u32.to_le_bytes()),
        FormatError::TotalMismatch {
            what: Count::Samples,
            declared: 0,
            found: 22
        }
    );
    assert_eq!(with(20, &[1]), FormatError::Reserved { offset: 20 });
    // Three bands declared, two present: the structure runs into the CRC.
    assert!(matches!(with(7, &[3]), FormatError::Truncated { .. }));
    // One band declared: the second band's bytes are left over.
    assert!(matches!(with(7, &[1]), FormatError::LengthMismatch { .. }));
}

#[test]
fn band_and_sector_errors() {
    let f = sample_file();
    let with = |off: usize, val: &[u8]| {
        let mut g = f.clone();
        g[off..off + val.len()].copy_from_slice(val);
        fix_crc(&mut g);
        parse_err(&g)
    };
    let band0 = HEADER_LEN;
    assert_eq!(
        with(band0, &[2]),
        FormatError::BadTag {
            offset: 24,
            found: 2
        }
    );
    assert_eq!(
        with(band0 + 1, &[9]),
        FormatError::BadTag {
            offset: 25,
            found: 9
        }
    );
    // Second band made HP rub like the first.
    let band1 = band0 + 8 + 2 * (8 + 30 * 8);
    assert_eq!(
        with(band1 + 1, &[0]),
        FormatError::DuplicateBand { id: HP_RUB }
    );
    assert_eq!(
        with(band0 + 2, &0u16.to_le_bytes()),
        FormatError::BadCount {
            what: Count::Sectors,
            found: 0
        }
    );
    assert_eq!(
        with(band0 + 2, &65u16.to_le_bytes()),
        FormatError::BadCount {
            what: Count::Sectors,
            found: 65
        }
    );
    assert_eq!(
        with(band0 + 4, &[0, 0, 1]),
        FormatError::Reserved { offset: 28 }
    );
    let sec0 = band0 + 8;
    assert_eq!(
        with(sec0, &1u32.to_le_bytes()),
        FormatError::BadCount {
            what: Count::Samples,
            found: 1
        }
    );
    assert_eq!(
        with(sec0, &u32::MAX.to_le_bytes()),
        FormatError::BadCount {
            what: Count::Samples,
            found: u32::MAX
        }
    );
    // A sample count that runs past the end.
    assert!(matches!(
        with(sec0, &100_000u32.to_le_bytes()),
        FormatError::Truncated { .. }
    ));
    assert_eq!(with(sec0 + 7, &[1]), FormatError::Reserved { offset: 36 });
    let vals = sec0 + 8; // ω0, r0, A, then α[9], ρ_lo[9], ρ_hi[9]
    let bad = |off: usize, v: f64| match with(off, &v.to_le_bytes()) {
        FormatError::BadValue {
            band,
            sector,
            sample,
            what,
        } => (band, sector, sample, what),
        e => panic!("{e:?}"),
    };
    assert_eq!(bad(vals, f64::NAN), (0, 0, 0, ValueError::Omega0));
    assert_eq!(bad(vals + 8, f64::INFINITY), (0, 0, 0, ValueError::R0));
    assert_eq!(bad(vals + 16, 0.0), (0, 0, 0, ValueError::AScale));
    assert_eq!(
        bad(vals + 24 + 8 * 3, 0.1),
        (0, 0, 3, ValueError::AlphaNotIncreasing)
    );
    assert_eq!(
        bad(vals + 24 + 8 * 3, f64::NAN),
        (0, 0, 3, ValueError::Alpha)
    );
    assert_eq!(
        bad(vals + 24 + 8 * 9 + 8 * 4, -1.0),
        (0, 0, 4, ValueError::RhoLo)
    );
    assert_eq!(
        bad(vals + 24 + 8 * 18 + 8 * 5, 0.5),
        (0, 0, 5, ValueError::RhoHi)
    );
    // Second sector of band 0.
    let sec1 = sec0 + 8 + 30 * 8;
    assert_eq!(
        bad(sec1 + 8 + 24 + 8, -10.0),
        (0, 1, 1, ValueError::AlphaNotIncreasing)
    );
    // Errors print.
    for e in [
        FormatError::BadMagic,
        FormatError::PrecisionLoss,
        with(sec0 + 7, &[1]),
    ] {
        assert!(!e.to_string().is_empty());
    }
}

#[test]
fn encode_rejects_bad_input() {
    let rub = half_ring(5);
    let mut out = vec![0u8; 10];
    assert!(matches!(
        encode(Precision::F64, &[&rub], &mut out),
        Err(FormatError::BufferSize { .. })
    ));
    let none: [&B64; 0] = [];
    assert!(matches!(
        encode(Precision::F64, &none, &mut out),
        Err(FormatError::BadCount {
            what: Count::Bands,
            ..
        })
    ));
    let empty = B64::new(HP_OK);
    let mut out = vec![0u8; encoded_len(Precision::F64, &[&empty]).unwrap()];
    assert!(matches!(
        encode(Precision::F64, &[&empty], &mut out),
        Err(FormatError::BadCount {
            what: Count::Sectors,
            ..
        })
    ));
    // Duplicate ids are caught by the parse-back.
    let mut out = vec![0u8; encoded_len(Precision::F64, &[&rub, &rub]).unwrap()];
    assert_eq!(
        encode(Precision::F64, &[&rub, &rub], &mut out),
        Err(FormatError::DuplicateBand { id: HP_RUB })
    );
}
