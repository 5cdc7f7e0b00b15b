//! Model assembly (paper Appendix A; `docs/model.md` §1): static 8×8 matrices.

use crate::error::Error;
use crate::layout::{NDOF, TXH, TXL, TYH, TYL, XH, XL, YH, YL};
use crate::params::RotorParams;
use nalgebra::{SMatrix, SVector};

/// A static 8×8 real matrix.
pub type Mat8 = SMatrix<f64, NDOF, NDOF>;
/// A static 8-vector.
pub type Vec8 = SVector<f64, NDOF>;

/// The validated, assembled linear model. After [`RotorModel::new`] every
/// evaluation is well defined; the struct is immutable.
///
/// Equation of motion (Eq. 14/18):
/// `M Ü + (C + ω1 G1 + ω2 G2) U̇ + (K + K_int) U = Q_s + Q_u(t) + Q_nl(t)`.
#[derive(Clone, Debug, PartialEq)]
pub struct RotorModel {
    params: RotorParams,
    /// Mass matrix M.
    pub m: Mat8,
    /// Bearing damping C.
    pub c: Mat8,
    /// Bearing stiffness K.
    pub k: Mat8,
    /// Inter-shaft bearing stiffness K_int.
    pub k_int: Mat8,
    /// LP gyroscopic matrix G1 (multiplied by ω1).
    pub g1: Mat8,
    /// HP gyroscopic matrix G2 (multiplied by ω2).
    pub g2: Mat8,
    /// Static load Q_s (gravity, −y).
    pub gravity: Vec8,
}

/// The 4×4 bearing block of the LP rotor (Eq. A7), for stiffness or damping.
fn lp_block(b1: f64, b3: f64, l1: f64, lt: f64) -> [[f64; 4]; 4] {
    let c = b3 * lt - b1 * l1;
    let r = b1 * l1 * l1 + b3 * lt * lt;
    [
        [b1 + b3, 0.0, 0.0, c],
        [0.0, b1 + b3, -c, 0.0],
        [0.0, -c, r, 0.0],
        [c, 0.0, 0.0, r],
    ]
}

/// The 4×4 bearing block of the HP rotor (Eq. A8).
fn hp_block(b2: f64, l3: f64) -> [[f64; 4]; 4] {
    [
        [b2, 0.0, 0.0, -b2 * l3],
        [0.0, b2, b2 * l3, 0.0],
        [0.0, b2 * l3, b2 * l3 * l3, 0.0],
        [-b2 * l3, 0.0, 0.0, b2 * l3 * l3],
    ]
}

fn block_diag(lp: [[f64; 4]; 4], hp: [[f64; 4]; 4]) -> Mat8 {
    let mut m = Mat8::zeros();
    for i in 0..4 {
        for j in 0..4 {
            m[(i, j)] = lp[i][j];
            m[(4 + i, 4 + j)] = hp[i][j];
        }
    }
    m
}

impl RotorModel {
    /// Validates `params` and assembles the matrices.
    pub fn new(params: RotorParams) -> Result<Self, Error> {
        params.validate()?;
        Ok(Self::assemble(params))
    }

    /// The reference rotor of `rotor.toml` (valid by construction; a unit
    /// test checks that it passes validation).
    pub fn reference() -> Self {
        Self::assemble(RotorParams::REFERENCE)
    }

    fn assemble(params: RotorParams) -> Self {
        let p = &params;
        let lt = p.l2 + p.l3 + p.l4 + p.l5; // L̃
        let lh = p.l2 + p.l3 + p.l4; // L̂
        let m = Mat8::from_diagonal(&Vec8::from_column_slice(&[
            p.ml, p.ml, p.jdl, p.jdl, p.mh, p.mh, p.jdh, p.jdh,
        ]));
        let k = block_diag(lp_block(p.k1, p.k3, p.l1, lt), hp_block(p.k2, p.l3));
        let c = block_diag(lp_block(p.c1, p.c3, p.l1, lt), hp_block(p.c2, p.l3));
        // Inter-shaft bearing (Eq. 12/13): K_int = Khl (v vᵀ + w wᵀ).
        let v = Vec8::from_column_slice(&[1.0, 0.0, 0.0, lh, -1.0, 0.0, 0.0, -p.l4]);
        let w = Vec8::from_column_slice(&[0.0, 1.0, -lh, 0.0, 0.0, -1.0, p.l4, 0.0]);
        let k_int = (v * v.transpose() + w * w.transpose()) * p.khl;
        let mut g1 = Mat8::zeros();
        g1[(TXL, TYL)] = p.jpl;
        g1[(TYL, TXL)] = -p.jpl;
        let mut g2 = Mat8::zeros();
        g2[(TXH, TYH)] = p.jph;
        g2[(TYH, TXH)] = -p.jph;
        let mut gravity = Vec8::zeros();
        gravity[YL] = -p.ml * p.g;
        gravity[YH] = -p.mh * p.g;
        RotorModel {
            params,
            m,
            c,
            k,
            k_int,
            g1,
            g2,
            gravity,
        }
    }

    /// The parameters this model was built from.
    pub fn params(&self) -> &RotorParams {
        &self.params
    }

    /// Speed ratio λ = ω2/ω1.
    pub fn lambda(&self) -> f64 {
        self.params.lam
    }

    /// Total stiffness K̃ = K + K_int.
    pub fn k_total(&self) -> Mat8 {
        self.k + self.k_int
    }

    /// Total damping C̃ = C + ω1 G1 + ω2 G2 at LP speed ω1.
    pub fn c_total(&self, omega1: f64) -> Mat8 {
        self.c + self.g1 * omega1 + self.g2 * (self.params.lam * omega1)
    }

    /// Unbalance force amplitudes at LP speed ω1: `(lp, hp)` where the LP
    /// force is `lp · (cos ω1 t, sin ω1 t)` on (x_l, y_l) and the HP force is
    /// `hp · (cos ω2 t, sin ω2 t)` on (x_h, y_h) (Eq. A10).
    pub fn unbalance(&self, omega1: f64) -> (f64, f64) {
        let p = &self.params;
        let w2 = p.lam * omega1;
        (p.ml * p.e1 * omega1 * omega1, p.mh * p.e2 * w2 * w2)
    }

    /// Rub force (F_x, F_y) on the casing side (Eq. 1/2) for HP deflection
    /// (x, y); the generalised force on the rotor is the negative
    /// ([`crate::rub::force`], shared with the AFT).
    pub fn rub_force(&self, x: f64, y: f64) -> (f64, f64) {
        let p = &self.params;
        match crate::rub::force(p.kc, p.delta, p.mu, x, y) {
            Some(([fx, fy], _)) => (fx, fy),
            None => (0.0, 0.0),
        }
    }

    /// Indices of the LP and HP translational DOFs (x, y).
    pub const TRANSLATIONS: [[usize; 2]; 2] = [[XL, YL], [XH, YH]];
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::Field;

    #[test]
    fn reference_is_valid_and_symmetric() {
        let m = RotorModel::new(RotorParams::REFERENCE).unwrap();
        assert_eq!(m.k, m.k.transpose());
        assert_eq!(m.k_int, m.k_int.transpose());
        assert_eq!(m.c, m.c.transpose());
        assert_eq!(m.g1, -m.g1.transpose());
        // Hand-computed entries (rounding of L̃, L̂ sums: 1e-14 relative)
        let close = |a: f64, b: f64| assert!((a - b).abs() <= 1e-14 * b.abs(), "{a} vs {b}");
        // from docs/model.md §1 (L̃ = 0.5, L̂ = 0.3).
        let p = RotorParams::REFERENCE;
        close(m.k[(0, 3)], p.k3 * 0.5 - p.k1 * 0.3);
        close(m.k[(2, 2)], p.k1 * 0.09 + p.k3 * 0.25);
        close(m.k[(4, 7)], -p.k2 * 0.1);
        close(m.k_int[(0, 4)], -p.khl);
        close(m.k_int[(0, 3)], p.khl * 0.3);
        close(m.k_int[(3, 7)], -p.khl * 0.3 * 0.1);
        close(m.k_int[(2, 6)], -p.khl * 0.3 * 0.1);
        assert_eq!(m.gravity[YH], -p.mh * p.g);
    }

    #[test]
    fn every_field_is_validated() {
        for f in Field::ALL {
            let mut p = RotorParams::REFERENCE;
            *p.get_mut(f) = f64::NAN;
            match RotorModel::new(p) {
                Err(Error::InvalidParameter { field, .. }) => assert_eq!(field, f),
                other => panic!("{f}: {other:?}"),
            }
            let mut p = RotorParams::REFERENCE;
            *p.get_mut(f) = -1.0;
            assert!(matches!(
                RotorModel::new(p),
                Err(Error::InvalidParameter { field, .. }) if field == f
            ));
            let mut p = RotorParams::REFERENCE;
            *p.get_mut(f) = 0.0;
            let zero_ok = RotorParams::requirement(f) == crate::error::Requirement::NonNegative;
            assert_eq!(RotorModel::new(p).is_ok(), zero_ok, "{f} = 0");
        }
    }
}
