//! Envelopes from the files of a `dualrub uq` run (`envelope export
//! --from-uq DIR`), read typed: `uq.json` as the [`UqDoc`] its writer
//! produced, `bounds.csv` row by row into [`BoundsRow`] with the `csv`
//! crate (columns by header name, so added columns are ignored).

use std::collections::BTreeMap;
use std::path::Path;

use dualrub_core::envelope::{BandId, Kind, Rotor};
use dualrub_core::Field;
use serde::Deserialize;

use super::uq::{healthy_band_at_levels, part_sectors, UqEnvelopeOptions};
use super::{BandData, EnvelopeSet};
use crate::error::HostError;
use crate::pai::{curve_name, rotor_of_curve};
use crate::uq::output::UqDoc;

/// One row of `bounds.csv` as the envelope reads it (the columns it needs;
/// the file has more, see [`crate::uq::output::bounds_csv`]).
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct BoundsRow {
    /// `r_h` or `r_l`.
    pub rotor: String,
    /// Angle-sample index within the rotor (0, 1, 2, … in file order);
    /// absent in files without the column.
    #[serde(default)]
    pub sample: Option<u64>,
    /// Sector index.
    pub origin: usize,
    /// Polar angle α \[rad\].
    pub alpha: f64,
    /// Lower bound ρ_lo [rad/s, scaled plane].
    pub rho_lo: f64,
    /// Upper bound ρ_hi.
    pub rho_hi: f64,
    /// `1` where a stable solution exists at this angle sample, `0` where
    /// none does (bounds over stable solutions); absent in older files
    /// (then 1).
    #[serde(default)]
    pub stable: Option<u8>,
}

/// Bound samples per (rotor name, sector index): (α, ρ_lo, ρ_hi) in file
/// order.
pub type BoundsByPart = BTreeMap<(String, usize), Vec<[f64; 3]>>;

/// The `stable` column per (rotor name, sector index), in file order.
pub type StableByPart = BTreeMap<(String, usize), Vec<bool>>;

/// [`read_bounds_csv`], also returning the `stable` column (`true` where
/// absent).
pub fn read_bounds_csv_stable(text: &str) -> Result<(BoundsByPart, StableByPart), String> {
    let rows = read_bounds_csv(text)?;
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(true)
        .from_reader(text.as_bytes());
    let mut st = StableByPart::new();
    for (i, row) in reader.deserialize::<BoundsRow>().enumerate() {
        let row = row.map_err(|e| format!("bounds.csv line {}: {e}", i + 2))?;
        st.entry((row.rotor, row.origin))
            .or_default()
            .push(row.stable.is_none_or(|v| v != 0));
    }
    Ok((rows, st))
}

/// The rows of a `bounds.csv` text per (rotor name, sector), each as
/// (α, ρ_lo, ρ_hi) in file order. The angle samples of each rotor must be
/// numbered 0, 1, 2, … in file order: a gap is a missing row.
pub fn read_bounds_csv(text: &str) -> Result<BoundsByPart, String> {
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(true)
        .from_reader(text.as_bytes());
    let mut next_sample: BTreeMap<String, u64> = BTreeMap::new();
    let mut rows = BoundsByPart::new();
    for (i, row) in reader.deserialize::<BoundsRow>().enumerate() {
        // Header is line 1.
        let line = i + 2;
        let row = row.map_err(|e| format!("bounds.csv line {line}: {e}"))?;
        if let Some(got) = row.sample {
            let want = next_sample.entry(row.rotor.clone()).or_insert(0);
            if got != *want {
                return Err(format!(
                    "bounds.csv line {line}: {} sample {got}, expected {want} (a row is missing or out of order)",
                    row.rotor
                ));
            }
            *want += 1;
        }
        rows.entry((row.rotor, row.origin))
            .or_default()
            .push([row.alpha, row.rho_lo, row.rho_hi]);
    }
    if rows.is_empty() && reader.headers().map_or(true, |h| h.is_empty()) {
        return Err("bounds.csv is empty".into());
    }
    Ok(rows)
}

/// Envelopes from the output directory of any `dualrub uq` run:
/// `DIR/bounds.csv` (columns `rotor, origin, alpha, rho_lo, rho_hi` and
/// optionally `sample`, per angle sample: `read_bounds_csv`) and
/// `DIR/uq.json` ([`UqDoc`]: per rotor `r0` (per sector `r0_origins`), `a_scale`, `omega0` of the
/// layouts; the nominal `parameters` and the `uncertain` list). The rub
/// envelope per rotor is the surrogate bounds (sectors closed at α_end, one
/// uniform step past the last sample: `pai_sector`), widened by the
/// verified guard band (`guard_band_rho` of uq.json) and without the angle
/// samples whose `stable` is false (`rub_sectors`); the healthy band is
/// rebuilt from the interval model as for `--case` ([`healthy_band_at_levels`]).
///
/// As [`super::from_uq_result`]: each rub band's guard band (format v2) is
/// `guard_band_rho` / A of its rotor, and with the HP rotor the predicted
/// rub-indicator table is `DIR/indicator.csv` when uq.json has an
/// `indicator` object ([`crate::uq::indicator::read_csv`]); an older run
/// without it gives no table.
pub fn from_uq_dir(dir: &Path, opts: &UqEnvelopeOptions) -> Result<EnvelopeSet, HostError> {
    let read = |name: &str| read_in(dir, name);
    let bad = |message: String| bad_in(dir, message);
    let (doc, rows, stable) = read_run(dir)?;
    // The interval model, for the healthy band.
    let mut params = dualrub_core::RotorParams::REFERENCE;
    for (k, v) in &doc.parameters {
        let field = Field::from_name(k).ok_or_else(|| bad(format!("unknown parameter `{k}`")))?;
        *params.get_mut(field) = *v;
    }
    let vars = doc
        .uncertain
        .iter()
        .map(|u| {
            let field = Field::from_name(u.name)
                .ok_or_else(|| bad(format!("unknown uncertain parameter `{}`", u.name)))?;
            crate::uq::Uncertain::new(field, u.beta)
        })
        .collect::<Result<Vec<_>, _>>()?;
    let space = crate::uq::IntervalModel::new(params, vars)?;
    let mut bands = Vec::new();
    let mut guards = Vec::new();
    for &rotor in &opts.rotors {
        let name = curve_name(rotor);
        let layout = layout_of(&doc, rotor).map_err(&bad)?;
        let (r0, a_scale) = (layout.r0, layout.a_scale);
        bands.push(rub_band(&doc, &rows, &stable, rotor).map_err(&bad)?);
        let mut levels = vec![r0];
        for &v in &layout.r0_origins {
            if !levels.contains(&v) {
                levels.push(v);
            }
        }
        bands.push(healthy_band_at_levels(
            &space,
            rotor,
            &levels,
            a_scale,
            opts.samples,
        )?);
        if let Some(g) = doc.guard_band_rho.as_ref().and_then(|g| g.get(name)) {
            guards.push((rotor, g / a_scale));
        }
    }
    let mut set = EnvelopeSet::new(opts.precision, bands)?;
    for (rotor, metres) in guards {
        set.set_guard_band(BandId::new(rotor, Kind::Rub), metres)
            .map_err(|e| bad(format!("uq.json guard_band_rho: {e}")))?;
    }
    if doc.indicator.is_some() && opts.rotors.contains(&Rotor::Hp) {
        let file = crate::uq::indicator::FILE;
        let (edges, lo, hi) = crate::uq::indicator::read_csv(&read(file)?).map_err(bad)?;
        let table =
            super::spectrum::table_of_cells(&edges, &lo, &hi, super::DEFAULT_INDICATOR_THRESHOLD);
        set.set_indicator(table)
            .map_err(|e| bad(format!("{file}: {e}")))?;
    }
    Ok(set)
}

/// The layout of `rotor` in a run's `uq.json`.
fn layout_of(doc: &UqDoc, rotor: Rotor) -> Result<&crate::uq::output::LayoutDoc, String> {
    doc.layouts
        .iter()
        .find(|l| rotor_of_curve(l.rotor) == Some(rotor))
        .ok_or_else(|| format!("uq.json has no layout for {}", curve_name(rotor)))
}

/// The rub band of `rotor` from a run's documents: one part per origin
/// (`omega0`, its `r0_origins` height), the angle samples and bounds of
/// `bounds.csv`, widened by the guard band, unstable samples left out
/// ([`part_sectors`], as [`super::band_from_uq`] does in memory).
fn rub_band(
    doc: &UqDoc,
    rows: &BoundsByPart,
    stable: &StableByPart,
    rotor: Rotor,
) -> Result<BandData, String> {
    let name = curve_name(rotor);
    let layout = layout_of(doc, rotor)?;
    let (r0, a_scale) = (layout.r0, layout.a_scale);
    let level = layout.r0_origins.iter().all(|&v| v == r0);
    let mut sectors = Vec::new();
    for (k, &w0) in layout.omega0.iter().enumerate() {
        let part = rows
            .get(&(name.to_string(), k))
            .ok_or_else(|| format!("bounds.csv has no samples of {name} sector {k}"))?;
        let alpha: Vec<f64> = part.iter().map(|r| r[0]).collect();
        let end = match alpha.as_slice() {
            [.., a, b] => 2.0 * b - a,
            _ => return Err(format!("{name} sector {k}: fewer than 2 samples")),
        };
        let guard = doc
            .guard_band_rho
            .as_ref()
            .and_then(|g| g.get(name))
            .copied()
            .unwrap_or(0.0);
        let lo: Vec<f64> = part.iter().map(|r| r[1]).collect();
        let hi: Vec<f64> = part.iter().map(|r| r[2]).collect();
        let r0k = layout.r0_origins.get(k).copied().unwrap_or(r0);
        sectors.extend(part_sectors(
            (w0, r0k, a_scale),
            &alpha,
            (&lo, &hi),
            end,
            stable.get(&(name.to_string(), k)).map(|v| v.as_slice()),
            guard,
            level,
        ));
    }
    Ok(BandData {
        id: BandId::new(rotor, Kind::Rub),
        sectors,
    })
}

/// The rub band of `rotor` from the output directory of a `dualrub uq` run
/// (`DIR/uq.json` and `DIR/bounds.csv`), as [`from_uq_dir`] builds it,
/// without the healthy band.
pub fn rub_band_from_uq_dir(dir: &Path, rotor: Rotor) -> Result<BandData, HostError> {
    let (doc, rows, stable) = read_run(dir)?;
    rub_band(&doc, &rows, &stable, rotor).map_err(|m| bad_in(dir, m))
}

/// File `name` of the run directory `dir` (size-capped).
fn read_in(dir: &Path, name: &str) -> Result<String, HostError> {
    crate::input::read_text_capped(&dir.join(name), crate::input::UQ_TEXT_MAX_BYTES)
}

/// An envelope-build error about the run in `dir`.
fn bad_in(dir: &Path, message: String) -> HostError {
    HostError::EnvelopeBuild {
        message: format!("UQ run in `{}`: {message}", dir.display()),
    }
}

/// A run directory's `uq.json` and `bounds.csv` (bounds and stable flags
/// per part).
fn read_run(dir: &Path) -> Result<(UqDoc, BoundsByPart, StableByPart), HostError> {
    let doc: UqDoc = serde_json::from_str(&read_in(dir, "uq.json")?)
        .map_err(|e| bad_in(dir, format!("uq.json: {e}")))?;
    let (rows, stable) =
        read_bounds_csv_stable(&read_in(dir, "bounds.csv")?).map_err(|m| bad_in(dir, m))?;
    Ok((doc, rows, stable))
}

#[cfg(test)]
mod tests {
    use super::*;

    const HEADER: &str =
        "rotor,sample,origin,omega0,alpha,rho_lo,rho_hi,omega_lo,r_lo,omega_hi,r_hi,rho_nominal\n";

    #[test]
    fn bounds_rows_are_read_by_header_name() {
        let text = format!(
            "{HEADER}r_h,0,0,0e0,1.5e0,2e0,3e0,0,0,0,0,0\nr_h,1,0,0e0,1.25e0,2.5e0,3.5e0,0,0,0,0,0\nr_l,0,1,9e2,-1e0,1e0,4e0,0,0,0,0,0\n"
        );
        let rows = read_bounds_csv(&text).unwrap();
        assert_eq!(
            rows[&("r_h".to_string(), 0)],
            vec![[1.5, 2.0, 3.0], [1.25, 2.5, 3.5]]
        );
        assert_eq!(rows[&("r_l".to_string(), 1)], vec![[-1.0, 1.0, 4.0]]);
        // Columns in another order, without `sample` (older files).
        let rows = read_bounds_csv("alpha,rho_hi,rho_lo,origin,rotor\n0.5,2,1,3,r_l\n").unwrap();
        assert_eq!(rows[&("r_l".to_string(), 3)], vec![[0.5, 1.0, 2.0]]);
    }

    #[test]
    fn bounds_errors_name_line_and_problem() {
        let gap = format!("{HEADER}r_h,0,0,0,1,2,3,0,0,0,0,0\nr_h,2,0,0,1,2,3,0,0,0,0,0\n");
        let e = read_bounds_csv(&gap).unwrap_err();
        assert!(
            e.contains("line 3") && e.contains("a row is missing"),
            "{e}"
        );
        let e = read_bounds_csv(&format!("{HEADER}r_h,0,0,0,x,2,3,0,0,0,0,0\n")).unwrap_err();
        assert!(e.contains("line 2"), "{e}");
        let e = read_bounds_csv("rotor,origin\nr_h,0\n").unwrap_err();
        assert!(e.contains("alpha"), "{e}");
        assert!(read_bounds_csv("").unwrap_err().contains("empty"));
    }
}
