//! The memoryless body of the paper's ablations without OMI: the whole observation
//! through one MLP, ReLU after every layer; no recurrent state.
//!
//! Tensors: `mlp.{0,2,..}.weight` / `.bias` (PyTorch `nn.Sequential` indices).

use super::{
    check_widths, parse_options, AnyBody, Body, BodyCache, BodyConfig, BodyEntry, BodyInput,
    BodyOptions, BodyPlan,
};
use crate::activation::Activation;
use crate::mlp::{fit, Mlp, MlpCache};
use crate::params::{LayoutBuilder, StepParams};
use crate::real::Real;
use crate::NetError;
use rand_pcg::Pcg64Mcg;
use serde::{Deserialize, Serialize};

/// Options of `kind = "mlp"`.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MlpOptions {
    /// Widths (paper: 64 -> 128 -> 128). Empty: no trunk, the heads read the
    /// observation itself, so actor and critic are separate networks (Stable-Baselines3's
    /// `MlpPolicy`: `hidden = []` with 64-64 tanh heads).
    pub hidden: Vec<usize>,
}

impl Default for MlpOptions {
    fn default() -> Self {
        Self {
            hidden: vec![128, 128],
        }
    }
}

impl MlpOptions {
    /// As a [`BodyConfig`].
    pub fn to_config(&self) -> BodyConfig {
        let Ok(serde_json::Value::Object(options)) = serde_json::to_value(self) else {
            unreachable!("options serialise to a map")
        };
        BodyConfig {
            kind: "mlp".into(),
            options,
        }
    }
}

/// The registry entry.
pub static ENTRY: BodyEntry = BodyEntry {
    kind: "mlp",
    summary: "one MLP over the whole observation, no memory (the paper's non-OMI ablations)",
    build,
    example: || MlpOptions { hidden: vec![6, 5] }.to_config().options,
};

fn build(
    options: &BodyOptions,
    input: BodyInput,
    lb: &mut LayoutBuilder,
) -> Result<Box<dyn AnyBody>, NetError> {
    let o: MlpOptions = parse_options("mlp", options)?;
    check_widths("mlp", "hidden", &o.hidden, true)?;
    if input.obs_dim() == 0 {
        return Err(NetError::BodyOptions {
            kind: "mlp".into(),
            reason: "needs a non-empty observation".into(),
        });
    }
    let acts = vec![Activation::Relu; o.hidden.len()];
    let mlp = Mlp::push(lb, "mlp", input.obs_dim(), &o.hidden, &acts);
    Ok(Box::new(MlpBody {
        mlp,
        in_dim: input.obs_dim(),
    }))
}

/// The MLP body's plan.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct MlpBody {
    mlp: Mlp,
    /// The observation width (the output width too when there is no layer).
    in_dim: usize,
}

impl MlpBody {
    /// Whether the body has no layer and passes the observation through.
    fn is_identity(&self) -> bool {
        self.mlp.layers.is_empty()
    }
}

#[derive(Debug, Default)]
struct Cache<T> {
    /// The observations of the last pass (the first layer's input, for its gradient).
    obs: Vec<T>,
    mlp: MlpCache<T>,
}

impl BodyPlan for MlpBody {
    fn out_dim(&self) -> usize {
        if self.is_identity() {
            self.in_dim
        } else {
            self.mlp.out_dim()
        }
    }

    fn hidden_size(&self) -> usize {
        0
    }

    fn init(&self, p: &mut [f64], rng: &mut Pcg64Mcg) {
        let gains = vec![std::f64::consts::SQRT_2; self.mlp.layers.len()];
        self.mlp.init(p, &gains, rng);
    }

    fn forward_flops(&self) -> u64 {
        self.mlp.flops()
    }

    fn backward_flops(&self) -> u64 {
        let Some(first) = self.mlp.layers.first() else {
            return 0;
        };
        2 * self.mlp.flops() - 2 * (first.in_dim * first.out_dim) as u64
    }
}

impl<T: Real> Body<T> for MlpBody {
    fn step(&self, p: StepParams<'_, T>, obs: &[T], _h: &mut [T], n: usize, cache: &mut BodyCache) {
        let c = cache.get::<Cache<T>>();
        if self.is_identity() {
            fit(&mut c.obs, n * self.in_dim);
            c.obs.copy_from_slice(&obs[..n * self.in_dim]);
            return;
        }
        self.mlp
            .forward_step(p, &obs[..n * self.in_dim], n, &mut c.mlp);
    }

    fn forward_seq(
        &self,
        p: &[T],
        obs: &[T],
        _h0: &[T],
        _starts: &[T],
        t: usize,
        b: usize,
        cache: &mut BodyCache,
    ) {
        let c = cache.get::<Cache<T>>();
        let n = t * b;
        fit(&mut c.obs, n * self.in_dim);
        c.obs.copy_from_slice(&obs[..n * self.in_dim]);
        if !self.is_identity() {
            self.mlp.forward(p, &c.obs, n, &mut c.mlp);
        }
    }

    fn features<'c>(&self, cache: &'c BodyCache) -> &'c [T] {
        cache.peek::<Cache<T>>().map_or(&[], |c| {
            if self.is_identity() {
                &c.obs
            } else {
                c.mlp.output()
            }
        })
    }

    fn final_hidden<'c>(&self, _cache: &'c BodyCache) -> &'c [T] {
        &[]
    }

    fn backward_seq(&self, p: &[T], cache: &mut BodyCache, d_feat: &[T], grads: &mut [T]) {
        if self.is_identity() {
            return; // no parameters, and the observation needs no gradient
        }
        let c = cache.get::<Cache<T>>();
        let n = c.obs.len() / self.in_dim;
        self.mlp
            .backward(p, &c.obs, n, &mut c.mlp, d_feat, None, grads);
    }
}
