//! What a strength model's file contributes to the material loader ([`super::library`]): the
//! schema of its table in a material file and how that table becomes the model's strength
//! and damage. A new model supplies one [`ModelTable`] in its own file and names it in
//! [`super::ModelName::table`]; the loader, the schema walk and the error messages follow.

use super::{Damage, Strength};

/// Type of a key in a material file.
#[derive(Clone, Copy, Debug)]
pub enum Kind {
    /// A finite number (integer or float).
    Number,
    /// A string.
    Text,
    /// One of these strings.
    Choice(&'static [&'static str]),
    /// A sub-table, with its own schema.
    Table,
}

/// The keys of one table: (key, kind, required).
pub type Spec = &'static [(&'static str, Kind, bool)];

/// An error of a model's table: (key relative to the model's table, reason). The loader
/// prefixes the model's name (`"damage.d3"` → `"johnson-cook.damage.d3"`).
pub type TableError = (String, String);

/// A strength model's table in a material file.
pub struct ModelTable {
    /// The schema of the model's table (path `""`) and of its sub-tables (`"damage"`).
    pub schema: &'static [(&'static str, Spec)],
    /// Range checks of the table, already checked against `schema` (run for every model
    /// table a file has, selected or not).
    pub check: fn(&toml::Value) -> Result<(), TableError>,
    /// Builds the model from its table (after `check`).
    pub build: fn(&toml::Value) -> Result<(Strength, Damage), TableError>,
}

impl ModelTable {
    /// The spec of the sub-table at `path` (`""`: the model's table itself).
    pub fn spec(&self, path: &str) -> Option<Spec> {
        self.schema.iter().find(|(p, _)| *p == path).map(|(_, s)| *s)
    }
}

/// The typed form of a model's table (serde, unknown keys refused).
pub fn typed<T: serde::de::DeserializeOwned>(table: &toml::Value) -> Result<T, TableError> {
    table.clone().try_into().map_err(|e: toml::de::Error| (String::new(), e.message().trim().to_string()))
}

/// `v > 0`, or the error for `key`.
pub fn positive(key: &str, v: f64) -> Result<(), TableError> {
    if v > 0.0 {
        Ok(())
    } else {
        Err((key.to_string(), format!("must be > 0, got {v}")))
    }
}

/// `v ≥ 0`, or the error for `key`.
pub fn non_negative(key: &str, v: f64) -> Result<(), TableError> {
    if v >= 0.0 {
        Ok(())
    } else {
        Err((key.to_string(), format!("must be ≥ 0, got {v}")))
    }
}
