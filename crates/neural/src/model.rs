//! The MODEL file (SPEC): one file holding the network, its hyper-parameters, the normalisation
//! and, for `--resume`, the optimiser's state.
//!
//! Layout, little-endian: the magic `LSSIREN\0`, a u32 version (1), a u32 header length and that
//! many bytes of JSON ([`Header`]), the parameters as f32 in [`crate::SirenConfig::offset`]
//! order, then (when the header says so) Adam's step count as u64 and its two moment vectors
//! as f32, and last a CRC-32 of every byte before it.

use crate::adam::Adam;
use crate::cloud::Normalization;
use crate::loss::LossWeights;
use crate::siren::{Siren, SirenConfig};
use crate::train::TrainOptions;
use serde::{Deserialize, Serialize};

/// The file's first bytes.
pub const MAGIC: &[u8; 8] = b"LSSIREN\0";
/// The layout version written.
pub const VERSION: u32 = 1;

/// What the JSON header holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Header {
    /// The architecture.
    pub config: SirenConfig,
    /// The map from the cloud's coordinates to the network's.
    pub normalization: Normalization,
    /// How it was trained.
    pub training: TrainOptions,
    /// Steps taken.
    pub steps: u64,
    /// The last batch's loss.
    pub final_loss: f64,
    /// Whether the optimiser's state follows the parameters.
    pub optimizer: bool,
}

impl Header {
    /// The loss weights it was trained with.
    pub fn weights(&self) -> LossWeights {
        self.training.weights
    }
}

/// A model as read from or written to a file.
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    /// The header.
    pub header: Header,
    /// The network.
    pub net: Siren,
    /// The optimiser's state, when saved.
    pub adam: Option<Adam>,
}

/// Why bytes are not a model.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModelError {
    /// The magic is missing.
    #[error("not a levelsets SIREN model (no LSSIREN header)")]
    NotAModel,
    /// A version this build does not read.
    #[error("model file version {0}, this build reads version {VERSION}")]
    Version(u32),
    /// The file ends early.
    #[error("the file is truncated: {0}")]
    Truncated(String),
    /// The checksum disagrees.
    #[error("checksum mismatch (stored {stored:08x}, computed {computed:08x}): the file is corrupt")]
    Checksum {
        /// Stored in the file.
        stored: u32,
        /// Computed from its bytes.
        computed: u32,
    },
    /// The header is not the JSON expected.
    #[error("bad header: {0}")]
    Header(String),
    /// A parameter is NaN or infinite.
    #[error("parameter {0} is not finite")]
    NotFinite(usize),
}

fn put_f32s(out: &mut Vec<u8>, v: &[f32]) {
    out.reserve(v.len() * 4);
    for x in v {
        out.extend_from_slice(&x.to_le_bytes());
    }
}

impl Model {
    /// The file's bytes.
    pub fn to_bytes(&self) -> Vec<u8> {
        let header = Header { optimizer: self.adam.is_some(), ..self.header.clone() };
        let json = serde_json::to_vec(&header).expect("the header serialises");
        let mut out = Vec::new();
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&VERSION.to_le_bytes());
        out.extend_from_slice(&(json.len() as u32).to_le_bytes());
        out.extend_from_slice(&json);
        put_f32s(&mut out, &self.net.params);
        if let Some(a) = &self.adam {
            out.extend_from_slice(&a.t.to_le_bytes());
            put_f32s(&mut out, &a.m);
            put_f32s(&mut out, &a.v);
        }
        let crc = crc32fast::hash(&out);
        out.extend_from_slice(&crc.to_le_bytes());
        out
    }

    /// Reads a model, checking the magic, version, checksum, header and every parameter.
    pub fn from_bytes(bytes: &[u8]) -> Result<Model, ModelError> {
        if bytes.len() < 8 || &bytes[..8] != MAGIC {
            return Err(ModelError::NotAModel);
        }
        if bytes.len() < 20 {
            return Err(ModelError::Truncated(format!("{} bytes, the fixed header alone takes 16", bytes.len())));
        }
        let version = u32::from_le_bytes(bytes[8..12].try_into().expect("4 bytes"));
        if version != VERSION {
            return Err(ModelError::Version(version));
        }
        let (body, tail) = bytes.split_at(bytes.len() - 4);
        let stored = u32::from_le_bytes(tail.try_into().expect("4 bytes"));
        let computed = crc32fast::hash(body);
        let hlen = u32::from_le_bytes(bytes[12..16].try_into().expect("4 bytes")) as usize;
        if 16 + hlen > body.len() {
            return Err(ModelError::Truncated(format!(
                "the header claims {hlen} bytes, the file has {}",
                body.len() - 16
            )));
        }
        if stored != computed {
            return Err(ModelError::Checksum { stored, computed });
        }
        let header: Header =
            serde_json::from_slice(&body[16..16 + hlen]).map_err(|e| ModelError::Header(e.to_string()))?;
        header.config.validate().map_err(ModelError::Header)?;
        let nz = header.normalization;
        let finite = nz.scale.is_finite() && nz.scale > 0.0 && nz.centre.iter().all(|c| c.is_finite());
        if !finite {
            return Err(ModelError::Header("the normalisation is not a finite positive scale and centre".into()));
        }
        let p = header.config.parameters();
        let want = p * 4 + if header.optimizer { 8 + 8 * p } else { 0 };
        let data = &body[16 + hlen..];
        if data.len() != want {
            return Err(ModelError::Truncated(format!(
                "the header's network needs {want} bytes of parameters{}, the file has {}",
                if header.optimizer { " and optimiser state" } else { "" },
                data.len()
            )));
        }
        let f32s = |b: &[u8]| -> Vec<f32> {
            b.chunks_exact(4).map(|c| f32::from_le_bytes(c.try_into().expect("4"))).collect()
        };
        let params = f32s(&data[..4 * p]);
        if let Some(i) = params.iter().position(|x| !x.is_finite()) {
            return Err(ModelError::NotFinite(i));
        }
        let adam = header.optimizer.then(|| {
            let o = 4 * p;
            let t = u64::from_le_bytes(data[o..o + 8].try_into().expect("8"));
            let mut a = Adam::new(p, header.training.lr);
            a.t = t;
            a.m = f32s(&data[o + 8..o + 8 + 4 * p]);
            a.v = f32s(&data[o + 8 + 4 * p..]);
            a
        });
        let net = Siren { config: header.config, params };
        Ok(Model { header, net, adam })
    }
}
