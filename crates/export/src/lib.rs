//! Exporters: an [`Animation`] in, a file out. Each format is one module with one [`Exporter`].

use std::io::Write;

use xsheet_core::{Animation, Error};

// One module per format; each adds itself to EXPORTERS below.

/// Options that some exporters read.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct ExportOptions {
    /// Moho `.dat`: write Preston Blair shape names (`AI`, `MBP`, `rest`...) instead of keyframe
    /// numbers.
    pub preston_blair: bool,
}

/// A file format for animations.
pub trait Exporter: Sync {
    /// The name `--format` takes (`"json"`, `"rhubarb-tsv"`).
    fn name(&self) -> &'static str;
    /// A one-line description for `--help`.
    fn description(&self) -> &'static str;
    /// Writes the animation.
    fn write(
        &self,
        animation: &Animation,
        options: &ExportOptions,
        out: &mut dyn Write,
    ) -> Result<(), Error>;
}

/// Every exporter.
pub fn exporters() -> &'static [&'static dyn Exporter] {
    EXPORTERS
}

/// The exporter with this name.
pub fn exporter_for(name: &str) -> Result<&'static dyn Exporter, Error> {
    EXPORTERS
        .iter()
        .copied()
        .find(|e| e.name().eq_ignore_ascii_case(name))
        .ok_or_else(|| {
            Error::Config(format!(
                "unknown output format '{name}' (known: {})",
                EXPORTERS.iter().map(|e| e.name()).collect::<Vec<_>>().join(", ")
            ))
        })
}

static EXPORTERS: &[&dyn Exporter] = &[];
