//! Inside or outside: ray parity (closed meshes) and the generalized winding number (any mesh).

pub mod boundary;
pub mod parity;
pub mod winding;

use std::fmt;
use std::str::FromStr;

/// How the sign of a distance is decided.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SignMethod {
    /// Ray parity with three watertight rays and a majority vote (closed meshes).
    Parity,
    /// Hierarchical generalized winding number > 0.5 (open, non-manifold, self-intersecting).
    Winding,
    /// Parity on closed meshes, winding otherwise.
    Auto,
}

impl FromStr for SignMethod {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "parity" => Ok(SignMethod::Parity),
            "winding" => Ok(SignMethod::Winding),
            "auto" => Ok(SignMethod::Auto),
            _ => Err(format!("unknown sign method '{s}' (auto, parity or winding)")),
        }
    }
}

impl fmt::Display for SignMethod {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            SignMethod::Parity => "parity",
            SignMethod::Winding => "winding",
            SignMethod::Auto => "auto",
        })
    }
}

impl SignMethod {
    /// `Auto` resolved for a mesh that is (or is not) closed.
    pub fn resolve(self, closed: bool) -> SignMethod {
        match self {
            SignMethod::Auto if closed => SignMethod::Parity,
            SignMethod::Auto => SignMethod::Winding,
            m => m,
        }
    }
}
