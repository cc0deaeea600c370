//! How a ray's reading becomes observation numbers: the seam for a new sensor output.
//!
//! The sensor's geometry is one fan of sphere casts ([`crate::RaySensor`]); each ray
//! reports what it hit first and how far ([`RayHit`]). An encoding turns those readings
//! into the numbers the policy sees. The paper's (eq. 2) is [`PaperEncoding`]: a one-hot
//! `(void, obstacle, target)` and the distance over the ray length. Another encoding is
//! one file implementing [`RayEncoding`] and a registration ([`register_ray_encoding`],
//! as `crates/cli/tests/toy_sensor.rs` does from outside the crate); a config selects it
//! with `[sensor] encoding = "<name>"`, and the [`crate::EnvSpec`] (widths, bounds, names)
//! and everything built from it (networks, checkpoints, Python's spaces, ONNX) follow.

use crate::sensor::{HitKind, RayHit};
use std::sync::{LazyLock, RwLock};

/// Writes ray readings as observation numbers.
pub trait RayEncoding: Send + Sync + 'static {
    /// The name a config gives (`[sensor] encoding = "paper"`).
    fn name(&self) -> &'static str;
    /// One line on what it writes.
    fn summary(&self) -> &'static str;
    /// Names of the numbers written per ray, in order.
    fn features(&self) -> &'static [&'static str];
    /// `(low, high)` of each number of [`RayEncoding::features`], in the same order:
    /// every number written lies inside.
    fn bounds(&self) -> &'static [(f32, f32)];
    /// Writes `features().len()` numbers per reading of `hits` into `out` (exactly that
    /// long); `length` is the ray length, metres.
    fn encode(&self, hits: &[RayHit], length: f32, out: &mut [f32]);
}

/// The paper's eq. 2: `(1,0,0,0)` void, `(0,1,0,d)` obstacle, `(0,0,1,d)` target, with
/// `d = distance / length` clamped to `[0, 1]`.
#[derive(Debug)]
pub struct PaperEncoding;

impl RayEncoding for PaperEncoding {
    fn name(&self) -> &'static str {
        "paper"
    }
    fn summary(&self) -> &'static str {
        "the paper's eq. 2: one-hot (void, obstacle, target) and distance / length"
    }
    fn features(&self) -> &'static [&'static str] {
        &crate::spec::RAY_FEATURE_NAMES
    }
    fn bounds(&self) -> &'static [(f32, f32)] {
        &[(0.0, 1.0); crate::spec::RAY_FEATURES]
    }
    fn encode(&self, hits: &[RayHit], length: f32, out: &mut [f32]) {
        let inv = 1.0 / length;
        for (h, o) in hits.iter().zip(out.chunks_exact_mut(4)) {
            let d = (h.distance * inv).clamp(0.0, 1.0);
            let v = match h.kind {
                HitKind::Void => [1.0, 0.0, 0.0, 0.0],
                HitKind::Obstacle => [0.0, 1.0, 0.0, d],
                HitKind::Target => [0.0, 0.0, 1.0, d],
            };
            o.copy_from_slice(&v);
        }
    }
}

/// A registered encoding: what `[sensor] encoding` names. Copy, compared and hashed by
/// name, (de)serialised as the name.
#[derive(Clone, Copy)]
pub struct RayEncodingKind(&'static dyn RayEncoding);

impl RayEncodingKind {
    /// The paper's eq. 2 (the default).
    pub const PAPER: RayEncodingKind = RayEncodingKind(&PaperEncoding);

    /// The encoding behind the handle.
    pub fn encoding(self) -> &'static dyn RayEncoding {
        self.0
    }

    /// Its name.
    pub fn name(self) -> &'static str {
        self.0.name()
    }

    /// Whether this is the paper's encoding (the default, not written to configs).
    pub fn is_paper(&self) -> bool {
        self.name() == PaperEncoding.name()
    }

    /// Numbers per ray.
    pub fn width(self) -> usize {
        self.0.features().len()
    }

    /// The registered encoding of this name.
    pub fn parse(name: &str) -> Result<Self, crate::error::ConfigError> {
        let all = registered_ray_encodings();
        all.iter()
            .find(|e| e.name() == name)
            .map(|e| Self(*e))
            .ok_or_else(|| {
                let names: Vec<&str> = all.iter().map(|e| e.name()).collect();
                crate::error::ConfigError::new(
                    "sensor.encoding",
                    name,
                    format!("expected one of {}", names.join(", ")),
                )
            })
    }
}

impl Default for RayEncodingKind {
    fn default() -> Self {
        Self::PAPER
    }
}

impl PartialEq for RayEncodingKind {
    fn eq(&self, other: &Self) -> bool {
        self.name() == other.name()
    }
}
impl Eq for RayEncodingKind {}

impl std::hash::Hash for RayEncodingKind {
    fn hash<H: std::hash::Hasher>(&self, h: &mut H) {
        self.name().hash(h)
    }
}

impl std::fmt::Debug for RayEncodingKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl serde::Serialize for RayEncodingKind {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

impl<'de> serde::Deserialize<'de> for RayEncodingKind {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let s = String::deserialize(d)?;
        RayEncodingKind::parse(&s).map_err(|e| serde::de::Error::custom(e.reason))
    }
}

static REGISTRY: LazyLock<RwLock<Vec<&'static dyn RayEncoding>>> =
    LazyLock::new(|| RwLock::new(vec![&PaperEncoding]));

/// Every registered encoding: the paper's, then those added by [`register_ray_encoding`].
pub fn registered_ray_encodings() -> Vec<&'static dyn RayEncoding> {
    REGISTRY.read().unwrap_or_else(|e| e.into_inner()).clone()
}

/// Why an encoding could not be registered.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum RegisterEncodingError {
    /// An encoding of this name is registered already.
    #[error("a ray encoding named `{0}` is registered already")]
    Taken(&'static str),
    /// Its feature names and bounds differ in length, or it writes no number.
    #[error("ray encoding `{0}`: features and bounds must be equally long and not empty")]
    Widths(&'static str),
}

/// Adds an encoding defined outside this crate; configs may then name it. Once per name.
pub fn register_ray_encoding(
    e: &'static dyn RayEncoding,
) -> Result<RayEncodingKind, RegisterEncodingError> {
    if e.features().is_empty() || e.features().len() != e.bounds().len() {
        return Err(RegisterEncodingError::Widths(e.name()));
    }
    let mut reg = REGISTRY.write().unwrap_or_else(|e| e.into_inner());
    if reg.iter().any(|x| x.name() == e.name()) {
        return Err(RegisterEncodingError::Taken(e.name()));
    }
    reg.push(e);
    Ok(RayEncodingKind(e))
}
