//! Inside or outside: ray parity (closed meshes) and the generalized winding number (any mesh),
//! its certified hierarchical evaluation, the bound on its slope near an open mesh's boundary,
//! the cap that closes an open mesh, and the walk that carries the closed winding number from
//! point to point.

pub mod boundary;
pub mod cap;
pub mod cap_lattice;
pub mod parity;
pub mod walk;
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
    /// Parity on closed, consistently oriented meshes that do not pass through themselves;
    /// winding otherwise (see [`SignFacts`]).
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

/// What `Auto` decides by: ray parity tells inside from outside only on a closed surface that
/// is consistently oriented and does not pass through itself (where two parts overlap, a point
/// inside both crosses the surface an even number of times; its winding number is 2).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SignFacts {
    /// No boundary and no non-manifold edge.
    pub closed: bool,
    /// Every manifold edge is traversed once each way.
    pub consistently_oriented: bool,
    /// Some two non-adjacent triangles intersect (`false` when not looked for: an open or
    /// inconsistently oriented mesh takes winding numbers anyway).
    pub self_intersecting: bool,
}

impl SignFacts {
    /// What the topology says (`self_intersecting` not yet known: false).
    pub fn of(topology: &crate::mesh::topology::EdgeCounts) -> SignFacts {
        SignFacts {
            closed: topology.closed,
            consistently_oriented: topology.inconsistent_edges == 0,
            self_intersecting: false,
        }
    }

    /// Whether ray parity is valid.
    pub fn parity_valid(&self) -> bool {
        self.closed && self.consistently_oriented && !self.self_intersecting
    }

    /// Why `Auto` chose what it chose, in a few words ("the mesh is closed", …).
    pub fn reason(&self) -> &'static str {
        if !self.closed {
            "the mesh is open"
        } else if !self.consistently_oriented {
            "the mesh is inconsistently oriented"
        } else if self.self_intersecting {
            "the mesh intersects itself"
        } else {
            "the mesh is closed"
        }
    }
}

impl SignMethod {
    /// `Auto` resolved by `facts`: parity where it is valid, winding numbers elsewhere.
    pub fn resolve(self, facts: &SignFacts) -> SignMethod {
        match self {
            SignMethod::Auto if facts.parity_valid() => SignMethod::Parity,
            SignMethod::Auto => SignMethod::Winding,
            m => m,
        }
    }
}
