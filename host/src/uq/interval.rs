//! Interval parameters \[p\] = p_c (1 + β [−1, 1]) and their standard
//! variables γ = (\[p\] − p_c)/(β p_c) ∈ [−1, 1] (paper Eq. 32–35), and the
//! nine cases of docs/model.md §6 (Table 2, labels as in the figure captions).

use dualrub_core::{Field, RotorModel, RotorParams};

use crate::error::HostError;

/// The parameters that may be uncertain.
pub const UNCERTAIN_FIELDS: [Field; 15] = [
    Field::E1,
    Field::E2,
    Field::C1,
    Field::C2,
    Field::C3,
    Field::K1,
    Field::K2,
    Field::K3,
    Field::Khl,
    Field::Lam,
    Field::Kc,
    Field::Delta,
    Field::Mu,
    Field::Ml,
    Field::Mh,
];

/// Parameters that only enter the rub force: they leave the linear
/// (contact-free) response unchanged.
pub const CONTACT_ONLY_FIELDS: [Field; 3] = [Field::Kc, Field::Delta, Field::Mu];

/// One interval parameter: `field` within ± `beta` (relative) of its
/// nominal value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Uncertain {
    /// The parameter.
    pub field: Field,
    /// Relative half-width β, 0 < β < 1.
    pub beta: f64,
}

impl Uncertain {
    /// Validated: `field` one of [`UNCERTAIN_FIELDS`], 0 < β < 1.
    pub fn new(field: Field, beta: f64) -> Result<Self, HostError> {
        let spec = format!("{}={}%", field.name(), beta * 100.0);
        if !UNCERTAIN_FIELDS.contains(&field) {
            return Err(HostError::Uncertain {
                spec,
                message: format!(
                    "`{}` cannot be uncertain; allowed: {}",
                    field.name(),
                    allowed_list()
                ),
            });
        }
        check_beta(&spec, beta)?;
        Ok(Uncertain { field, beta })
    }

    /// Parses `NAME=BETA` with BETA a percentage (`10%`) or a fraction
    /// (`0.1`); names as in the `[rotor]` table (`e1`, `C3`, `Kc`, `delta`,
    /// `mu`, `lam`, …; `lambda`, `λ`, `δ`, `μ` are accepted too).
    pub fn parse(spec: &str) -> Result<Self, HostError> {
        let err = |message: String| HostError::Uncertain {
            spec: spec.to_string(),
            message,
        };
        let (name, value) = spec
            .split_once('=')
            .ok_or_else(|| err("expected NAME=BETA, e.g. e1=10%".into()))?;
        let name = name.trim();
        let name = match name {
            "lambda" | "λ" => "lam",
            "δ" => "delta",
            "μ" => "mu",
            other => other,
        };
        let field = Field::ALL
            .iter()
            .copied()
            .find(|f| f.name() == name)
            .ok_or_else(|| {
                let hint = crate::params_file::suggest(name)
                    .map(|h| {
                        let case = if h.eq_ignore_ascii_case(name) {
                            " names are case-sensitive"
                        } else {
                            ""
                        };
                        format!(" (did you mean `{h}`?{case})")
                    })
                    .unwrap_or_default();
                err(format!(
                    "unknown parameter `{name}`{hint}; allowed: {}",
                    allowed_list()
                ))
            })?;
        let value = value.trim();
        let beta = match value.strip_suffix('%') {
            Some(p) => p.trim().parse::<f64>().map(|v| v / 100.0),
            None => value.parse::<f64>(),
        }
        .map_err(|_| err(format!("`{value}` is not a number (write 10% or 0.1)")))?;
        if !UNCERTAIN_FIELDS.contains(&field) {
            return Err(err(format!(
                "`{}` cannot be uncertain; allowed: {}",
                field.name(),
                allowed_list()
            )));
        }
        check_beta(spec, beta)?;
        Ok(Uncertain { field, beta })
    }
}

fn allowed_list() -> String {
    UNCERTAIN_FIELDS
        .iter()
        .map(|f| f.name())
        .collect::<Vec<_>>()
        .join(", ")
}

fn check_beta(spec: &str, beta: f64) -> Result<(), HostError> {
    if !(beta.is_finite() && beta > 0.0 && beta < 1.0) {
        return Err(HostError::Uncertain {
            spec: spec.to_string(),
            message: format!(
                "the relative half-width must be > 0 % and < 100 %, got {} %",
                beta * 100.0
            ),
        });
    }
    Ok(())
}

/// The uncertain parameters of case `n` (1..=9), docs/model.md §6.
pub fn case(n: u32) -> Result<Vec<Uncertain>, HostError> {
    use Field::*;
    let list: &[(Field, f64)] = match n {
        1 => &[(E2, 0.10)],
        2 => &[(E1, 0.10)],
        3 => &[(C3, 0.10)],
        4 => &[(Lam, 0.01)],
        5 => &[(Kc, 0.10)],
        6 => &[(Delta, 0.05)],
        7 => &[(Mu, 0.05)],
        8 => &[(E2, 0.10), (C3, 0.10), (Kc, 0.10)],
        9 => &[(E1, 0.05), (E2, 0.05), (Delta, 0.03)],
        _ => {
            return Err(HostError::InvalidOption {
                option: "--case",
                message: format!("the cases are numbered 1 to 9, got {n}"),
            })
        }
    };
    list.iter().map(|&(f, b)| Uncertain::new(f, b)).collect()
}

/// A short description of case `n`, e.g. `e2 ±10 %`.
pub fn describe(vars: &[Uncertain]) -> String {
    vars.iter()
        .map(|u| format!("{} ±{} %", u.field.name(), fmt_pct(u.beta)))
        .collect::<Vec<_>>()
        .join(", ")
}

fn fmt_pct(beta: f64) -> String {
    let p = beta * 100.0;
    if (p - p.round()).abs() < 1e-9 {
        format!("{}", p.round())
    } else {
        format!("{p}")
    }
}

/// Nominal parameters and interval variables.
#[derive(Debug, Clone, PartialEq)]
pub struct IntervalModel {
    /// The nominal (mid-value) parameters.
    pub nominal: RotorParams,
    /// The uncertain parameters (distinct fields).
    pub vars: Vec<Uncertain>,
}

impl IntervalModel {
    /// Checks that the fields are distinct and there is at least one.
    pub fn new(nominal: RotorParams, vars: Vec<Uncertain>) -> Result<Self, HostError> {
        if vars.is_empty() {
            return Err(HostError::InvalidOption {
                option: "--uncertain",
                message: "give at least one uncertain parameter (or --case N)".into(),
            });
        }
        for (i, u) in vars.iter().enumerate() {
            let value = nominal.get(u.field);
            if value == 0.0 {
                return Err(HostError::Uncertain {
                    spec: format!("{}={}%", u.field.name(), u.beta * 100.0),
                    message: format!(
                        "the nominal {} is 0, so a relative interval around it has zero width",
                        u.field.name()
                    ),
                });
            }
            if vars[..i].iter().any(|v| v.field == u.field) {
                return Err(HostError::Uncertain {
                    spec: u.field.name().to_string(),
                    message: "given more than once".into(),
                });
            }
        }
        Ok(IntervalModel { nominal, vars })
    }

    /// Number of variables n.
    pub fn dim(&self) -> usize {
        self.vars.len()
    }

    /// The physical parameters at standard variables `gamma` ∈ [−1, 1]^n.
    pub fn params(&self, gamma: &[f64]) -> RotorParams {
        let mut p = self.nominal;
        for (u, &g) in self.vars.iter().zip(gamma) {
            let c = self.nominal.get(u.field);
            *p.get_mut(u.field) = c * (1.0 + u.beta * g);
        }
        p
    }

    /// The validated model at `gamma`.
    pub fn model(&self, gamma: &[f64]) -> Result<RotorModel, HostError> {
        RotorModel::new(self.params(gamma)).map_err(HostError::InvalidParams)
    }

    /// `true` when no uncertain parameter changes the linear response
    /// (only K_c, δ, μ): samples then share one linear response.
    pub fn linear_invariant(&self) -> bool {
        self.vars
            .iter()
            .all(|u| CONTACT_ONLY_FIELDS.contains(&u.field))
    }

    /// `e1 = 4.4e-5, Kc = 9e7` at `gamma`.
    pub fn describe_at(&self, gamma: &[f64]) -> String {
        let p = self.params(gamma);
        self.vars
            .iter()
            .map(|u| format!("{} = {:e}", u.field.name(), p.get(u.field)))
            .collect::<Vec<_>>()
            .join(", ")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_specs() {
        let u = Uncertain::parse("e1=10%").unwrap();
        assert_eq!(u.field, Field::E1);
        assert!((u.beta - 0.1).abs() < 1e-15);
        assert_eq!(Uncertain::parse(" Kc = 0.05 ").unwrap().beta, 0.05);
        assert_eq!(Uncertain::parse("λ=1%").unwrap().field, Field::Lam);
        for (bad, needle) in [
            ("e3=10%", "unknown parameter"),
            ("E1=10%", "did you mean `e1`"),
            ("e1=0%", "> 0 %"),
            ("e1=100%", "< 100 %"),
            ("e1=-5%", "> 0 %"),
            ("e1", "NAME=BETA"),
            ("e1=ten", "not a number"),
            ("L1=10%", "cannot be uncertain"),
        ] {
            let e = Uncertain::parse(bad).unwrap_err().to_string();
            assert!(e.contains(needle), "{bad}: {e}");
        }
    }

    #[test]
    fn cases_and_params() {
        for n in 1..=9 {
            assert!(!case(n).unwrap().is_empty());
        }
        assert_eq!(case(8).unwrap().len(), 3);
        assert!(case(0).unwrap_err().to_string().contains("1 to 9"));
        assert!(case(10).is_err());
        let m = IntervalModel::new(RotorParams::REFERENCE, case(9).unwrap()).unwrap();
        let p = m.params(&[1.0, -1.0, 0.5]);
        assert!((p.e1 - 4.0e-5 * 1.05).abs() < 1e-18);
        assert!((p.e2 - 5.5e-5 * 0.95).abs() < 1e-18);
        assert!((p.delta - 2.8e-4 * 1.015).abs() < 1e-18);
        assert!(!m.linear_invariant());
        let m = IntervalModel::new(RotorParams::REFERENCE, case(6).unwrap()).unwrap();
        assert!(m.linear_invariant());
        let dup = vec![
            Uncertain::parse("e1=1%").unwrap(),
            Uncertain::parse("e1=2%").unwrap(),
        ];
        assert!(IntervalModel::new(RotorParams::REFERENCE, dup).is_err());
    }
}
