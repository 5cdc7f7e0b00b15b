//! The nominal response as the workers need it, shipped from the client
//! as bytes (`nominal_bytes`) instead of every worker process sweeping the
//! nominal itself: its PAI layouts, the shared linear response's knots and
//! the nominal curve. A sample's sweep, curve and ρ use nothing else of the
//! nominal ([`dualrub::uq::sample_sweep_assessed`], [`dualrub::uq::sample_curve`],
//! [`ism::run_key`]), and every part round-trips exactly (plain f64 bits;
//! [`LinearResponse::from_points`] of [`LinearResponse::points`] and
//! [`Curve::decode`] of [`Curve::encode`] are exact), so a worker's
//! samples are bit for bit those of the client's nominal; the run key the
//! workers return, checked by the client, covers the layouts.

use std::hash::{Hash, Hasher};

use dualrub::continuation::{Branch, SweepStats, Termination};
use dualrub::core::envelope::Rotor as PaiRotor;
use dualrub::pai::{Curve, LinearResponse, PaiLayout, PartLayout};

use super::*;
use crate::surrogate::{load_space, Prepared};

/// Format tag of the bytes (first f64).
const TAG: f64 = 0x5d0a_0003 as f64;

fn rotor_code(r: PaiRotor) -> f64 {
    match r {
        PaiRotor::Lp => 0.0,
        PaiRotor::Hp => 1.0,
    }
}

/// The flat encoding: TAG, per layout (r_h then r_l) [rotor, a_scale, r0,
/// parts, per part (ω0, α_start, α_end, N_k, offset, above, r0_k)], then the
/// shared linear knots [count, (ω, r_h, r_l)…] (count 0: none), then the
/// nominal path's unstable stretches [0: not assessed, else 1 + count,
/// (ω1, r_l, r_h) of both ends…] (they decide whether the workers' ISM
/// samples are over stable solutions, `ism::over_stable`), then the
/// nominal curve ([`Curve::encode`], without the linear part when shared).
pub(crate) fn encode(nom: &Nominal) -> Vec<u8> {
    let mut v = vec![TAG];
    for l in &nom.layouts {
        v.extend([rotor_code(l.rotor), l.a_scale, l.r0, l.parts.len() as f64]);
        for p in &l.parts {
            v.extend([
                p.omega0,
                p.alpha_start,
                p.alpha_end,
                p.samples as f64,
                p.offset as f64,
                if p.above { 1.0 } else { 0.0 },
                p.r0,
            ]);
        }
    }
    match &nom.shared_linear {
        Some(lin) => {
            let pts = lin.points();
            v.push(pts.len() as f64);
            for (w, h, l) in pts {
                v.extend([w, h, l]);
            }
        }
        None => v.push(0.0),
    }
    match &nom.unstable {
        Some(st) => {
            v.push(1.0 + st.len() as f64);
            for s in st {
                v.extend([s.from.0, s.from.1, s.from.2, s.to.0, s.to.1, s.to.2]);
            }
        }
        None => v.push(0.0),
    }
    v.extend(nom.curve.encode(nom.shared_linear.is_some()));
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

fn malformed() -> HostError {
    HostError::Pai {
        message: "malformed nominal bytes (client and worker on different dualrub versions?)"
            .into(),
    }
}

/// Reads f64s off the front of the flat encoding.
struct Reader<'a>(&'a [f64]);

impl Reader<'_> {
    fn take(&mut self, n: usize) -> Result<&[f64], HostError> {
        if self.0.len() < n {
            return Err(malformed());
        }
        let (a, b) = self.0.split_at(n);
        self.0 = b;
        Ok(a)
    }

    fn one(&mut self) -> Result<f64, HostError> {
        Ok(self.take(1)?[0])
    }

    fn count(&mut self) -> Result<usize, HostError> {
        let x = self.one()?;
        if !(x >= 0.0 && x.fract() == 0.0 && x < 1e9) {
            return Err(malformed());
        }
        Ok(x as usize)
    }
}

fn layout(r: &mut Reader<'_>) -> Result<PaiLayout, HostError> {
    let code = r.one()?;
    let rotor = if code == rotor_code(PaiRotor::Lp) {
        PaiRotor::Lp
    } else if code == rotor_code(PaiRotor::Hp) {
        PaiRotor::Hp
    } else {
        return Err(malformed());
    };
    let (a_scale, r0) = (r.one()?, r.one()?);
    let n = r.count()?;
    let mut parts = Vec::with_capacity(n.min(1024));
    for _ in 0..n {
        let p = r.take(7)?;
        let (alpha_start, alpha_end) = (p[1], p[2]);
        let mut c = Reader(&p[3..5]);
        parts.push(PartLayout {
            omega0: p[0],
            alpha_start,
            alpha_end,
            samples: c.count()?,
            offset: c.count()?,
            above: p[5] != 0.0,
            r0: p[6],
        });
    }
    Ok(PaiLayout {
        rotor,
        a_scale,
        r0,
        parts,
    })
}

/// The worker's nominal from [`encode`]d bytes: model (from the interval
/// model's nominal parameters), layouts, shared linear response and curve
/// as the client's; no branch (the samples do not use it) and no nominal ρ.
fn decode(space: &IntervalModel, bytes: &[u8]) -> Result<Nominal, HostError> {
    if !bytes.len().is_multiple_of(8) {
        return Err(malformed());
    }
    let v: Vec<f64> = bytes
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes([c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]]))
        .collect();
    let mut r = Reader(&v);
    if r.one()? != TAG {
        return Err(malformed());
    }
    let layouts = [layout(&mut r)?, layout(&mut r)?];
    let nk = r.count()?;
    let shared_linear = if nk == 0 {
        None
    } else {
        let k = r.take(nk.checked_mul(3).ok_or_else(malformed)?)?;
        let pts = k.chunks_exact(3).map(|p| (p[0], p[1], p[2])).collect();
        Some(Arc::new(LinearResponse::from_points(pts)?))
    };
    let unstable = match r.count()? {
        0 => None,
        n => {
            let k = r.take((n - 1).checked_mul(6).ok_or_else(malformed)?)?;
            Some(
                k.chunks_exact(6)
                    .map(|c| dualrub::uq::stable::Stretch {
                        from: (c[0], c[1], c[2]),
                        to: (c[3], c[4], c[5]),
                    })
                    .collect(),
            )
        }
    };
    let curve = Curve::decode(r.0, shared_linear.as_ref())?;
    let model = RotorModel::new(space.nominal).map_err(HostError::InvalidParams)?;
    Ok(Nominal {
        model,
        branch: Branch {
            points: Vec::new(),
            folds: Vec::new(),
            rub_bands: Vec::new(),
            termination: Termination::EndReached,
            stats: SweepStats::default(),
        },
        curve,
        layouts,
        rho: [Vec::new(), Vec::new()],
        rho_solve: [Vec::new(), Vec::new()],
        solve_residual: [0.0; 2],
        solve_unsolved: [0; 2],
        unstable,
        stability_seeds: None,
        shared_linear,
        origins_note: String::new(),
    })
}

/// Per-process cache of the worker nominals (a Dask worker decodes the
/// bytes once per run, not once per task).
static SHIPPED: Mutex<Option<HashMap<String, Prepared>>> = Mutex::new(None);

/// The worker's (interval model, settings, nominal) of a run from the
/// client's nominal bytes.
pub(crate) fn shipped(
    rotor: &PyRotor,
    args: &UqArgs,
    auto: bool,
    bytes: &[u8],
) -> Result<Prepared, HostError> {
    let mut h = std::collections::hash_map::DefaultHasher::new();
    bytes.hash(&mut h);
    let cache_key = format!(
        "{}|{:?}|{auto}|{:x}|{}",
        rotor.toml_text(),
        args,
        h.finish(),
        bytes.len()
    );
    if let Ok(guard) = SHIPPED.lock() {
        if let Some(p) = guard.as_ref().and_then(|m| m.get(&cache_key)) {
            return Ok(Arc::clone(p));
        }
    }
    let (space, settings) = load_space(rotor, args, auto)?;
    let nom = decode(&space, bytes)?;
    let p = Arc::new((space, settings, nom));
    if let Ok(mut guard) = SHIPPED.lock() {
        let m = guard.get_or_insert_with(HashMap::new);
        if m.len() >= 8 {
            m.clear();
        }
        m.insert(cache_key, Arc::clone(&p));
    }
    Ok(p)
}

/// The nominal bytes of a finished UQ run (its final layouts, after any
/// origin fallback), for the ISM tasks.
#[pyfunction]
pub(crate) fn nominal_bytes<'py>(py: Python<'py>, uq: &PyUq) -> Bound<'py, PyBytes> {
    PyBytes::new(py, &encode(&uq.res.nominal))
}
