//! JSON reports (`--report r.json`): serialised with serde, snake_case fields, SI/texel units,
//! written atomically.

use crate::error::CliError;
use std::path::Path;

/// Writes `value` as pretty JSON to `path` atomically.
pub fn write_report<T: serde::Serialize>(path: &Path, value: &T) -> Result<(), CliError> {
    Ok(kiln::report::write_json(path, value)?)
}
