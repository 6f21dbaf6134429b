//! The one error type of every mesh and point-cloud reader and writer.

use std::fmt;
use std::path::{Path, PathBuf};

/// Where in a file a problem was found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Location {
    /// 1-based line number of a text file.
    Line(usize),
    /// 0-based byte offset into a binary file.
    Byte(u64),
}

/// A file that could not be read or written, with the place and the reason.
///
/// Displays as `path: line 12: what was wrong` (or `byte 84:`), the form every command prints.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MeshIoError {
    /// The file concerned (empty when parsing from memory).
    pub path: PathBuf,
    /// Where in the file, when known.
    pub at: Option<Location>,
    /// What was wrong, in words.
    pub msg: String,
}

impl MeshIoError {
    /// An error at a line of a text file.
    pub fn line(line: usize, msg: impl Into<String>) -> Self {
        Self { path: PathBuf::new(), at: Some(Location::Line(line)), msg: msg.into() }
    }
    /// An error at a byte offset of a binary file.
    pub fn byte(offset: u64, msg: impl Into<String>) -> Self {
        Self { path: PathBuf::new(), at: Some(Location::Byte(offset)), msg: msg.into() }
    }
    /// An error about the whole file.
    pub fn whole(msg: impl Into<String>) -> Self {
        Self { path: PathBuf::new(), at: None, msg: msg.into() }
    }
    /// The same error, naming `path`.
    pub fn in_file(mut self, path: &Path) -> Self {
        self.path = path.to_path_buf();
        self
    }
}

impl fmt::Display for MeshIoError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if !self.path.as_os_str().is_empty() {
            write!(f, "{}: ", self.path.display())?;
        }
        match self.at {
            Some(Location::Line(l)) => write!(f, "line {l}: ")?,
            Some(Location::Byte(b)) => write!(f, "byte {b}: ")?,
            None => {}
        }
        f.write_str(&self.msg)
    }
}

impl std::error::Error for MeshIoError {}

/// Result of the readers and writers.
pub type IoResult<T> = Result<T, MeshIoError>;
