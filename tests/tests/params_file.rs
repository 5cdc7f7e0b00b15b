//! Parameter files (host) against the core's parameter set and validation.

use std::path::Path;

use dualrub::params_file::{load_params, parse_model, parse_params, REFERENCE_TOML};
use dualrub::HostError;
use dualrub_core::{Field, RotorModel, RotorParams};
use dualrub_tests::{edited_reference, reference_without};

#[test]
fn embedded_toml_is_the_core_reference() {
    assert_eq!(
        parse_params(REFERENCE_TOML).unwrap(),
        RotorParams::REFERENCE
    );
    assert_eq!(
        parse_model(REFERENCE_TOML).unwrap(),
        RotorModel::reference()
    );
}

#[test]
fn shipped_file_parses_to_the_reference() {
    let shipped = Path::new(env!("CARGO_MANIFEST_DIR")).join("../host/data/rotor.toml");
    assert_eq!(load_params(&shipped).unwrap(), RotorParams::REFERENCE);
    assert_eq!(std::fs::read_to_string(&shipped).unwrap(), REFERENCE_TOML);
    assert!(REFERENCE_TOML.contains("Fu et al."), "attribution kept");
}

#[test]
fn every_field_is_a_required_key() {
    for field in Field::ALL {
        let err = parse_params(&reference_without(field.name())).unwrap_err();
        let msg = err.to_string();
        assert!(
            msg.contains(&format!("`{}`", field.name())),
            "{field}: {msg}"
        );
        assert!(
            matches!(err, HostError::MissingKeys { .. }),
            "{field}: {msg}"
        );
    }
}

#[test]
fn every_field_is_validated_through_the_core() {
    for field in Field::ALL {
        let text = format!(
            "[rotor]\n{}",
            Field::ALL
                .iter()
                .map(|f| {
                    let v = if *f == field {
                        -1.0
                    } else {
                        RotorParams::REFERENCE.get(*f)
                    };
                    format!("{} = {v:e}\n", f.name())
                })
                .collect::<String>()
        );
        let err = parse_params(&text).unwrap_err();
        assert!(
            matches!(err, HostError::InvalidParams(dualrub_core::Error::InvalidParameter { field: f, .. }) if f == field),
            "{field}: {err}"
        );
        assert!(
            err.to_string().contains(&format!("`{}`", field.name())),
            "{err}"
        );
    }
}

#[test]
fn keys_are_case_sensitive() {
    let err = parse_params(&edited_reference("Jdl =", "jdl =")).unwrap_err();
    let msg = err.to_string();
    assert!(
        msg.contains("unknown key `jdl`") && msg.contains("`Jdl`"),
        "{msg}"
    );
}

#[test]
fn modified_values_reach_the_model() {
    let params = parse_params(&edited_reference("mu  = 0.25", "mu  = 0")).unwrap();
    assert_eq!(params.mu, 0.0);
    let expected = RotorParams {
        mu: 0.0,
        ..RotorParams::REFERENCE
    };
    assert_eq!(params, expected);
}

#[test]
fn file_errors_name_the_path() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"));
    let path = dir.join("params-file-negative-mh.toml");
    std::fs::write(&path, edited_reference("mh  = 25.0", "mh  = -25.0")).unwrap();
    let msg = load_params(&path).unwrap_err().to_string();
    assert!(
        msg.contains("params-file-negative-mh.toml") && msg.contains("`mh`"),
        "{msg}"
    );
    let missing = dir.join("params-file-absent.toml");
    let msg = load_params(&missing).unwrap_err().to_string();
    assert!(msg.contains("params-file-absent.toml"), "{msg}");
}
