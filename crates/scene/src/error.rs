//! The one error type of the crate.

/// Why a scene could not be loaded.
///
/// Every variant prints on one line as `{path}: {what}` (TOML errors as
/// `{path}:{line}:{column}: {what}`), where `path` is the file that was being read (for the
/// in-memory entry points, the `name` they were given).
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    /// A file could not be read.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// The file is malformed or describes something invalid (bad accessor, index out of range,
    /// negative radius, ...).
    #[error("{path}: {message}")]
    Invalid {
        /// The file.
        path: String,
        /// What is wrong.
        message: String,
    },
    /// A TOML scene file is malformed or invalid at a known place.
    #[error("{path}:{line}:{column}: {message}")]
    Toml {
        /// The file.
        path: String,
        /// 1-based line of the offending key or value.
        line: usize,
        /// 1-based column (in characters) of the offending key or value.
        column: usize,
        /// What is wrong.
        message: String,
    },
    /// A glTF file lists, in `extensionsRequired`, an extension that this loader does not
    /// implement (glTF 2.0 §3.12: a loader must then refuse the asset).
    #[error("{path}: requires the glTF extension {extension}, which veach does not support")]
    UnsupportedExtension {
        /// The file.
        path: String,
        /// The extension's name, e.g. `KHR_draco_mesh_compression`.
        extension: String,
    },
    /// The file's type (its extension) is not one of `.gltf`, `.glb`, `.obj`, `.toml`.
    #[error("{path}: unknown scene format (expected .gltf, .glb, .obj or .toml)")]
    UnknownFormat {
        /// The file.
        path: String,
    },
}

impl SceneError {
    /// A [`SceneError::Invalid`] for `path`; newlines in `message` become spaces so that the
    /// error stays on one line.
    pub(crate) fn invalid(path: &str, message: impl Into<String>) -> Self {
        SceneError::Invalid {
            path: path.to_owned(),
            message: one_line(message.into()),
        }
    }

    /// The path (or name) of the file the error is about.
    pub fn path(&self) -> &str {
        match self {
            SceneError::Io { path, .. }
            | SceneError::Invalid { path, .. }
            | SceneError::Toml { path, .. }
            | SceneError::UnsupportedExtension { path, .. }
            | SceneError::UnknownFormat { path } => path,
        }
    }
}

/// `s` with every run of line breaks replaced by a single space.
pub(crate) fn one_line(s: String) -> String {
    if !s.contains(['\n', '\r']) {
        return s;
    }
    s.split(['\n', '\r'])
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join(" ")
}
