//! Deserialisers of the document names (see `output.rs`).

use std::collections::BTreeMap;

use dualrub_core::Field;
use serde::{Deserialize, Deserializer};

fn field(name: &str) -> Result<&'static str, String> {
    Field::from_name(name)
        .map(Field::name)
        .ok_or_else(|| format!("unknown parameter `{name}`"))
}

/// A parameter name ([`Field::name`]).
pub fn field_name<'de, D: Deserializer<'de>>(d: D) -> Result<&'static str, D::Error> {
    field(&String::deserialize(d)?).map_err(serde::de::Error::custom)
}

/// A curve name ([`crate::pai::curve_name`]).
pub fn curve<'de, D: Deserializer<'de>>(d: D) -> Result<&'static str, D::Error> {
    let name = String::deserialize(d)?;
    crate::pai::rotor_of_curve(&name)
        .map(crate::pai::curve_name)
        .ok_or_else(|| serde::de::Error::custom(format!("unknown rotor `{name}`")))
}

/// A map from parameter names.
pub fn parameter_map<'de, D: Deserializer<'de>>(
    d: D,
) -> Result<BTreeMap<&'static str, f64>, D::Error> {
    BTreeMap::<String, f64>::deserialize(d)?
        .into_iter()
        .map(|(k, v)| Ok((field(&k).map_err(serde::de::Error::custom)?, v)))
        .collect()
}
