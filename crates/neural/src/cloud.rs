//! The training data: an oriented point cloud mapped into the network's frame, where the cloud's
//! box is centred and its largest side spans [−1, 1] (SPEC's MODEL convention).

use glam::Vec3;
use serde::{Deserialize, Serialize};

/// The map from the cloud's coordinates to the network's: x_n = (x − centre)·scale.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Normalization {
    /// The box centre, in cloud units.
    pub centre: [f32; 3],
    /// 2 / (the box's largest side).
    pub scale: f32,
}

impl Normalization {
    /// The map for points spanning `min..max`.
    pub fn for_box(min: Vec3, max: Vec3) -> Normalization {
        let side = (max - min).max_element();
        let scale = if side > 0.0 { 2.0 / side } else { 1.0 };
        Normalization { centre: ((min + max) * 0.5).to_array(), scale }
    }

    /// A cloud-frame point in the network's frame.
    pub fn forward(&self, p: Vec3) -> Vec3 {
        (p - Vec3::from(self.centre)) * self.scale
    }

    /// A network-frame point in the cloud's frame.
    pub fn inverse(&self, p: Vec3) -> Vec3 {
        p / self.scale + Vec3::from(self.centre)
    }
}

/// Why a cloud cannot be trained on.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CloudError {
    /// No point with a usable normal.
    #[error("no point has a non-zero, finite normal (the SDF fit needs an oriented cloud)")]
    NoNormals,
    /// A coordinate is not finite.
    #[error("point {0} has a coordinate that is not finite")]
    NotFinite(usize),
    /// All points coincide.
    #[error("all points coincide: the cloud spans no box")]
    Degenerate,
}

/// An oriented cloud in the network's frame, unit normals.
#[derive(Debug, Clone)]
pub struct NormalizedCloud {
    /// The map from the cloud's frame.
    pub normalization: Normalization,
    /// Positions in [−1, 1]³, flat (x, y, z per point).
    pub points: Vec<f32>,
    /// Unit normals, flat.
    pub normals: Vec<f32>,
    /// Points left out for a zero or non-finite normal.
    pub dropped: usize,
}

impl NormalizedCloud {
    /// Maps `cloud` (position, normal pairs) into the network's frame.
    pub fn new(cloud: &[(Vec3, Vec3)]) -> Result<NormalizedCloud, CloudError> {
        if let Some(i) = cloud.iter().position(|(p, _)| !p.is_finite()) {
            return Err(CloudError::NotFinite(i));
        }
        let (mut min, mut max) = (Vec3::INFINITY, Vec3::NEG_INFINITY);
        for (p, _) in cloud {
            min = min.min(*p);
            max = max.max(*p);
        }
        if cloud.is_empty() || (max - min).max_element() <= 0.0 {
            return Err(CloudError::Degenerate);
        }
        let normalization = Normalization::for_box(min, max);
        let (mut points, mut normals, mut dropped) = (Vec::new(), Vec::new(), 0);
        for (p, n) in cloud {
            let len = n.length();
            if !(len.is_finite() && len > 0.0) {
                dropped += 1;
                continue;
            }
            points.extend(normalization.forward(*p).to_array());
            normals.extend((*n / len).to_array());
        }
        if points.is_empty() {
            return Err(CloudError::NoNormals);
        }
        Ok(NormalizedCloud { normalization, points, normals, dropped })
    }

    /// Number of oriented points.
    pub fn len(&self) -> usize {
        self.points.len() / 3
    }

    /// Whether it holds no point.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }
}
