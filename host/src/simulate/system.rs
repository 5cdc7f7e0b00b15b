//! The first-order equation of motion y' = f(t, y) of the rotor at one
//! speed (`docs/model.md` §1), with the rub force on (x_h, y_h).

use std::f64::consts::PI;

use dualrub_core::layout::{NDOF, XH, XL, YH, YL};
use dualrub_core::model::{Mat8, Vec8};
use dualrub_core::RotorModel;

use super::dopri::System;
use super::{State, NSTATE};

/// The first-order system y' = f(t, y) of the rotor at one speed, with the
/// forcing phases φ1 = φ1₀ + ω1 (t − t0), φ2 = φ2₀ + ω2 (t − t0).
#[derive(Debug, Clone)]
pub struct RotorSystem {
    pub(super) model: RotorModel,
    /// M⁻¹ K̃.
    mk: Mat8,
    /// M⁻¹ C (speed independent part).
    mc: Mat8,
    /// M⁻¹ (ω1 G1 + ω2 G2) / ω1.
    mg: Mat8,
    /// M⁻¹ C̃(ω1).
    mct: Mat8,
    /// M⁻¹ Q_s.
    mq: Vec8,
    /// 1/m of the LP and HP translations.
    inv_ml: f64,
    inv_mh: f64,
    pub(super) omega1: f64,
    omega2: f64,
    /// Unbalance accelerations lp/m_l, hp/m_h.
    acc_l: f64,
    acc_h: f64,
    t0: f64,
    phi1: f64,
    phi2: f64,
}

impl RotorSystem {
    /// The system at LP speed `omega1` with phases (φ1, φ2) = (0, `hp_phase`)
    /// at t = 0. (The mass matrix is inverted once; it is diagonal and
    /// positive for every validated model.)
    pub fn new(model: &RotorModel, omega1: f64, hp_phase: f64) -> Self {
        let minv = model
            .m
            .try_inverse()
            .expect("a validated model has a positive diagonal mass matrix");
        let lam = model.lambda();
        let mut s = RotorSystem {
            model: model.clone(),
            mk: minv * model.k_total(),
            mc: minv * model.c,
            mg: minv * (model.g1 + model.g2 * lam),
            mct: Mat8::zeros(),
            mq: minv * model.gravity,
            inv_ml: minv[(XL, XL)],
            inv_mh: minv[(XH, XH)],
            omega1: 0.0,
            omega2: 0.0,
            acc_l: 0.0,
            acc_h: 0.0,
            t0: 0.0,
            phi1: 0.0,
            phi2: hp_phase,
        };
        s.set_speed_at(0.0, omega1);
        s
    }

    /// Changes the speed at time `t`, keeping the forcing phases continuous
    /// (so φ2 − λ φ1 is unchanged: the HP/LP phase relation of a fixed speed
    /// ratio).
    pub fn set_speed_at(&mut self, t: f64, omega1: f64) {
        let (p1, p2) = self.phases(t);
        self.phi1 = p1.rem_euclid(2.0 * PI);
        self.phi2 = p2.rem_euclid(2.0 * PI);
        self.t0 = t;
        self.omega1 = omega1;
        self.omega2 = self.model.lambda() * omega1;
        self.mct = self.mc + self.mg * omega1;
        let (lp, hp) = self.model.unbalance(omega1);
        self.acc_l = lp * self.inv_ml;
        self.acc_h = hp * self.inv_mh;
    }

    /// Forcing phases (φ1, φ2) at time `t` \[rad\].
    pub fn phases(&self, t: f64) -> (f64, f64) {
        let dt = t - self.t0;
        (self.phi1 + self.omega1 * dt, self.phi2 + self.omega2 * dt)
    }

    /// LP speed ω1 \[rad/s\].
    pub fn omega1(&self) -> f64 {
        self.omega1
    }

    /// HP speed ω2 \[rad/s\].
    pub fn omega2(&self) -> f64 {
        self.omega2
    }

    /// The model.
    pub fn model(&self) -> &RotorModel {
        &self.model
    }
}

impl System<NSTATE> for RotorSystem {
    #[inline]
    fn rhs(&self, t: f64, y: &State, dy: &mut State) {
        let u = Vec8::from_column_slice(&y[..NDOF]);
        let v = Vec8::from_column_slice(&y[NDOF..]);
        let mut a = self.mq - self.mk * u - self.mct * v;
        let (p1, p2) = self.phases(t);
        let (s1, c1) = p1.sin_cos();
        let (s2, c2) = p2.sin_cos();
        a[XL] += self.acc_l * c1;
        a[YL] += self.acc_l * s1;
        a[XH] += self.acc_h * c2;
        a[YH] += self.acc_h * s2;
        let (fx, fy) = self.model.rub_force(y[XH], y[YH]);
        a[XH] -= fx * self.inv_mh;
        a[YH] -= fy * self.inv_mh;
        dy[..NDOF].copy_from_slice(&y[NDOF..]);
        dy[NDOF..].copy_from_slice(a.as_slice());
    }
}
