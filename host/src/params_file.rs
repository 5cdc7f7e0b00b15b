//! Rotor parameter files: the `[rotor]` table of a TOML file such as
//! `host/data/rotor.toml`.
//!
//! Rules:
//!
//! * every key of [`Field::ALL`] (spelled as [`Field::name`], case-sensitive:
//!   `ml`, `Jdl`, `Kc`, `delta`, `lam`, …) must be present — all missing
//!   keys are named in one error;
//! * a key of `[rotor]` that is not a parameter is an error naming the key,
//!   with a "did you mean" for the nearest parameter name ([`suggest`]:
//!   same letters in another case, or one or two typing slips away);
//! * values are TOML floats or integers (integers are converted to `f64`);
//!   anything else is an error naming the key;
//! * the assembled parameters must then pass [`RotorModel::new`], whose
//!   error names the offending field;
//! * top-level keys outside any table are errors; other top-level tables
//!   are ignored (reserved for sections read by other tools);
//! * values that pass validation but look like a unit mistake (a clearance
//!   of 0.28 m meant as 0.28 mm) give warnings
//!   ([`plausibility_warnings`], printed on stderr by the CLI).

use std::path::Path;

use dualrub_core::{Field, RotorModel, RotorParams};

use crate::error::HostError;

/// The reference parameter file (`host/data/rotor.toml`, the reference set
/// for Fu et al., MSSP 170 (2022) 108827), embedded in the binary. It parses
/// to exactly [`RotorParams::REFERENCE`].
pub const REFERENCE_TOML: &str = include_str!("../data/rotor.toml");

/// The name of the table holding the rotor parameters.
pub const TABLE: &str = "rotor";

fn type_name(value: &toml::Value) -> &'static str {
    match value {
        toml::Value::String(_) => "a string",
        toml::Value::Integer(_) => "an integer",
        toml::Value::Float(_) => "a float",
        toml::Value::Boolean(_) => "a boolean",
        toml::Value::Datetime(_) => "a datetime",
        toml::Value::Array(_) => "an array",
        toml::Value::Table(_) => "a table",
    }
}

/// Parses parameter-file text and validates it into a [`RotorModel`].
pub fn parse_model(text: &str) -> Result<RotorModel, HostError> {
    let doc: toml::Table = toml::from_str(text).map_err(|error| HostError::Syntax {
        error: Box::new(error),
    })?;
    // Top-level scalars (e.g. a key written above the `[rotor]` header).
    if let Some((key, _)) = doc.iter().find(|(k, v)| !v.is_table() && *k != TABLE) {
        return Err(HostError::StrayKey { key: key.clone() });
    }
    let table = match doc.get(TABLE) {
        None => return Err(HostError::MissingTable),
        Some(toml::Value::Table(t)) => t,
        Some(other) => {
            return Err(HostError::NotATable {
                found: type_name(other),
            })
        }
    };

    let mut params = RotorParams::REFERENCE;
    let mut seen = [false; Field::ALL.len()];
    for (key, value) in table {
        let Some(index) = Field::ALL.iter().position(|f| f.name() == key) else {
            return Err(HostError::UnknownKey {
                key: key.clone(),
                hint: suggest(key),
            });
        };
        let field = Field::ALL[index];
        let number = match value {
            toml::Value::Float(x) => *x,
            toml::Value::Integer(i) => *i as f64,
            other => {
                return Err(HostError::WrongType {
                    key: field.name(),
                    found: type_name(other),
                })
            }
        };
        *params.get_mut(field) = number;
        seen[index] = true;
    }
    let missing: Vec<&'static str> = Field::ALL
        .iter()
        .zip(seen)
        .filter(|(_, seen)| !seen)
        .map(|(f, _)| f.name())
        .collect();
    if !missing.is_empty() {
        return Err(HostError::MissingKeys { keys: missing });
    }
    RotorModel::new(params).map_err(HostError::InvalidParams)
}

/// The parameter name a mistyped `key` probably meant: the name equal to
/// it up to case, else the nearest name at most one edit away for keys of
/// up to three letters (two edits for longer ones), counting a swap of
/// neighbouring letters as one edit; ties go to the first in
/// [`Field::ALL`]. `None` when nothing is that close.
pub fn suggest(key: &str) -> Option<&'static str> {
    let names = Field::ALL.iter().map(|f| f.name());
    if let Some(n) = names.clone().find(|n| n.eq_ignore_ascii_case(key)) {
        return Some(n);
    }
    let key_l = key.to_ascii_lowercase();
    let limit = if key.chars().count() <= 3 { 1 } else { 2 };
    names
        .map(|n| (edit_distance(&key_l, &n.to_ascii_lowercase()), n))
        .filter(|&(d, _)| d <= limit)
        .min_by_key(|&(d, _)| d)
        .map(|(_, n)| n)
}

/// Optimal-string-alignment distance: insertions, deletions,
/// substitutions and swaps of neighbouring characters, each costing one.
pub fn edit_distance(a: &str, b: &str) -> usize {
    let a: Vec<char> = a.chars().collect();
    let b: Vec<char> = b.chars().collect();
    let w = b.len() + 1;
    let mut d = vec![0usize; (a.len() + 1) * w];
    for i in 0..=a.len() {
        for j in 0..=b.len() {
            d[i * w + j] = if i == 0 || j == 0 {
                i + j
            } else {
                let sub = usize::from(a[i - 1] != b[j - 1]);
                let mut v = (d[(i - 1) * w + j] + 1)
                    .min(d[i * w + j - 1] + 1)
                    .min(d[(i - 1) * w + j - 1] + sub);
                if i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] {
                    v = v.min(d[(i - 2) * w + j - 2] + 1);
                }
                v
            };
        }
    }
    d[a.len() * w + b.len()]
}

/// Values that are valid but probably a unit mistake (parameters are SI:
/// m, kg): a clearance or eccentricity of 1 cm or more (0.28 meant as mm
/// is 0.28 m here), a shaft section of 10 m or more (mm), a rotor of 10 t
/// or more (g). One message per suspicious field, naming the field, the
/// value and what it probably should be.
pub fn plausibility_warnings(p: &RotorParams) -> Vec<String> {
    use Field::*;
    let mut out = Vec::new();
    let checks: [(&[Field], f64, &str, &str); 3] = [
        (&[Delta, E1, E2], 1e-2, "m", "mm"),
        (&[L1, L2, L3, L4, L5], 10.0, "m", "mm"),
        (&[Ml, Mh], 1e4, "kg", "g"),
    ];
    for (fields, limit, unit, meant) in checks {
        for &f in fields {
            let v = p.get(f);
            if v >= limit {
                out.push(format!(
                    "`{}` = {v} {unit} is implausibly large; parameters are in SI units \
                     ({unit}): if you meant {v} {meant}, write {}",
                    f.name(),
                    thousandth(v)
                ));
            }
        }
    }
    out
}

/// `v / 1000` written exactly as `v` was (`0.28` → `2.8e-4`, not the
/// rounded quotient 2.8000000000000003e-4): the decimal exponent is
/// shifted in the text.
fn thousandth(v: f64) -> String {
    let t = format!("{v:e}");
    match t.split_once('e').map(|(m, e)| (m, e.parse::<i32>())) {
        Some((m, Ok(e))) => format!("{m}e{}", e - 3),
        _ => t,
    }
}

/// Parses parameter-file text into validated [`RotorParams`].
pub fn parse_params(text: &str) -> Result<RotorParams, HostError> {
    parse_model(text).map(|model| *model.params())
}

/// Reads and validates the parameter file at `path` into a [`RotorModel`];
/// every error names the path.
pub fn load_model(path: &Path) -> Result<RotorModel, HostError> {
    let text = crate::input::read_text_capped(path, crate::input::PARAMS_MAX_BYTES)?;
    parse_model(&text).map_err(|e| e.in_file(path))
}

/// Reads and validates the parameter file at `path`; every error names the
/// path.
pub fn load_params(path: &Path) -> Result<RotorParams, HostError> {
    load_model(path).map(|model| *model.params())
}

/// Parameters keyed by their `[rotor]` names.
pub fn parameter_map(model: &RotorModel) -> std::collections::BTreeMap<&'static str, f64> {
    Field::ALL
        .iter()
        .map(|&f| (f.name(), model.params().get(f)))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn edit(from: &str, to: &str) -> String {
        assert!(REFERENCE_TOML.contains(from), "{from}");
        REFERENCE_TOML.replacen(from, to, 1)
    }

    fn message(text: &str) -> String {
        parse_params(text).unwrap_err().to_string()
    }

    #[test]
    fn embedded_reference_is_exact() {
        assert_eq!(
            parse_params(REFERENCE_TOML).unwrap(),
            RotorParams::REFERENCE
        );
    }

    #[test]
    fn every_key_is_required() {
        for field in Field::ALL {
            let text: String = REFERENCE_TOML
                .lines()
                .filter(|l| l.split('=').next().map(str::trim) != Some(field.name()))
                .map(|l| format!("{l}\n"))
                .collect();
            let err = parse_params(&text).unwrap_err();
            assert!(
                matches!(&err, HostError::MissingKeys { keys } if keys == &[field.name()]),
                "{field}: {err}"
            );
            assert!(err.to_string().contains(&format!("`{}`", field.name())));
        }
    }

    #[test]
    fn several_missing_keys_are_all_named() {
        let text = "[rotor]\nml = 40.0\n";
        let err = parse_params(text).unwrap_err();
        let HostError::MissingKeys { keys } = &err else {
            panic!("{err}")
        };
        assert_eq!(keys.len(), Field::ALL.len() - 1);
        assert!(err
            .to_string()
            .starts_with("missing keys in [rotor]: `mh`, `Jdl`"));
    }

    #[test]
    fn unknown_and_miscased_keys() {
        let m = message(&edit("g   = 9.81", "g   = 9.81\nrho = 7800.0"));
        assert_eq!(m, "unknown key `rho` in [rotor]");
        let m = message(&edit("Kc  =", "kc  ="));
        assert!(
            m.contains("unknown key `kc`") && m.contains("did you mean `Kc`"),
            "{m}"
        );
    }

    #[test]
    fn typos_get_a_did_you_mean() {
        for (typo, meant) in [
            ("dleta", "delta"),
            ("detla", "delta"),
            ("deltaa", "delta"),
            ("Delta", "delta"),
            ("Khi", "Khl"),
            ("lamda", "lam"),
            ("Jdll", "Jdl"),
        ] {
            let m = message(&edit(
                "delta = 2.8e-4",
                &format!("delta = 2.8e-4\n{typo} = 1.0"),
            ));
            assert!(
                m.contains(&format!("unknown key `{typo}`"))
                    && m.contains(&format!("did you mean `{meant}`?")),
                "{typo}: {m}"
            );
            // Only a case slip is called one.
            assert_eq!(
                m.contains("case-sensitive"),
                typo.eq_ignore_ascii_case(meant),
                "{m}"
            );
        }
        // Nothing close: no guess.
        assert_eq!(suggest("clearance"), None);
        assert_eq!(suggest("rho"), None);
        assert_eq!(edit_distance("kitten", "sitting"), 3);
        assert_eq!(edit_distance("ab", "ba"), 1);
        assert_eq!(edit_distance("", "abc"), 3);
    }

    #[test]
    fn unit_slips_warn_but_load() {
        assert!(plausibility_warnings(&RotorParams::REFERENCE).is_empty());
        // δ = 0.28 meant as mm: a valid but 28 cm clearance.
        let p = parse_params(&edit("delta = 2.8e-4", "delta = 0.28")).unwrap();
        let w = plausibility_warnings(&p);
        assert_eq!(w.len(), 1, "{w:?}");
        assert!(
            w[0].contains("`delta` = 0.28 m") && w[0].contains("2.8e-4"),
            "{}",
            w[0]
        );
        // A shaft section in mm, a mass in g.
        let p = parse_params(&edit("L1  = 0.3", "L1  = 300")).unwrap();
        let w = plausibility_warnings(&p);
        assert!(w.len() == 1 && w[0].contains("`L1` = 300 m"), "{w:?}");
        let p = parse_params(&edit("ml  = 40.0", "ml  = 40000")).unwrap();
        let w = plausibility_warnings(&p);
        assert!(w.len() == 1 && w[0].contains("`ml` = 40000 kg"), "{w:?}");
    }

    #[test]
    fn wrong_types_name_the_key() {
        let m = message(&edit("mh  = 25.0", "mh  = \"25.0\""));
        assert_eq!(m, "key `mh` in [rotor] must be a number, found a string");
        let m = message(&edit("lam = 1.2", "lam = true"));
        assert!(m.contains("`lam`") && m.contains("boolean"), "{m}");
        let m = message(&edit("Kc  = 1.0e8", "Kc  = [1.0e8]"));
        assert!(m.contains("`Kc`") && m.contains("array"), "{m}");
    }

    #[test]
    fn integers_are_floats() {
        let p = parse_params(&edit("ml  = 40.0", "ml  = 40")).unwrap();
        assert_eq!(p, RotorParams::REFERENCE);
    }

    #[test]
    fn validation_errors_name_the_field() {
        let m = message(&edit("mh  = 25.0", "mh  = -25.0"));
        assert!(m.contains("`mh`") && m.contains("-25"), "{m}");
        let m = message(&edit("delta = 2.8e-4", "delta = nan"));
        assert!(m.contains("`delta`"), "{m}");
        let m = message(&edit("C1  = 1000.0", "C1  = -inf"));
        assert!(m.contains("`C1`"), "{m}");
        // Zero damping is allowed.
        assert!(parse_params(&edit("C1  = 1000.0", "C1  = 0")).is_ok());
    }

    #[test]
    fn structure_errors() {
        assert!(matches!(
            parse_params("[stator]\nx = 1.0\n"),
            Err(HostError::MissingTable)
        ));
        assert!(matches!(
            parse_params("rotor = 1.0\n"),
            Err(HostError::NotATable { .. })
        ));
        let m = message(&format!("ml = 40.0\n{REFERENCE_TOML}"));
        assert_eq!(m, "key `ml` is outside the [rotor] table");
        assert!(matches!(
            parse_params("[rotor\n"),
            Err(HostError::Syntax { .. })
        ));
        // Duplicate keys are a TOML error.
        let m = message(&edit("ml  = 40.0", "ml  = 40.0\nml = 41.0"));
        assert!(m.starts_with("TOML syntax error"), "{m}");
        // Other tables are ignored.
        let text = format!("{REFERENCE_TOML}\n[sweep]\nstart = 800.0\n");
        assert_eq!(parse_params(&text).unwrap(), RotorParams::REFERENCE);
    }

    #[test]
    fn unreadable_file_names_the_path() {
        let path = Path::new("/nonexistent/dir/rotor.toml");
        let m = load_params(path).unwrap_err().to_string();
        assert!(m.contains("/nonexistent/dir/rotor.toml"), "{m}");
    }
}
