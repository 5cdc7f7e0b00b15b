//! The interval scanning method (ISM): m evenly spaced samples per
//! variable (γ = −1 + 2k/(m−1)), the tensor grid for n > 1, and the envelope
//! (min/max of ρ over the samples) at every angle sample; the error ratio η
//! of surrogate bounds against it (paper Eq. 53).
//!
//! **Stable solutions.** An ISM run over the nominal of a surrogate run
//! whose bounds are over stable solutions (the default of `uq` and `ism`)
//! is over stable solutions too ([`over_stable`]), so that η compares like
//! with like: every sample's path is assessed as the surrogate's
//! collocation samples are ([`super::stable::unstable_stretches`]), and the
//! angle samples inside its unstable stretches (placed in the layout by
//! [`super::stable::intervals`], the rule of the surrogate's bounds) are
//! left out of the envelope. An angle sample that no ISM sample is stable
//! at has no envelope there (±∞) and no η.
//!
//! Large grids run with a [`Checkpoint`]: every finished sample is appended
//! (its curve, not its 16 000 radii: ~6 KB) and made durable before it
//! counts; a rerun reads the file back, recomputes ρ of the stored curves
//! (cheap) and computes only the samples that have no record.

use std::collections::HashSet;
use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

use rayon::prelude::*;

use super::checkpoint::{Checkpoint, Record};
use super::{sample_curve, sample_rho_assessed, Bounds, IntervalModel, Nominal, SampleResult};
use crate::continuation::SweepSettings;
use crate::error::HostError;
use crate::pai::Curve;

/// Default samples per variable (the paper's 21).
pub const DEFAULT_SAMPLES: usize = 21;

/// γ of grid sample `index` (first variable fastest).
pub fn gamma_of(mut index: usize, n: usize, m: usize) -> Vec<f64> {
    let mut g = vec![0.0; n];
    for v in g.iter_mut() {
        let k = index % m;
        index /= m;
        *v = if m == 1 {
            0.0
        } else {
            -1.0 + 2.0 * k as f64 / (m - 1) as f64
        };
    }
    g
}

/// Whether an ISM run over `nom` is over stable solutions only: exactly
/// when `nom` is the nominal of a surrogate run whose bounds were asked
/// over stable solutions ([`super::UqSettings::include_unstable`] false,
/// which assesses the nominal path: [`Nominal::unstable`]). This is the one
/// place that decides it for [`run_ism`], [`run_key`] and
/// [`sample_record`] (and so for `dualrub ism` and the Python package's
/// `ism` wrappers, which pass their `include_unstable` to the surrogate
/// run): the ISM envelope and the bounds it is compared with (η) are over
/// the same solutions.
pub fn over_stable(nom: &Nominal) -> bool {
    nom.unstable.is_some()
}

/// `"stable"` or `"all"`: what an ISM run over `nom` is over
/// ([`over_stable`]; `ism.json` key `envelope_over`).
pub fn envelope_over(nom: &Nominal) -> &'static str {
    if over_stable(nom) {
        "stable"
    } else {
        "all"
    }
}

/// Running min/max of ρ over samples, both rotors.
#[derive(Debug, Clone, PartialEq)]
pub struct Envelope {
    /// Minimum ρ per angle sample, r_h then r_l (+∞ where no sample was
    /// added).
    pub lo: [Vec<f64>; 2],
    /// Maximum ρ per angle sample, r_h then r_l (−∞ where no sample was
    /// added).
    pub hi: [Vec<f64>; 2],
    /// Samples added.
    pub count: usize,
    /// Per rotor: sample points left out as unstable ([`Envelope::add_stable`]).
    pub excluded: [usize; 2],
    /// Per rotor, per angle sample: samples left out there as unstable
    /// (`count` minus this many are in the envelope there).
    pub unstable_at: [Vec<u32>; 2],
}

impl Envelope {
    /// Empty envelope for layouts of `len_h` and `len_l` samples.
    pub fn new(len_h: usize, len_l: usize) -> Self {
        Envelope {
            lo: [vec![f64::INFINITY; len_h], vec![f64::INFINITY; len_l]],
            hi: [
                vec![f64::NEG_INFINITY; len_h],
                vec![f64::NEG_INFINITY; len_l],
            ],
            count: 0,
            excluded: [0; 2],
            unstable_at: [vec![0; len_h], vec![0; len_l]],
        }
    }

    /// Adds one sample's radii.
    pub fn add(&mut self, rho: &[Vec<f64>; 2]) {
        self.add_stable(rho, &[None, None]);
    }

    /// Adds one sample's radii except where `unstable[r][j]` is set (the
    /// sample is unstable at angle sample j of rotor r; `None`: stable
    /// everywhere).
    pub fn add_stable(&mut self, rho: &[Vec<f64>; 2], unstable: &[Option<Vec<bool>>; 2]) {
        for r in 0..2 {
            for (j, &v) in rho[r].iter().enumerate() {
                if unstable[r].as_ref().is_some_and(|u| u[j]) {
                    self.excluded[r] += 1;
                    self.unstable_at[r][j] += 1;
                    continue;
                }
                self.lo[r][j] = self.lo[r][j].min(v);
                self.hi[r][j] = self.hi[r][j].max(v);
            }
        }
        self.count += 1;
    }

    /// Per rotor: angle samples without any sample in the envelope (with
    /// [`Envelope::add_stable`]: no stable ISM sample there).
    pub fn empty_angles(&self) -> [usize; 2] {
        [0, 1].map(|r| {
            self.lo[r]
                .iter()
                .zip(&self.hi[r])
                .filter(|(l, h)| l > h)
                .count()
        })
    }

    /// As [`Bounds`] of rotor `r`.
    pub fn bounds(&self, r: usize) -> Bounds {
        Bounds {
            rho_lo: self.lo[r].clone(),
            rho_hi: self.hi[r].clone(),
        }
    }
}

/// Settings of an ISM run.
#[derive(Debug, Clone)]
pub struct IsmSettings {
    /// Samples per variable m ≥ 2.
    pub samples: usize,
    /// Checkpoint file (resumable run); `None`: in memory only.
    pub checkpoint: Option<PathBuf>,
    /// Stop after computing this many new samples (a staged run; the
    /// result is then incomplete). `None`: run to the end.
    pub max_new: Option<usize>,
}

impl Default for IsmSettings {
    fn default() -> Self {
        IsmSettings {
            samples: DEFAULT_SAMPLES,
            checkpoint: None,
            max_new: None,
        }
    }
}

/// A kept sample (for overlay plots).
#[derive(Debug, Clone)]
pub struct KeptSample {
    /// Its γ.
    pub gamma: Vec<f64>,
    /// Its radii, r_h then r_l.
    pub rho: [Vec<f64>; 2],
    /// Per rotor: the angle samples where it is unstable (left out of the
    /// envelope); `None`: none (or over all solutions).
    pub unstable: [Option<Vec<bool>>; 2],
}

/// The result of [`run_ism`].
#[derive(Debug, Clone)]
pub struct IsmResult {
    /// Samples per variable.
    pub samples: usize,
    /// Grid size m^n.
    pub total: usize,
    /// Envelope over the samples done (all of them when `complete`).
    pub envelope: Envelope,
    /// Samples computed by this run.
    pub computed: usize,
    /// Samples read back from the checkpoint.
    pub resumed: usize,
    /// Every grid sample is in the envelope.
    pub complete: bool,
    /// The samples whose every γ_i is −1, 0 or 1 (all of them for n = 1).
    pub kept: Vec<KeptSample>,
    /// Union of the samples' rub bands (ω_min, ω_max), merged.
    pub rub_bands: Vec<(f64, f64)>,
    /// The envelope is over stable solutions ([`over_stable`]).
    pub over_stable: bool,
    /// Samples with an unstable stretch whose change points could not be
    /// placed in a layout ([`super::stable::intervals`]): all their points
    /// are in the envelope (as the surrogate's rule counts such a sample
    /// stable everywhere).
    pub unplaced: usize,
    /// Wall time \[s\].
    pub elapsed_s: f64,
}

/// The checkpoint key of a run: everything that determines its samples
/// (including [`over_stable`]).
pub fn run_key(space: &IntervalModel, nom: &Nominal, sweep: &SweepSettings, m: usize) -> String {
    let vars: Vec<(String, f64)> = space
        .vars
        .iter()
        .map(|u| (u.field.name().to_string(), u.beta))
        .collect();
    let params: Vec<(String, f64)> = dualrub_core::Field::ALL
        .iter()
        .map(|&f| (f.name().to_string(), space.nominal.get(f)))
        .collect();
    let origins: Vec<Vec<f64>> = nom
        .layouts
        .iter()
        .map(|l| l.parts.iter().map(|p| p.omega0).collect())
        .collect();
    let lay: Vec<(f64, f64, usize)> = nom
        .layouts
        .iter()
        .map(|l| (l.a_scale, l.r0, l.len()))
        .collect();
    let mut key = serde_json::json!({
        "kind": "ism",
        "samples_per_variable": m,
        "variables": vars,
        "nominal": params,
        "origins": origins,
        "layouts": lay,
        "sweep": format!("{sweep:?}"),
        "shared_linear": nom.shared_linear.is_some(),
    });
    // Over stable solutions the records carry the samples' unstable
    // stretches; the key of a run over all solutions is the one of the
    // runs before stability was assessed (their checkpoints resume).
    if over_stable(nom) {
        key["bounds_over"] = "stable".into();
    }
    key.to_string()
}

/// The checkpoint payload of a sample: its rub bands and its curve
/// ([`Curve::encode`]; the linear part is left out when `shared`).
/// [`decode_sample`] inverts it exactly.
///
/// With the sample's unstable stretches ([`SampleResult::unstable`]) the
/// first number is −(1 + bands) and the bands are followed by the stretch
/// count and each stretch's two points (ω1, r_l, r_h); without them the
/// layout is the original one (first number = bands), which checkpoints of
/// ISM runs keep.
pub fn encode(res: &SampleResult, shared: bool) -> Vec<f64> {
    let nb = res.rub_bands.len() as f64;
    let mut v = vec![if res.unstable.is_some() {
        -(1.0 + nb)
    } else {
        nb
    }];
    for b in &res.rub_bands {
        v.extend([b.0, b.1]);
    }
    if let Some(st) = &res.unstable {
        v.push(st.len() as f64);
        for s in st {
            v.extend([s.from.0, s.from.1, s.from.2, s.to.0, s.to.1, s.to.2]);
        }
    }
    v.extend(res.curve.encode(shared));
    v
}

fn decode(nom: &Nominal, payload: &[f64]) -> Result<SampleResult, HostError> {
    let s = decode_sample(nom, payload)?;
    let unstable = s.unstable;
    sample_curve(nom, s.curve, s.rub_bands).map(|r| SampleResult { unstable, ..r })
}

/// Inverse of [`encode`]: the sample's curve and rub bands, ρ left empty
/// (see [`sample_curve`]).
pub fn decode_sample(nom: &Nominal, payload: &[f64]) -> Result<SampleResult, HostError> {
    let malformed = || HostError::Pai {
        message: "malformed checkpoint record".into(),
    };
    let first = payload.first().copied().unwrap_or(f64::NAN);
    if first.is_nan() {
        return Err(malformed());
    }
    let with_stability = first < 0.0;
    let nb = if with_stability { -first - 1.0 } else { first };
    if !(0.0..=1e6).contains(&nb) || payload.len() < 1 + 2 * nb as usize {
        return Err(malformed());
    }
    let nb = nb as usize;
    let bands = (0..nb)
        .map(|i| (payload[1 + 2 * i], payload[2 + 2 * i]))
        .collect();
    let mut at = 1 + 2 * nb;
    let unstable = if with_stability {
        let ns = payload.get(at).copied().unwrap_or(f64::NAN);
        if !(0.0..=1e6).contains(&ns) || payload.len() < at + 1 + 6 * ns as usize {
            return Err(malformed());
        }
        let ns = ns as usize;
        let p = &payload[at + 1..at + 1 + 6 * ns];
        at += 1 + 6 * ns;
        Some(
            p.chunks_exact(6)
                .map(|c| super::stable::Stretch {
                    from: (c[0], c[1], c[2]),
                    to: (c[3], c[4], c[5]),
                })
                .collect(),
        )
    } else {
        None
    };
    let curve = Curve::decode(&payload[at..], nom.shared_linear.as_ref())?;
    Ok(SampleResult {
        rho: [Vec::new(), Vec::new()],
        rub_bands: bands,
        curve,
        unstable,
        indicator: Vec::new(),
    })
}

/// Computes grid sample `index` of an ISM run with `m` samples per variable
/// and returns it as the checkpoint record [`run_ism`] would append. This is
/// the unit of work for running the grid elsewhere (another process or
/// machine, e.g. the Python package's Dask driver): records appended to the
/// run's checkpoint (key [`run_key`]) count as done for [`run_ism`]. Over
/// stable solutions ([`over_stable`]) the record carries the sample's
/// unstable stretches.
pub fn sample_record(
    space: &IntervalModel,
    nom: &Nominal,
    sweep: &SweepSettings,
    m: usize,
    index: usize,
) -> Result<Record, HostError> {
    let g = gamma_of(index, space.dim(), m);
    let res = sample_rho_assessed(space, nom, sweep, &g, over_stable(nom))?;
    Ok(Record {
        index: index as u64,
        payload: encode(&res, nom.shared_linear.is_some()),
    })
}

fn keep(gamma: &[f64]) -> bool {
    gamma.iter().all(|g| *g == -1.0 || *g == 0.0 || *g == 1.0)
}

/// The grid size m^n, or an error if it exceeds 10^7 samples (checked
/// before any work).
pub fn grid_total(m: usize, n: usize) -> Result<usize, HostError> {
    u32::try_from(n)
        .ok()
        .and_then(|n| m.checked_pow(n))
        .filter(|t| *t <= 10_000_000)
        .ok_or_else(|| HostError::InvalidOption {
            option: "--samples",
            message: format!("{m}^{n} samples is too many (at most 10^7)"),
        })
}

/// Runs the ISM grid (resuming from the checkpoint when given), over
/// stable solutions when [`over_stable`]`(nom)` (module docs).
/// `progress(done, total)` counts resumed and new samples.
pub fn run_ism(
    space: &IntervalModel,
    nom: &Nominal,
    sweep: &SweepSettings,
    settings: &IsmSettings,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<IsmResult, HostError> {
    let t0 = Instant::now();
    let m = settings.samples;
    if !(2..=1001).contains(&m) {
        return Err(HostError::InvalidOption {
            option: "--samples",
            message: format!("samples per variable must be in 2..=1001, got {m}"),
        });
    }
    let n = space.dim();
    let total = grid_total(m, n)?;
    let shared = nom.shared_linear.is_some();
    let stable = over_stable(nom);
    let state = Mutex::new((
        Envelope::new(nom.layouts[0].len(), nom.layouts[1].len()),
        Vec::<KeptSample>::new(),
        Vec::<(f64, f64)>::new(),
        0usize,
    ));
    let absorb = |idx: usize, res: &SampleResult| -> Result<(), HostError> {
        let (unstable, unplaced) = if stable {
            unstable_angles(nom, res).ok_or_else(|| HostError::Pai {
                message: format!(
                    "ISM sample {idx} has no stability verdicts (an ISM over stable solutions \
                     needs them)"
                ),
            })?
        } else {
            ([None, None], false)
        };
        if let Ok(mut st) = state.lock() {
            st.0.add_stable(&res.rho, &unstable);
            st.3 += usize::from(unplaced);
            let g = gamma_of(idx, n, m);
            if n == 1 || keep(&g) {
                st.1.push(KeptSample {
                    gamma: g,
                    rho: res.rho.clone(),
                    unstable: unstable.clone(),
                });
            }
            st.2.extend(res.rub_bands.iter().copied());
        }
        Ok(())
    };
    let (ckpt, records) = match &settings.checkpoint {
        Some(p) => {
            let (c, r) = Checkpoint::open(p, &run_key(space, nom, sweep, m))?;
            (Some(c), r)
        }
        None => (None, Vec::new()),
    };
    let mut done: HashSet<usize> = HashSet::new();
    for r in &records {
        let i = r.index as usize;
        if i >= total {
            return Err(HostError::Checkpoint {
                path: settings.checkpoint.clone().unwrap_or_default(),
                message: format!("sample index {i} outside the grid of {total}"),
            });
        }
        done.insert(i);
    }
    let counter = AtomicUsize::new(0);
    let resumed = records.len();
    records
        .par_iter()
        .try_for_each(|r| -> Result<(), HostError> {
            let res = decode(nom, &r.payload).map_err(|e| HostError::Checkpoint {
                path: settings.checkpoint.clone().unwrap_or_default(),
                message: format!("record of sample {}: {e}", r.index),
            })?;
            absorb(r.index as usize, &res).map_err(|e| HostError::Checkpoint {
                path: settings.checkpoint.clone().unwrap_or_default(),
                message: e.to_string(),
            })?;
            progress(counter.fetch_add(1, Ordering::Relaxed) + 1, total);
            Ok(())
        })?;
    drop(records);
    let mut todo: Vec<usize> = (0..total).filter(|i| !done.contains(i)).collect();
    if let Some(k) = settings.max_new {
        todo.truncate(k);
    }
    let computed = AtomicUsize::new(0);
    todo.par_iter()
        .try_for_each(|&idx| -> Result<(), HostError> {
            let g = gamma_of(idx, n, m);
            let res = sample_rho_assessed(space, nom, sweep, &g, stable)?;
            if let Some(c) = &ckpt {
                c.append(&Record {
                    index: idx as u64,
                    payload: encode(&res, shared),
                })?;
            }
            absorb(idx, &res)?;
            computed.fetch_add(1, Ordering::Relaxed);
            progress(counter.fetch_add(1, Ordering::Relaxed) + 1, total);
            Ok(())
        })?;
    let (envelope, mut kept, bands, unplaced) = state.into_inner().map_err(|_| HostError::Pai {
        message: "a worker panicked".into(),
    })?;
    kept.sort_by(|a, b| {
        a.gamma
            .iter()
            .rev()
            .partial_cmp(b.gamma.iter().rev())
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    let complete = envelope.count == total;
    Ok(IsmResult {
        samples: m,
        total,
        envelope,
        computed: computed.into_inner(),
        resumed,
        complete,
        kept,
        rub_bands: merge_bands(bands),
        over_stable: stable,
        unplaced,
        elapsed_s: t0.elapsed().as_secs_f64(),
    })
}

/// Per rotor, the angle samples where sample `res` is unstable (`None`:
/// stable everywhere), and whether a change point could not be placed (then
/// that rotor's mask is `None`); `None` if the sample was not assessed.
fn unstable_angles(nom: &Nominal, res: &SampleResult) -> Option<([Option<Vec<bool>>; 2], bool)> {
    let st = res.unstable.as_ref()?;
    if st.is_empty() {
        return Some(([None, None], false));
    }
    let mut unplaced = false;
    let mask = [0, 1].map(|k| {
        let l = &nom.layouts[k];
        match super::stable::intervals(l, k, st, &res.rho[k]) {
            Some(iv) => Some(super::stable::unstable_samples(l, &iv)),
            None => {
                unplaced = true;
                None
            }
        }
    });
    Some((mask, unplaced))
}

/// Merges overlapping (ω_min, ω_max) intervals.
pub fn merge_bands(mut b: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
    b.sort_by(|x, y| x.0.total_cmp(&y.0));
    let mut out: Vec<(f64, f64)> = Vec::new();
    for (a, e) in b {
        match out.last_mut() {
            Some(l) if a <= l.1 => l.1 = l.1.max(e),
            _ => out.push((a, e)),
        }
    }
    out
}

/// η of surrogate bounds against an ISM envelope (Eq. 53), the
/// stability-boundary angle samples left out and checked by containment
/// (module docs).
#[path = "ism_eta.rs"]
mod eta_impl;
pub use eta_impl::*;
