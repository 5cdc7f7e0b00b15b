//! Rotor parameter files: the `[rotor]` table of a TOML file such as
//! `host/data/rotor.toml`.
//!
//! Rules:
//!
//! * every key of [`Field::ALL`] (spelled as [`Field::name`], case-sensitive:
//!   `ml`, `Jdl`, `Kc`, `delta`, `lam`, …) must be present — all missing
//!   keys are named in one error;
//! * a key of `[rotor]` that is not a parameter is an error naming the key
//!   (with a hint when it only differs in case);
//! * values are TOML floats or integers (integers are converted to `f64`);
//!   anything else is an error naming the key;
//! * the assembled parameters must then pass [`RotorModel::new`], whose
//!   error names the offending field;
//! * top-level keys outside any table are errors; other top-level tables
//!   are ignored (reserved for sections read by other tools).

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
            let hint = Field::ALL
                .iter()
                .map(|f| f.name())
                .find(|name| name.eq_ignore_ascii_case(key));
            return Err(HostError::UnknownKey {
                key: key.clone(),
                hint,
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
