//! Rotor parameters (SI units) and their validation.

use crate::error::{Error, Field, Requirement};

/// Physical parameters of the dual rotor, one field per key of the `[rotor]`
/// table of `rotor.toml` (SI units; see `docs/model.md` §1 for the geometry).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RotorParams {
    /// LP rotor mass \[kg\].
    pub ml: f64,
    /// HP rotor mass \[kg\].
    pub mh: f64,
    /// LP transverse moment of inertia [kg m²].
    pub jdl: f64,
    /// HP transverse moment of inertia [kg m²].
    pub jdh: f64,
    /// LP polar moment of inertia [kg m²].
    pub jpl: f64,
    /// HP polar moment of inertia [kg m²].
    pub jph: f64,
    /// Bearing #1 to LP centre (disc 1) \[m\].
    pub l1: f64,
    /// Disc 1 to bearing #2 \[m\].
    pub l2: f64,
    /// Bearing #2 to HP centre (disc 2) \[m\].
    pub l3: f64,
    /// Disc 2 to inter-shaft bearing \[m\].
    pub l4: f64,
    /// Inter-shaft bearing to bearing #3 \[m\].
    pub l5: f64,
    /// Bearing #1 stiffness [N/m].
    pub k1: f64,
    /// Bearing #2 stiffness [N/m].
    pub k2: f64,
    /// Bearing #3 stiffness [N/m].
    pub k3: f64,
    /// Inter-shaft bearing stiffness [N/m].
    pub khl: f64,
    /// Bearing #1 damping [N s/m].
    pub c1: f64,
    /// Bearing #2 damping [N s/m].
    pub c2: f64,
    /// Bearing #3 damping [N s/m].
    pub c3: f64,
    /// LP (disc 1) imbalance eccentricity \[m\].
    pub e1: f64,
    /// HP (disc 2) imbalance eccentricity \[m\].
    pub e2: f64,
    /// Rub contact stiffness [N/m].
    pub kc: f64,
    /// Radial clearance between HP rotor and casing \[m\].
    pub delta: f64,
    /// Coulomb friction coefficient [-].
    pub mu: f64,
    /// Speed ratio ω2/ω1 [-].
    pub lam: f64,
    /// Gravity [m/s²], acting in −y.
    pub g: f64,
}

impl RotorParams {
    /// The reference rotor of `rotor.toml` (calibrated to the critical speeds
    /// published by Fu et al., MSSP 170 (2022) 108827: 886 / 1065 rad/s).
    pub const REFERENCE: RotorParams = RotorParams {
        ml: 40.0,
        mh: 25.0,
        jdl: 0.05,
        jdh: 0.033,
        jpl: 0.03,
        jph: 0.02,
        l1: 0.3,
        l2: 0.1,
        l3: 0.1,
        l4: 0.1,
        l5: 0.2,
        k1: 8.5e7,
        k2: 1.01e8,
        k3: 1.31e7,
        khl: 5.05e8,
        c1: 1000.0,
        c2: 1000.0,
        c3: 1000.0,
        e1: 4.0e-5,
        e2: 5.5e-5,
        kc: 1.0e8,
        delta: 2.8e-4,
        mu: 0.25,
        lam: 1.2,
        g: 9.81,
    };

    /// The value of one field.
    pub fn get(&self, field: Field) -> f64 {
        match field {
            Field::Ml => self.ml,
            Field::Mh => self.mh,
            Field::Jdl => self.jdl,
            Field::Jdh => self.jdh,
            Field::Jpl => self.jpl,
            Field::Jph => self.jph,
            Field::L1 => self.l1,
            Field::L2 => self.l2,
            Field::L3 => self.l3,
            Field::L4 => self.l4,
            Field::L5 => self.l5,
            Field::K1 => self.k1,
            Field::K2 => self.k2,
            Field::K3 => self.k3,
            Field::Khl => self.khl,
            Field::C1 => self.c1,
            Field::C2 => self.c2,
            Field::C3 => self.c3,
            Field::E1 => self.e1,
            Field::E2 => self.e2,
            Field::Kc => self.kc,
            Field::Delta => self.delta,
            Field::Mu => self.mu,
            Field::Lam => self.lam,
            Field::G => self.g,
        }
    }

    /// Mutable access to one field (for parameter studies).
    pub fn get_mut(&mut self, field: Field) -> &mut f64 {
        match field {
            Field::Ml => &mut self.ml,
            Field::Mh => &mut self.mh,
            Field::Jdl => &mut self.jdl,
            Field::Jdh => &mut self.jdh,
            Field::Jpl => &mut self.jpl,
            Field::Jph => &mut self.jph,
            Field::L1 => &mut self.l1,
            Field::L2 => &mut self.l2,
            Field::L3 => &mut self.l3,
            Field::L4 => &mut self.l4,
            Field::L5 => &mut self.l5,
            Field::K1 => &mut self.k1,
            Field::K2 => &mut self.k2,
            Field::K3 => &mut self.k3,
            Field::Khl => &mut self.khl,
            Field::C1 => &mut self.c1,
            Field::C2 => &mut self.c2,
            Field::C3 => &mut self.c3,
            Field::E1 => &mut self.e1,
            Field::E2 => &mut self.e2,
            Field::Kc => &mut self.kc,
            Field::Delta => &mut self.delta,
            Field::Mu => &mut self.mu,
            Field::Lam => &mut self.lam,
            Field::G => &mut self.g,
        }
    }

    /// What each field must satisfy: masses, inertias, lengths, stiffnesses,
    /// clearance and λ are positive; damping, friction, eccentricities and
    /// gravity are non-negative.
    pub const fn requirement(field: Field) -> Requirement {
        match field {
            Field::C1 | Field::C2 | Field::C3 | Field::Mu | Field::E1 | Field::E2 | Field::G => {
                Requirement::NonNegative
            }
            _ => Requirement::Positive,
        }
    }

    /// Checks every field; the first offending one is named in the error.
    /// (λ's harmonic-set range depends on Nh and is checked by the solver.)
    pub fn validate(&self) -> Result<(), Error> {
        for field in Field::ALL {
            let value = self.get(field);
            let requirement = Self::requirement(field);
            let ok = value.is_finite()
                && match requirement {
                    Requirement::Positive => value > 0.0,
                    Requirement::NonNegative => value >= 0.0,
                    Requirement::Finite => true,
                };
            if !ok {
                return Err(Error::InvalidParameter {
                    field,
                    value,
                    requirement,
                });
            }
        }
        Ok(())
    }
}

impl Default for RotorParams {
    fn default() -> Self {
        Self::REFERENCE
    }
}
