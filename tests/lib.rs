//! Shared helpers of the cross-crate integration tests.

use dualrub::params_file::REFERENCE_TOML;

/// The reference parameter file with the first occurrence of `from`
/// replaced by `to` (panics if `from` does not occur).
pub fn edited_reference(from: &str, to: &str) -> String {
    assert!(REFERENCE_TOML.contains(from), "{from:?} not in rotor.toml");
    REFERENCE_TOML.replacen(from, to, 1)
}

/// The reference parameter file without the line defining `key`.
pub fn reference_without(key: &str) -> String {
    REFERENCE_TOML
        .lines()
        .filter(|l| l.split('=').next().map(str::trim) != Some(key))
        .map(|l| format!("{l}\n"))
        .collect()
}
