//! Network bodies: what turns an observation into the features the actor and critic
//! heads read, behind one trait, so adding a body is a new file and one registration.
//!
//! A body is a plan (shapes and offsets into the model's flat parameter buffer, built
//! once by its [`BodyEntry::build`]) that implements [`Body`] for every [`Real`], and
//! owns its scratch through a [`BodyCache`] it creates and downcasts itself. Bodies are
//! chosen by name in a [`BodyConfig`] (`kind = "omi"` plus the body's own options, e.g.
//! in a TOML `[net]` table), looked up in a global registry: the built-in `omi` and
//! `mlp`, plus whatever a program adds with [`register_body`]. The gradient-check
//! harness ([`crate::gradcheck`]) and the PyTorch golden test run over every registered
//! body with its [`BodyEntry::example`] options.
//!
//! # Adding a body
//! 1. A file with an options struct (`serde`, `deny_unknown_fields`), a plan struct, and
//!    `impl<T: Real> Body<T> for Plan` (forward for one step and for a sequence,
//!    backward through the sequence, deterministic initialisation).
//! 2. A `static ENTRY: BodyEntry` and one line in [`builtin_entries`] (or a call of
//!    [`register_body`] from outside this crate).

pub mod mlp;
pub mod omi;

use crate::params::{LayoutBuilder, StepParams};
use crate::real::Real;
use crate::NetError;
use rand_pcg::Pcg64Mcg;
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use serde_json::{Map, Value};
use std::any::Any;
use std::sync::{LazyLock, RwLock};

/// What a body reads: the observation is `[ray_dim ray readings | state_dim state]`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BodyInput {
    /// Leading observation entries that are ray readings.
    pub ray_dim: usize,
    /// Trailing observation entries that are the UAV state (the map window included).
    pub state_dim: usize,
    /// Of `state_dim`, the trailing entries that are the map window (0 without one).
    pub map_dim: usize,
}

impl BodyInput {
    /// Numbers per observation.
    pub fn obs_dim(&self) -> usize {
        self.ray_dim + self.state_dim
    }
}

/// Scratch of one body: each body keeps its own buffer type in it and downcasts with
/// [`BodyCache::get`] (a cache last used by another body is simply replaced), so the
/// model's caches hold only what the model's body needs.
#[derive(Default)]
pub struct BodyCache(Option<Box<dyn Any + Send>>);

impl std::fmt::Debug for BodyCache {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("BodyCache")
    }
}

impl BodyCache {
    /// The cache as a `C`, created with `C::default()` if it holds something else.
    pub fn get<C: Default + Send + 'static>(&mut self) -> &mut C {
        let is_c = self.0.as_ref().is_some_and(|b| b.is::<C>());
        if !is_c {
            self.0 = Some(Box::new(C::default()));
        }
        self.0
            .as_mut()
            .and_then(|b| b.downcast_mut::<C>())
            .expect("just made a C")
    }

    /// The cache as a `C`, if that is what it holds.
    pub fn peek<C: 'static>(&self) -> Option<&C> {
        self.0.as_ref().and_then(|b| b.downcast_ref::<C>())
    }
}

/// What a body is, independent of the scalar type: its widths, initialisation and cost.
pub trait BodyPlan: Send + Sync + std::fmt::Debug {
    /// Width of the features the heads read.
    fn out_dim(&self) -> usize;
    /// Width of the recurrent state per env; 0 (the default) for a memoryless body.
    fn hidden_size(&self) -> usize {
        0
    }
    /// Writes the initial weights into `params` (its own tensors only), drawing from
    /// `rng` in a fixed order.
    fn init(&self, params: &mut [f64], rng: &mut Pcg64Mcg);
    /// Floating-point operations of the matrix products of a forward pass, per row.
    fn forward_flops(&self) -> u64;
    /// Of the matrix products of a backward pass, per row (default: twice the forward,
    /// a weight and an input gradient per product).
    fn backward_flops(&self) -> u64 {
        2 * self.forward_flops()
    }
}

/// A body's forward and backward passes over a flat parameter buffer `params`.
///
/// Matrices are row-major; sequences are time-major (`row = step * b + env`). A body
/// with recurrent state has [`BodyPlan::hidden_size`] `> 0`: `h` rows are that wide, and
/// the state entering a step where `starts` is nonzero is zeroed (an episode starts
/// there).
pub trait Body<T: Real>: BodyPlan {
    /// One inference step for `n` rows of `obs` (`[n, obs_dim]`); `h` (`[n, hidden]`)
    /// is replaced by the new state. The features are then [`Body::features`]. The
    /// default runs [`Body::forward_seq`] for one step on the stored weights (bodies
    /// override it to keep inference lean: the transposed weights of `params` make the
    /// products of a few rows cheaper, [`StepParams`]). A step must give the bits of a
    /// one-step `forward_seq`.
    fn step(
        &self,
        params: StepParams<'_, T>,
        obs: &[T],
        h: &mut [T],
        n: usize,
        cache: &mut BodyCache,
    ) {
        let starts = vec![T::ZERO; if self.hidden_size() > 0 { n } else { 0 }];
        self.forward_seq(params.params, obs, h, &starts, 1, n, cache);
        let next = self.final_hidden(cache);
        if !next.is_empty() {
            h.copy_from_slice(next);
        }
    }
    /// Forward over a sequence batch (`obs` `[t * b, obs_dim]`, `h0` `[b, hidden]`,
    /// `starts` `[t * b]`), keeping what [`Body::backward_seq`] needs in `cache`.
    #[allow(clippy::too_many_arguments)]
    fn forward_seq(
        &self,
        params: &[T],
        obs: &[T],
        h0: &[T],
        starts: &[T],
        t: usize,
        b: usize,
        cache: &mut BodyCache,
    );
    /// The features of the last forward pass run with `cache` (`[rows, out_dim]`).
    fn features<'c>(&self, cache: &'c BodyCache) -> &'c [T];
    /// The state after the last step of the last [`Body::forward_seq`] (`[b, hidden]`;
    /// empty, the default, for a memoryless body).
    fn final_hidden<'c>(&self, _cache: &'c BodyCache) -> &'c [T] {
        &[]
    }
    /// Backpropagation through the last [`Body::forward_seq`] given the gradient of the
    /// features `d_feat`; parameter gradients are accumulated into `grads`. No gradient
    /// flows into `h0`, into the state before an episode start, or into the observation.
    fn backward_seq(&self, params: &[T], cache: &mut BodyCache, d_feat: &[T], grads: &mut [T]);
}

/// A body for both scalar types (what the registry builds); implemented for every
/// `Body<f32> + Body<f64>`.
pub trait AnyBody: Body<f32> + Body<f64> {
    /// As the `f32` body.
    fn as_f32(&self) -> &dyn Body<f32>;
    /// As the `f64` body.
    fn as_f64(&self) -> &dyn Body<f64>;
}

impl<B: Body<f32> + Body<f64>> AnyBody for B {
    fn as_f32(&self) -> &dyn Body<f32> {
        self
    }
    fn as_f64(&self) -> &dyn Body<f64> {
        self
    }
}

/// A scalar type networks run at: [`Real`] arithmetic plus the pick of a registered
/// body's implementation at that type. Kept out of [`Real`] so the bottom scalar trait
/// knows nothing of bodies (issue 23: it made an import circle between `real` and
/// `body`).
pub trait BodyScalar: Real {
    /// The body seen at this scalar type (the registry builds bodies for both).
    fn body(b: &dyn AnyBody) -> &dyn Body<Self>;
}

impl BodyScalar for f32 {
    #[inline]
    fn body(b: &dyn AnyBody) -> &dyn Body<f32> {
        b.as_f32()
    }
}

impl BodyScalar for f64 {
    #[inline]
    fn body(b: &dyn AnyBody) -> &dyn Body<f64> {
        b.as_f64()
    }
}

/// Options of a body: its own table, without `kind`.
pub type BodyOptions = Map<String, Value>;

/// A body by name and options, as written in configs: `{ kind = "omi", gru = 128, ... }`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct BodyConfig {
    /// The registered kind, e.g. `omi` or `mlp`.
    pub kind: String,
    /// The kind's own options; missing ones take the body's defaults.
    pub options: BodyOptions,
}

impl BodyConfig {
    /// A body of `kind` with its default options.
    pub fn new(kind: &str) -> Self {
        Self {
            kind: kind.into(),
            options: Map::new(),
        }
    }
    /// The paper's OMI body (Table 1): perception [128, 64], state [128, 64], GRU 128.
    pub fn omi_default() -> Self {
        omi::OmiOptions::default().to_config()
    }
    /// The paper's non-OMI body: one MLP [128, 128].
    pub fn mlp_default() -> Self {
        mlp::MlpOptions::default().to_config()
    }
    /// The registry entry of this kind.
    pub fn entry(&self) -> Result<&'static BodyEntry, NetError> {
        find_body(&self.kind).ok_or_else(|| NetError::UnknownBody {
            kind: self.kind.clone(),
            known: body_kinds().join(", "),
        })
    }
}

impl Default for BodyConfig {
    fn default() -> Self {
        Self::omi_default()
    }
}

impl Serialize for BodyConfig {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut m = s.serialize_map(Some(self.options.len() + 1))?;
        m.serialize_entry("kind", &self.kind)?;
        for (k, v) in &self.options {
            m.serialize_entry(k, v)?;
        }
        m.end()
    }
}

impl<'de> Deserialize<'de> for BodyConfig {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let mut options = Map::deserialize(d)?;
        let kind = match options.remove("kind") {
            Some(Value::String(k)) => k,
            Some(other) => {
                return Err(serde::de::Error::custom(format!(
                    "body `kind` must be a string, got {other}"
                )))
            }
            None => return Err(serde::de::Error::missing_field("kind")),
        };
        Ok(Self { kind, options })
    }
}

/// A body's builder: checks its options, appends its tensors, returns its plan.
pub type BuildBody =
    fn(&BodyOptions, BodyInput, &mut LayoutBuilder) -> Result<Box<dyn AnyBody>, NetError>;

/// A registered body kind.
#[derive(Debug)]
pub struct BodyEntry {
    /// The name configs use.
    pub kind: &'static str,
    /// One line for `--help` texts and docs.
    pub summary: &'static str,
    /// Checks `options`, appends the body's tensors to the layout (PyTorch names) and
    /// returns its plan. Errors name the option.
    pub build: BuildBody,
    /// Small options for the gradient checks (widths of a few units).
    pub example: fn() -> BodyOptions,
}

/// Parses a body's options into its options struct, naming the body in errors.
pub fn parse_options<O: serde::de::DeserializeOwned>(
    kind: &str,
    options: &BodyOptions,
) -> Result<O, NetError> {
    serde_json::from_value(Value::Object(options.clone())).map_err(|e| NetError::BodyOptions {
        kind: kind.into(),
        reason: e.to_string(),
    })
}

/// The bodies this crate provides.
pub fn builtin_entries() -> Vec<&'static BodyEntry> {
    vec![&omi::ENTRY, &mlp::ENTRY]
}

static REGISTRY: LazyLock<RwLock<Vec<&'static BodyEntry>>> =
    LazyLock::new(|| RwLock::new(builtin_entries()));

/// Adds a body kind to the registry (for programs and tests that bring their own).
pub fn register_body(entry: &'static BodyEntry) -> Result<(), NetError> {
    let mut r = REGISTRY.write().unwrap_or_else(|e| e.into_inner());
    if r.iter().any(|e| e.kind == entry.kind) {
        return Err(NetError::DuplicateBody(entry.kind.into()));
    }
    r.push(entry);
    Ok(())
}

/// The registered entry of `kind`.
pub fn find_body(kind: &str) -> Option<&'static BodyEntry> {
    let r = REGISTRY.read().unwrap_or_else(|e| e.into_inner());
    r.iter().copied().find(|e| e.kind == kind)
}

/// Every registered kind, in registration order.
pub fn body_kinds() -> Vec<&'static str> {
    let r = REGISTRY.read().unwrap_or_else(|e| e.into_inner());
    r.iter().map(|e| e.kind).collect()
}

/// Every registered entry, in registration order.
pub fn body_entries() -> Vec<&'static BodyEntry> {
    REGISTRY.read().unwrap_or_else(|e| e.into_inner()).clone()
}

/// Checks a list of layer widths: non-empty unless `allow_empty`, each in
/// `1..=`[`crate::MAX_WIDTH`].
pub fn check_widths(
    kind: &str,
    name: &str,
    w: &[usize],
    allow_empty: bool,
) -> Result<(), NetError> {
    let bad = |reason: String| {
        Err(NetError::BodyOptions {
            kind: kind.into(),
            reason: format!("`{name}` = {w:?}: {reason}"),
        })
    };
    if w.is_empty() && !allow_empty {
        return bad("needs at least one layer".into());
    }
    if w.len() > crate::MAX_LAYERS {
        return bad(format!("at most {} layers", crate::MAX_LAYERS));
    }
    if let Some(x) = w.iter().find(|&&x| x == 0 || x > crate::MAX_WIDTH) {
        return bad(format!("width {x} is outside 1..={}", crate::MAX_WIDTH));
    }
    Ok(())
}
