//! reppo-nn: a small, hand-written, verified network engine for the RE-PPO actor-critic.
//!
//! It knows nothing of reinforcement learning: layers with batched forward and backward
//! passes ([`Linear`], [`Activation`], [`GruCell`], [`Mlp`]), the [`ActorCritic`] model
//! built from a [`NetConfig`], the [`DiagGaussian`] policy head, [`Adam`] and
//! [`clip_grad_norm`]. Everything is generic over [`Real`] (`f32` for training, `f64` for the
//! finite-difference checks). Matrices are row-major `[rows, features]`; every product goes
//! through `matrixmultiply`, and whatever is not sequential is batched into one GEMM (all
//! `T * B` rows through the MLPs and the GRU input projection; only the recurrent product
//! runs per time step).
//!
//! # Parameter layout
//!
//! All parameters live in one flat buffer ([`ActorCritic::params`]); gradients use the same
//! layout. [`ActorCritic::tensors`] names each tensor exactly as a PyTorch module's
//! `state_dict` would, in this order (`P = perception`, `S = state`, `H = gru`, `A` the
//! action dimension, `F` the body output width, `a_i`/`c_i` actor/critic widths):
//!
//! | name | shape | module |
//! |---|---|---|
//! | `perception.{0,2,..}.weight` / `.bias` | `[P_i, P_{i-1}]` / `[P_i]`, `P_{-1} = ray_dim` | `nn.Sequential(Linear, ReLU, Linear, ReLU, ..)` |
//! | `state.{0,2,..}.weight` / `.bias` | `[S_i, S_{i-1}]` / `[S_i]`, `S_{-1} = state_dim` | same |
//! | `gru.weight_ih_l0` | `[3H, P_last + S_last]` (blocks `r, z, n`) | `nn.GRU(P_last + S_last, H)` |
//! | `gru.weight_hh_l0` | `[3H, H]` | |
//! | `gru.bias_ih_l0`, `gru.bias_hh_l0` | `[3H]` | |
//! | `mlp.{0,2,..}.weight` / `.bias` (MLP body instead of the three above) | `[M_i, M_{i-1}]`, `M_{-1} = obs_dim` | `nn.Sequential(Linear, ReLU, ..)` |
//! | `actor.{0,2,..,2k}.weight` / `.bias` | `[a_i, a_{i-1}]`, `a_{-1} = F`, last `[A, a_{k-1}]` | `nn.Sequential(Linear, Tanh, .., Linear)` |
//! | `critic.{0,2,..,2k}.weight` / `.bias` | `[c_i, c_{i-1}]`, last `[1, c_{k-1}]` | same |
//! | `log_std` | `[A]` | `nn.Parameter` |
//!
//! With the default (paper) configuration: `perception.0.weight [128, 60]`,
//! `perception.2.weight [64, 128]`, `state.0.weight [128, 4]`, `state.2.weight [64, 128]`,
//! `gru.weight_ih_l0 [384, 128]`, `gru.weight_hh_l0 [384, 128]`, `actor.0.weight [64, 128]`,
//! `actor.2.weight [64, 64]`, `actor.4.weight [2, 64]`, `critic.0.weight [64, 128]`,
//! `critic.2.weight [64, 64]`, `critic.4.weight [1, 64]`, `log_std [2]`: 149 061 scalars.
//!
//! The observation is `[ray_dim rays | state_dim state]`; the OMI body concatenates
//! perception features first. `bench/pytorch/golden.py` builds the same model in PyTorch and
//! `tests/torch_golden.rs` checks outputs, gradients and Adam steps against it.
#![warn(missing_docs)]

pub mod activation;
pub mod adam;
pub mod attention;
pub mod bench;
pub mod bf16;
pub mod body;
pub mod config;
pub mod distribution;
pub mod gemm;
pub mod gradcheck;
pub mod gru;
pub mod init;
pub mod linear;
pub mod mlp;
pub mod model;
pub mod params;
pub mod product_clock;
pub mod real;
pub mod thin_gemm;

pub use activation::Activation;
pub use adam::{clip_factor, clip_grad_norm, grad_norm, Adam, AdamStep};
pub use body::{
    body_entries, body_kinds, find_body, register_body, AnyBody, Body, BodyCache, BodyConfig,
    BodyEntry, BodyInput, BodyOptions, BodyPlan, BodyScalar,
};
pub use config::NetConfig;
pub use distribution::DiagGaussian;
pub use gru::GruCell;
pub use linear::Linear;
pub use mlp::{Mlp, MlpCache};
pub use model::{param_count, ActorCritic, SeqCache, StepWorkspace};
pub use params::LayoutBuilder;
pub use params::StepParams;
pub use params::TensorInfo;
pub use real::Real;

/// Widest layer a config may ask for (a bound on what an untrusted file can allocate).
pub const MAX_WIDTH: usize = 4096;
/// Most hidden layers in one MLP.
pub const MAX_LAYERS: usize = 16;
/// The range of `log_std` a network may hold: `init_log_std` is checked against it, the
/// learner clamps to it after each optimiser step, and a checkpoint outside it is refused
/// (a `log_std` of 80 saturates every action; -20 is a standard deviation of 2e-9).
pub const LOG_STD_RANGE: (f64, f64) = (-20.0, 5.0);
/// Most action numbers.
pub const MAX_ACTION_DIM: usize = 64;
/// Most parameters of one network (16M: 64 MB as `f32`).
pub const MAX_PARAMS: usize = 16 << 20;

/// Errors from building a network.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum NetError {
    /// The configuration cannot describe a network.
    #[error("invalid network config: {0}")]
    InvalidConfig(String),
    /// No body of that kind is registered.
    #[error("unknown network body `{kind}` (known: {known})")]
    UnknownBody {
        /// The kind asked for.
        kind: String,
        /// The registered kinds.
        known: String,
    },
    /// A body's options are invalid.
    #[error("invalid options of the `{kind}` body: {reason}")]
    BodyOptions {
        /// The body kind.
        kind: String,
        /// What is wrong, naming the option.
        reason: String,
    },
    /// A second registration of a kind.
    #[error("a network body `{0}` is already registered")]
    DuplicateBody(String),
    /// More parameters than allowed.
    #[error("the network would have {params} parameters, more than the limit of {max}")]
    TooLarge {
        /// Parameters asked for.
        params: usize,
        /// [`MAX_PARAMS`].
        max: usize,
    },
}
