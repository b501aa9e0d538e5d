//! The built-in panel specs: the paper's three panel families, compiled
//! into the crate so an integrator can load them by name without the
//! benchmark crate or a file on disk.
//!
//! | name | panel |
//! |---|---|
//! | `vfd` | variable-frequency drive (the case study) |
//! | `pms` | generator power-management switchboard |
//! | `hcu` | hydraulic control unit |
//!
//! The text is only linked into a binary that uses it.
//!
//! ```
//! use panelshield_ir::{Panel, builtin};
//!
//! let vfd = Panel::builtin("vfd").unwrap();
//! assert_eq!(vfd.name(), "vfd");
//! assert_eq!(builtin::NAMES, ["vfd", "pms", "hcu"]);
//! assert!(Panel::builtin("no_such_panel").is_none());
//! ```

use std::borrow::Cow;

use crate::diag::Diagnostics;
use crate::spec::Panel;

/// Name and TOML text of every built-in panel.
pub const BUILTIN: &[(&str, &str)] = &[
    ("vfd", include_str!("../panels/vfd.toml")),
    ("pms", include_str!("../panels/pms.toml")),
    ("hcu", include_str!("../panels/hcu.toml")),
];

/// The names of the built-in panels, in [`BUILTIN`] order.
pub const NAMES: [&str; 3] = ["vfd", "pms", "hcu"];

/// The TOML text of a built-in panel, `None` for another name.
pub fn source(name: &str) -> Option<&'static str> {
    BUILTIN.iter().find(|(n, _)| *n == name).map(|(_, s)| *s)
}

/// The file name diagnostics of a built-in spec use (`<builtin:vfd>`).
pub fn file_name(name: &str) -> String {
    format!("<builtin:{name}>")
}

/// Load a built-in panel: `None` for an unknown name. The shipped specs
/// load without diagnostics (a test checks every one); the `Result` is
/// there because loading validates as for any spec.
pub fn load(name: &str) -> Option<Result<Panel, Diagnostics>> {
    source(name).map(|src| Panel::from_toml(&file_name(name), src))
}

/// The file name (for diagnostics) and text of a built-in panel by name,
/// or of a spec file by path: what [`Panel::load`] reads, for a loader
/// that validates further.
///
/// # Errors
/// [`LoadError::Unknown`] when `name_or_path` is neither.
pub fn read_spec(name_or_path: &str) -> Result<(String, Cow<'static, str>), LoadError> {
    if let Some(src) = source(name_or_path) {
        return Ok((file_name(name_or_path), Cow::Borrowed(src)));
    }
    let text = std::fs::read_to_string(name_or_path).map_err(|io| LoadError::Unknown {
        name: name_or_path.to_string(),
        io,
    })?;
    Ok((name_or_path.to_string(), Cow::Owned(text)))
}

/// Why [`Panel::load`] could not load a panel.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum LoadError {
    /// Neither a built-in name nor a readable file.
    #[error("unknown panel `{}`: not a built-in panel ({}) and not a readable file: {io}", crate::text::escape(name), NAMES.join(", "))]
    Unknown {
        /// What was asked for.
        name: String,
        /// The I/O error reading it as a path.
        io: std::io::Error,
    },
    /// The spec has diagnostics (every one, located).
    #[error("{0}")]
    Invalid(Diagnostics),
}

impl Panel {
    /// Load a panel by built-in name (`vfd`, `pms`, `hcu`) or by path to a
    /// TOML spec; a spec is validated as a whole ([`Panel::from_toml`]).
    ///
    /// ```
    /// use panelshield_ir::Panel;
    ///
    /// assert_eq!(Panel::load("pms").unwrap().name(), "pms");
    /// let e = Panel::load("no/such/spec.toml").unwrap_err().to_string();
    /// assert!(e.contains("unknown panel `no/such/spec.toml`"), "{e}");
    /// ```
    pub fn load(name_or_path: &str) -> Result<Panel, LoadError> {
        let (file, text) = read_spec(name_or_path)?;
        Panel::from_toml(&file, &text).map_err(LoadError::Invalid)
    }

    /// A built-in panel by name (`vfd`, `pms`, `hcu`; see
    /// [`crate::builtin`]), `None` for another name.
    ///
    /// # Panics
    ///
    /// Never for the shipped specs: each is loaded by this crate's tests.
    /// A spec edited into an invalid state panics here with its
    /// diagnostics rather than returning a half-built panel.
    pub fn builtin(name: &str) -> Option<Panel> {
        load(name)
            .map(|r| r.unwrap_or_else(|d| panic!("built-in panel `{name}` does not load:\n{d}")))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_builtin_loads_and_names_agree() {
        assert_eq!(NAMES.len(), BUILTIN.len());
        for (name, (n, _)) in NAMES.iter().zip(BUILTIN) {
            assert_eq!(name, n);
            match load(name) {
                Some(Ok(p)) => assert_eq!(p.name(), *name),
                Some(Err(d)) => panic!("built-in panel {name} does not load:\n{d}"),
                None => panic!("{name} missing"),
            }
        }
        assert!(load("VFD").is_none() && source("").is_none());
    }
}
