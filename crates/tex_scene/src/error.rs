//! Scene errors: every message names the scene file and, where there is one, the JSON
//! path of the offending value (`planes[2].u_axis`).

use std::fmt;
use std::path::PathBuf;

/// What went wrong, for callers that branch on it (tests, the CLI's exit codes).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ErrorKind {
    /// The scene file could not be read.
    Read,
    /// Not well-formed JSON, or truncated (the message carries line and column).
    Syntax,
    /// `version` missing or not one this build reads.
    Version,
    /// Well-formed JSON that does not match the schema (wrong type, unknown or missing
    /// field, unknown variant, number out of range; with line and column).
    Schema,
    /// Matches the schema but violates a rule (non-unit axis, polygon off its plane...).
    Invalid,
    /// A texture could not be built (missing or broken PNG, not a power of two, ...).
    Texture,
}

/// A scene that cannot be loaded.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}", self.render())]
pub struct SceneError {
    /// The scene file (or the label given to [`crate::Scene::from_json_str`]).
    pub file: PathBuf,
    /// JSON path of the offending value, e.g. `planes[2].u_axis`; empty for the whole
    /// document.
    pub path: String,
    pub kind: ErrorKind,
    /// What is wrong, without file or path.
    pub message: String,
}

impl SceneError {
    pub(crate) fn new(
        file: impl Into<PathBuf>,
        path: impl Into<String>,
        kind: ErrorKind,
        message: impl Into<String>,
    ) -> SceneError {
        SceneError { file: file.into(), path: path.into(), kind, message: message.into() }
    }

    fn render(&self) -> String {
        let mut s = String::new();
        use fmt::Write;
        let _ = write!(s, "{}: ", self.file.display());
        if !self.path.is_empty() {
            let _ = write!(s, "{}: ", self.path);
        }
        s.push_str(&self.message);
        s
    }
}
