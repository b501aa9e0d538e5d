//! The built-in panel specs, by name, and loading a spec from a path.
//!
//! The specs themselves live in the IR crate ([`panelshield_ir::builtin`]),
//! so an integrator gets them without this crate's benchmark dataset; this
//! module adds loading by path for the CLI and the benchmark.

use panelshield_ir::{Diagnostics, Panel, builtin};

/// Name and TOML text of every built-in panel.
pub const BUILTIN: &[(&str, &str)] = builtin::BUILTIN;

/// The names of the built-in panels.
pub fn names() -> impl Iterator<Item = &'static str> {
    builtin::NAMES.into_iter()
}

/// The TOML text of a built-in panel.
pub fn builtin_source(name: &str) -> Option<&'static str> {
    builtin::source(name)
}

/// Why a panel could not be loaded.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum LoadError {
    /// Neither a built-in name nor a readable file.
    #[error("unknown panel `{name}`: not a built-in panel ({}) and not a readable file: {io}", names().collect::<Vec<_>>().join(", "))]
    Unknown {
        /// What was asked for.
        name: String,
        /// The I/O error reading it as a path.
        io: std::io::Error,
    },
    /// The spec has diagnostics.
    #[error("{0}")]
    Invalid(Diagnostics),
}

/// Load a panel by built-in name (`vfd`) or by path to a TOML spec.
pub fn load(name_or_path: &str) -> Result<Panel, LoadError> {
    if let Some(loaded) = builtin::load(name_or_path) {
        return loaded.map_err(LoadError::Invalid);
    }
    let text = std::fs::read_to_string(name_or_path).map_err(|io| LoadError::Unknown {
        name: name_or_path.to_string(),
        io,
    })?;
    Panel::from_toml(name_or_path, &text).map_err(LoadError::Invalid)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_builtin_loads() {
        for name in names() {
            if let Err(e) = load(name) {
                panic!("built-in panel {name} does not load:\n{e}");
            }
        }
    }

    #[test]
    fn unknown_names_are_reported() {
        let e = load("no_such_panel").unwrap_err().to_string();
        assert!(
            e.contains("unknown panel `no_such_panel`") && e.contains("vfd"),
            "{e}"
        );
    }
}
