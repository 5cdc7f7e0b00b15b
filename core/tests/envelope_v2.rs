//! Envelope format version 2 (issue 14): guard bands, the healthy-spectrum
//! threshold and the rub-indicator table after the bands; version-1 files
//! still read.

use dualrub_core::envelope::crc::crc32;
use dualrub_core::envelope::format::{encode, encode_v2, encoded_len, encoded_len_v2};
use dualrub_core::envelope::{
    check, check_indicator, Band, BandId, EnvelopeFile, Extension, FormatError, IndicatorSlices,
    IndicatorSource, Kind, Precision, Rotor, SectorParams, ValueError, Verdict,
};

fn band(id: BandId) -> Band<f64, 2, 16> {
    let mut b = Band::new(id);
    let p = SectorParams {
        omega0: 1000.0,
        r0: 1e-4,
        a_scale: 5e5,
    };
    b.push_sector(p, &[0.0, 1.0, 2.0, 3.0], &[10.0; 4], &[20.0; 4])
        .unwrap();
    b
}

const EDGES: [f64; 4] = [0.0, 800.0, 900.0, 1500.0];
const LO: [f64; 3] = [0.0, 1e-4, 0.0];
const HI: [f64; 3] = [0.0, 2e-3, 1e-6];

fn ext<'a>(guards: &'a [f64]) -> Extension<'a> {
    Extension {
        guard_bands: guards,
        threshold: 3e-7,
        indicator: Some(IndicatorSlices {
            edges: &EDGES,
            lo: &LO,
            hi: &HI,
        }),
    }
}

fn v2(precision: Precision) -> Vec<u8> {
    let (a, b) = (
        band(BandId::new(Rotor::Hp, Kind::Rub)),
        band(BandId::new(Rotor::Hp, Kind::Healthy)),
    );
    let bands = [&a, &b];
    let e = ext(&[2.5e-6, 0.0]);
    let mut out = vec![0u8; encoded_len_v2(precision, &bands, &e).unwrap()];
    assert_eq!(encode_v2(precision, &bands, &e, &mut out), Ok(out.len()));
    out
}

#[test]
fn v2_round_trip_and_layout() {
    for precision in [Precision::F64, Precision::F32] {
        let f = v2(precision);
        let w = precision.width() as usize;
        let v1_len = {
            let a = band(BandId::new(Rotor::Hp, Kind::Rub));
            encoded_len(precision, &[&a, &a]).unwrap()
        };
        // The extension: (B + 1) values, 8 bytes, (3M + 1) values.
        assert_eq!(f.len(), v1_len + (2 + 1) * w + 8 + (3 * 3 + 1) * w);
        assert_eq!(u16::from_le_bytes([f[4], f[5]]), 2);
        let n = f.len();
        assert_eq!(
            u32::from_le_bytes(f[n - 4..].try_into().unwrap()),
            crc32(&f[..n - 4])
        );
        let file = EnvelopeFile::parse(&f).unwrap();
        assert_eq!(file.version(), 2);
        assert_eq!(file.guard_band(0), precision.round(2.5e-6));
        assert_eq!(file.guard_band(1), 0.0);
        assert_eq!(file.guard_band(7), 0.0);
        assert_eq!(file.indicator_threshold(), Some(precision.round(3e-7)));
        let t = file.indicator().unwrap();
        assert_eq!(t.cell_count(), 3);
        let c = t.cell(1).unwrap();
        assert_eq!(
            (c.omega_lo, c.omega_hi, c.lo, c.hi),
            (800.0, 900.0, precision.round(1e-4), precision.round(2e-3))
        );
        // The bands read as in version 1.
        let b = file.band(0).unwrap();
        assert_eq!(check(&b, 1000.0, 1e-4 + 15.0 / 5e5), Verdict::Inside);
        assert_eq!(check_indicator(&t, 850.0, 1e-3), Verdict::Inside);
        assert!(matches!(
            check_indicator(&t, 1000.0, 1e-5),
            Verdict::Above { .. }
        ));
        assert_eq!(check_indicator(&t, 1600.0, 0.0), Verdict::OutOfRange);
    }
}

#[test]
fn v1_files_still_read() {
    let a = band(BandId::new(Rotor::Lp, Kind::Rub));
    let mut f = vec![0u8; encoded_len(Precision::F64, &[&a]).unwrap()];
    encode(Precision::F64, &[&a], &mut f).unwrap();
    assert_eq!(u16::from_le_bytes([f[4], f[5]]), 1);
    let file = EnvelopeFile::parse(&f).unwrap();
    assert_eq!(file.version(), 1);
    assert_eq!(file.guard_band(0), 0.0);
    assert_eq!(file.indicator_threshold(), None);
    assert!(file.indicator().is_none());
    // A version-1 body relabelled version 2 lacks the extension.
    let mut g = f.clone();
    g[4] = 2;
    let n = g.len();
    let c = crc32(&g[..n - 4]);
    g[n - 4..].copy_from_slice(&c.to_le_bytes());
    assert!(matches!(
        EnvelopeFile::parse(&g),
        Err(FormatError::Truncated { .. })
    ));
}

#[test]
fn v2_rejections() {
    let f = v2(Precision::F64);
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
    let a = band(BandId::new(Rotor::Hp, Kind::Rub));
    let bands = [&a];
    let try_ext = |e: Extension<'_>| {
        let mut out = vec![0u8; encoded_len_v2(Precision::F64, &bands, &e).unwrap()];
        encode_v2(Precision::F64, &bands, &e, &mut out).map(|_| ())
    };
    assert_eq!(
        try_ext(ext(&[-1.0])),
        Err(FormatError::BadExtension {
            index: 0,
            what: ValueError::GuardBand
        })
    );
    assert_eq!(
        try_ext(ext(&[0.0, 0.0])),
        Err(FormatError::BadExtension {
            index: 2,
            what: ValueError::Missing
        })
    );
    let mut e = ext(&[0.0]);
    e.threshold = f64::NAN;
    assert_eq!(
        try_ext(e),
        Err(FormatError::BadExtension {
            index: 0,
            what: ValueError::Threshold
        })
    );
    let mut e = ext(&[0.0]);
    e.indicator = Some(IndicatorSlices {
        edges: &[0.0, 900.0, 800.0, 1500.0],
        lo: &LO,
        hi: &HI,
    });
    assert_eq!(
        try_ext(e),
        Err(FormatError::BadExtension {
            index: 1,
            what: ValueError::CellNotIncreasing
        })
    );
    let mut e = ext(&[0.0]);
    e.indicator = Some(IndicatorSlices {
        edges: &EDGES,
        lo: &[0.0, 3e-3, 0.0],
        hi: &HI,
    });
    assert_eq!(
        try_ext(e),
        Err(FormatError::BadExtension {
            index: 1,
            what: ValueError::IndicatorHi
        })
    );
    // No table: the file ends after the cell count.
    let mut e = ext(&[1e-6]);
    e.indicator = None;
    try_ext(e).unwrap();
}
