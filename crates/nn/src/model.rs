//! The actor-critic network: a body (any registered [`crate::body`] kind), the actor and
//! critic heads, and the state-independent `log_std`.
//!
//! See the crate documentation for the parameter names and shapes.

use crate::activation::Activation;
use crate::body::{AnyBody, BodyCache, BodyInput, BodyScalar};
use crate::config::NetConfig;
use crate::mlp::{fit, Mlp, MlpCache};
use crate::params::{transpose_matrices, LayoutBuilder, StepParams, TensorInfo};
use crate::real::Real;
use crate::NetError;
use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;
use std::sync::{Arc, OnceLock};

/// The actor-critic network with its parameters in one flat buffer.
#[derive(Clone, Debug)]
pub struct ActorCritic<T> {
    config: NetConfig,
    params: Vec<T>,
    tensors: Vec<TensorInfo>,
    body: Arc<dyn AnyBody>,
    /// The critic's own body (`NetConfig::separate_critic`); `None`: it reads `body`.
    critic_body: Option<Arc<dyn AnyBody>>,
    actor: Mlp,
    critic: Mlp,
    log_std: usize,
    /// [`StepParams::transposed`] of `params`, built by the first inference step after
    /// the parameters last changed: every `&mut` access to them drops it.
    transposed: OnceLock<Vec<T>>,
}

impl<T: PartialEq> PartialEq for ActorCritic<T> {
    fn eq(&self, other: &Self) -> bool {
        self.config == other.config && self.params == other.params
    }
}

/// A head: `widths` hidden layers with Tanh, then a linear output of `out`.
fn head_widths(hidden: &[usize], out: usize) -> (Vec<usize>, Vec<Activation>) {
    let mut w = hidden.to_vec();
    w.push(out);
    let mut a = vec![Activation::Tanh; hidden.len()];
    a.push(Activation::Identity);
    (w, a)
}

/// The plan of a network: its tensors and layers, before any parameter exists.
struct Plan {
    tensors: Vec<TensorInfo>,
    len: usize,
    body: Arc<dyn AnyBody>,
    critic_body: Option<Arc<dyn AnyBody>>,
    actor: Mlp,
    critic: Mlp,
    log_std: usize,
}

fn plan(config: &NetConfig) -> Result<Plan, NetError> {
    config.validate()?;
    let mut lb = LayoutBuilder::default();
    let input = BodyInput {
        ray_dim: config.ray_dim,
        state_dim: config.state_dim,
        map_dim: config.map_dim,
    };
    let build = config.body.entry()?.build;
    let body: Arc<dyn AnyBody> = Arc::from(build(&config.body.options, input, &mut lb)?);
    // The critic's copy of the body: the same plan under its own tensor names, after the
    // actor's body (so a shared-body network's layout is unchanged).
    let critic_body: Option<Arc<dyn AnyBody>> = if config.separate_critic {
        lb.set_prefix(CRITIC_BODY_PREFIX);
        let b = build(&config.body.options, input, &mut lb)?;
        lb.set_prefix("");
        Some(Arc::from(b))
    } else {
        None
    };
    let (aw, aa) = head_widths(&config.actor, config.action_dim);
    let actor = Mlp::push(&mut lb, "actor", body.out_dim(), &aw, &aa);
    let (cw, ca) = head_widths(&config.critic, 1);
    let critic_feat = critic_body.as_ref().unwrap_or(&body).out_dim();
    let critic = Mlp::push(&mut lb, "critic", critic_feat, &cw, &ca);
    let log_std = lb.push("log_std", &[config.action_dim]);
    // Bound the allocation before making it (a config may come from an untrusted file).
    if lb.len() > crate::MAX_PARAMS {
        return Err(NetError::TooLarge {
            params: lb.len(),
            max: crate::MAX_PARAMS,
        });
    }
    Ok(Plan {
        len: lb.len(),
        tensors: lb.finish(),
        body,
        critic_body,
        actor,
        critic,
        log_std,
    })
}

/// The name prefix of the critic's own body's tensors (`critic_body.gru.weight_ih_l0`).
pub const CRITIC_BODY_PREFIX: &str = "critic_body.";

/// Parameters a network of `config` has, computed without allocating them (an error for
/// a config that cannot be built or exceeds [`crate::MAX_PARAMS`]).
pub fn param_count(config: &NetConfig) -> Result<usize, NetError> {
    plan(config).map(|p| p.len)
}

impl<T: BodyScalar> ActorCritic<T> {
    /// Builds the network and initialises it deterministically from `seed`, as CleanRL's PPO
    /// does: orthogonal weights with gain sqrt(2) for hidden layers, 0.01 for the actor's mean
    /// output, 1.0 for the critic's value output (a body documents its own, e.g. 1.0 for each
    /// GRU gate block); zero biases; `log_std = init_log_std`.
    ///
    /// Weights are drawn in `f64` in layout order, then cast: `f32` and `f64` models from the
    /// same seed agree up to rounding.
    pub fn new(config: &NetConfig, seed: u64) -> Result<Self, NetError> {
        let plan = plan(config)?;
        let mut p = vec![0.0f64; plan.len];
        let mut rng = Pcg64Mcg::seed_from_u64(seed);
        plan.body.init(&mut p, &mut rng);
        if let Some(cb) = &plan.critic_body {
            cb.init(&mut p, &mut rng);
        }
        let s2 = std::f64::consts::SQRT_2;
        let gains = |hidden: usize, last: f64| {
            let mut g = vec![s2; hidden];
            g.push(last);
            g
        };
        plan.actor
            .init(&mut p, &gains(config.actor.len(), 0.01), &mut rng);
        plan.critic
            .init(&mut p, &gains(config.critic.len(), 1.0), &mut rng);
        p[plan.log_std..plan.log_std + config.action_dim].fill(config.init_log_std);
        Ok(Self {
            config: config.clone(),
            params: p.into_iter().map(T::from_f64).collect(),
            tensors: plan.tensors,
            body: plan.body,
            critic_body: plan.critic_body,
            actor: plan.actor,
            critic: plan.critic,
            log_std: plan.log_std,
            transposed: OnceLock::new(),
        })
    }

    /// The same network with parameters converted to another scalar type.
    pub fn cast<U: Real>(&self) -> ActorCritic<U> {
        ActorCritic {
            config: self.config.clone(),
            params: self
                .params
                .iter()
                .map(|x| U::from_f64(x.to_f64()))
                .collect(),
            tensors: self.tensors.clone(),
            body: Arc::clone(&self.body),
            critic_body: self.critic_body.clone(),
            actor: self.actor.clone(),
            critic: self.critic.clone(),
            log_std: self.log_std,
            transposed: OnceLock::new(),
        }
    }

    /// The configuration it was built from.
    pub fn config(&self) -> &NetConfig {
        &self.config
    }
    /// Width of the recurrent state per env (`h` rows): the body's, then the critic's own
    /// body's when it has one; 0 for a memoryless body.
    pub fn hidden_size(&self) -> usize {
        self.actor_hidden_size() + self.critic_hidden_size()
    }
    /// Width of the actor's part of the recurrent state (the leading columns of `h`):
    /// all an exported policy carries.
    pub fn actor_hidden_size(&self) -> usize {
        self.body.hidden_size()
    }
    /// Width of the critic's own body's state (the trailing columns of `h`; 0 when the
    /// critic shares the actor's body).
    fn critic_hidden_size(&self) -> usize {
        self.critic_body.as_ref().map_or(0, |b| b.hidden_size())
    }
    /// Whether the critic has its own body (`NetConfig::separate_critic`).
    pub fn separate_critic(&self) -> bool {
        self.critic_body.is_some()
    }
    /// Observation width.
    pub fn obs_dim(&self) -> usize {
        self.config.obs_dim()
    }
    /// Action width.
    pub fn action_dim(&self) -> usize {
        self.config.action_dim
    }
    /// Total number of scalars in the parameter buffer.
    pub fn num_params(&self) -> usize {
        self.params.len()
    }
    /// The flat parameter buffer.
    pub fn params(&self) -> &[T] {
        &self.params
    }
    /// The flat parameter buffer, mutable (e.g. for the optimiser or loading a checkpoint).
    pub fn params_mut(&mut self) -> &mut [T] {
        self.transposed.take();
        &mut self.params
    }
    /// The parameters as an inference step reads them: the transposed weights are built
    /// on the first call after the parameters changed (a copy of the buffer, once per
    /// update in training) and kept until the next change.
    pub fn step_params(&self) -> StepParams<'_, T> {
        StepParams {
            params: &self.params,
            transposed: self
                .transposed
                .get_or_init(|| transpose_matrices(&self.params, &self.tensors)),
        }
    }
    /// The named-tensor table, in layout order.
    pub fn tensors(&self) -> &[TensorInfo] {
        &self.tensors
    }
    /// Looks a tensor up by its PyTorch name.
    pub fn tensor(&self, name: &str) -> Option<&TensorInfo> {
        self.tensors.iter().find(|t| t.name == name)
    }
    /// The state-independent log standard deviation (`[action_dim]`).
    pub fn log_std(&self) -> &[T] {
        &self.params[self.log_std..self.log_std + self.config.action_dim]
    }
    /// Keeps `log_std` inside [`crate::LOG_STD_RANGE`] (after an optimiser step), so a
    /// trained network never holds a value that a checkpoint check refuses. Returns
    /// whether any value was clamped.
    pub fn clamp_log_std(&mut self) -> bool
    where
        T: PartialOrd,
    {
        let (lo, hi) = (
            T::from_f64(crate::LOG_STD_RANGE.0),
            T::from_f64(crate::LOG_STD_RANGE.1),
        );
        let mut clamped = false;
        self.transposed.take();
        for v in &mut self.params[self.log_std..self.log_std + self.config.action_dim] {
            if *v < lo {
                *v = lo;
                clamped = true;
            } else if *v > hi {
                *v = hi;
                clamped = true;
            }
        }
        clamped
    }
    /// Raises every `log_std` value below `floor` to it (`ppo.min_log_std`'s projected
    /// step); returns whether any value was raised.
    pub fn raise_log_std(&mut self, floor: T) -> bool
    where
        T: PartialOrd,
    {
        let mut raised = false;
        for v in &mut self.params[self.log_std..self.log_std + self.config.action_dim] {
            if *v < floor {
                *v = floor;
                raised = true;
            }
        }
        if raised {
            // the step's transposed copy of the weights is stale
            self.transposed.take();
        }
        raised
    }
    /// Offset of `log_std` in the flat buffer (its gradient lives at the same offset).
    pub fn log_std_offset(&self) -> usize {
        self.log_std
    }
    /// Body output width (the actor head's input).
    fn feat_dim(&self) -> usize {
        self.actor.in_dim()
    }
    /// The critic body's output width (the critic head's input).
    fn critic_feat_dim(&self) -> usize {
        self.critic.in_dim()
    }
    /// Forward FLOPs per row of the critic's own body (0 when shared).
    fn critic_body_flops(&self) -> (u64, u64) {
        self.critic_body
            .as_ref()
            .map_or((0, 0), |b| (b.forward_flops(), b.backward_flops()))
    }

    /// Floating-point operations of the matrix products (2 m n k each) for a forward pass over
    /// `rows` rows, counting the recurrence once per row.
    pub fn forward_flops(&self, rows: usize) -> u64 {
        rows as u64
            * (self.body.forward_flops()
                + self.critic_body_flops().0
                + self.actor.flops()
                + self.critic.flops())
    }

    /// Floating-point operations of the matrix products of a backward pass over `rows` rows:
    /// one GEMM for the weight gradient of every layer, one for the input gradient of every
    /// layer but those that read the observation.
    pub fn backward_flops(&self, rows: usize) -> u64 {
        rows as u64
            * (self.body.backward_flops()
                + self.critic_body_flops().1
                + 2 * (self.actor.flops() + self.critic.flops()))
    }

    /// One inference step for `batch` environments.
    ///
    /// `obs` is `[batch, obs_dim]`; `h` (`[batch, hidden_size]`, empty for a memoryless
    /// body) is the recurrent state, replaced by the new one. Zero a row of `h` yourself
    /// when its episode restarts. Writes the action means `[batch, action_dim]` and values
    /// `[batch]`. Allocation-free once `ws` has seen a batch this large.
    ///
    /// # Panics
    /// If a slice is not exactly its shape: a width mismatch is a bug of the caller (the
    /// learner checks its widths against the world's `EnvSpec` when it is built).
    pub fn step(
        &self,
        obs: &[T],
        h: &mut [T],
        batch: usize,
        mean_out: &mut [T],
        value_out: &mut [T],
        ws: &mut StepWorkspace<T>,
    ) {
        let (od, hs, a) = (self.obs_dim(), self.hidden_size(), self.action_dim());
        assert_eq!(obs.len(), batch * od, "step: obs is not [batch, obs_dim]");
        assert_eq!(h.len(), batch * hs, "step: h is not [batch, hidden]");
        assert_eq!(
            mean_out.len(),
            batch * a,
            "step: mean is not [batch, action_dim]"
        );
        assert_eq!(value_out.len(), batch, "step: value is not [batch]");
        let p = self.step_params();
        let body = T::body(&*self.body);
        if let Some(cb) = &self.critic_body {
            let cb = T::body(&**cb);
            let (ha, hc) = (self.actor_hidden_size(), self.critic_hidden_size());
            split_columns(h, batch, ha, hc, &mut ws.h_actor, &mut ws.h_critic);
            body.step(p, obs, &mut ws.h_actor, batch, &mut ws.body);
            cb.step(p, obs, &mut ws.h_critic, batch, &mut ws.critic_body);
            join_columns(&ws.h_actor, &ws.h_critic, batch, ha, hc, h);
            self.actor
                .forward_step(p, body.features(&ws.body), batch, &mut ws.actor);
            self.critic
                .forward_step(p, cb.features(&ws.critic_body), batch, &mut ws.critic);
        } else {
            body.step(p, obs, h, batch, &mut ws.body);
            let feat = body.features(&ws.body);
            self.actor.forward_step(p, feat, batch, &mut ws.actor);
            self.critic.forward_step(p, feat, batch, &mut ws.critic);
        }
        mean_out.copy_from_slice(ws.actor.output());
        value_out.copy_from_slice(ws.critic.output());
    }

    /// Forward pass over a time-major sequence batch, keeping every activation in `cache`
    /// for [`backward_seq`](Self::backward_seq).
    ///
    /// `obs` is `[t, b, obs_dim]`; `h0` the state before step 0 (`[b, hidden_size]`);
    /// `starts` (`[t, b]`) is 1.0 where an episode starts at step `t`: the state entering that
    /// step is zeroed, exactly as the rollout did. For a memoryless body `h0` and `starts`
    /// are ignored (they may be empty). Results: [`SeqCache::means`] (`[t * b,
    /// action_dim]`), [`SeqCache::values`] (`[t * b]`), [`ActorCritic::final_hidden`].
    ///
    /// # Panics
    /// If a slice is shorter than its shape.
    #[allow(clippy::too_many_arguments)]
    pub fn forward_seq(
        &self,
        obs: &[T],
        h0: &[T],
        starts: &[T],
        t: usize,
        b: usize,
        cache: &mut SeqCache<T>,
    ) {
        let n = t * b;
        assert!(
            obs.len() >= n * self.obs_dim(),
            "forward_seq: obs too short"
        );
        cache.t = t;
        cache.b = b;
        let p = &self.params;
        let body = T::body(&*self.body);
        let obs = &obs[..n * self.obs_dim()];
        if let Some(cb) = &self.critic_body {
            let cb = T::body(&**cb);
            let (ha, hc) = (self.actor_hidden_size(), self.critic_hidden_size());
            split_columns(h0, b, ha, hc, &mut cache.h_actor, &mut cache.h_critic);
            body.forward_seq(p, obs, &cache.h_actor, starts, t, b, &mut cache.body);
            cb.forward_seq(
                p,
                obs,
                &cache.h_critic,
                starts,
                t,
                b,
                &mut cache.critic_body,
            );
            let (fa, fc) = (
                body.final_hidden(&cache.body),
                cb.final_hidden(&cache.critic_body),
            );
            cache.final_h.clear();
            cache.final_h.resize(b * (ha + hc), T::ZERO);
            join_columns(fa, fc, b, ha, hc, &mut cache.final_h);
            self.actor
                .forward(p, body.features(&cache.body), n, &mut cache.actor);
            self.critic
                .forward(p, cb.features(&cache.critic_body), n, &mut cache.critic);
        } else {
            body.forward_seq(p, obs, h0, starts, t, b, &mut cache.body);
            let feat = body.features(&cache.body);
            self.actor.forward(p, feat, n, &mut cache.actor);
            self.critic.forward(p, feat, n, &mut cache.critic);
        }
    }

    /// The recurrent state after the last step of the last [`forward_seq`](Self::forward_seq)
    /// run with `cache` (`[b, hidden_size]`; empty for a memoryless body).
    pub fn final_hidden<'c>(&self, cache: &'c SeqCache<T>) -> &'c [T] {
        if self.critic_body.is_some() {
            &cache.final_h
        } else {
            T::body(&*self.body).final_hidden(&cache.body)
        }
    }

    /// Backpropagation through time for the sequence last run through
    /// [`forward_seq`](Self::forward_seq) with this `cache`.
    ///
    /// `d_mean` (`[t * b, action_dim]`), `d_value` (`[t * b]`) and `d_log_std`
    /// (`[action_dim]`) are the loss gradients w.r.t. the outputs. Parameter gradients are
    /// ACCUMULATED into `grads` (the parameter layout; zero it first for a fresh gradient).
    /// No gradient flows into the state before an episode start, nor into `h0`.
    ///
    /// # Panics
    /// If a slice is shorter than its shape or `grads` is not `num_params` long.
    pub fn backward_seq(
        &self,
        cache: &mut SeqCache<T>,
        d_mean: &[T],
        d_value: &[T],
        d_log_std: &[T],
        grads: &mut [T],
    ) {
        let (t, b) = (cache.t, cache.b);
        let (n, a, fd) = (t * b, self.action_dim(), self.feat_dim());
        assert_eq!(grads.len(), self.params.len(), "backward_seq: grads length");
        assert!(
            d_mean.len() >= n * a && d_value.len() >= n && d_log_std.len() >= a,
            "backward_seq: gradients too short"
        );
        let p = &self.params;
        for (g, d) in grads[self.log_std..self.log_std + a]
            .iter_mut()
            .zip(d_log_std)
        {
            *g += *d;
        }
        fit(&mut cache.d_feat, n * fd);
        fit(&mut cache.d_feat_critic, n * self.critic_feat_dim());
        let body = T::body(&*self.body);
        let SeqCache {
            body: body_cache,
            critic_body: critic_body_cache,
            actor,
            critic,
            d_feat,
            d_feat_critic,
            ..
        } = cache;
        let feat = body.features(body_cache);
        self.actor
            .backward(p, feat, n, actor, &d_mean[..n * a], Some(d_feat), grads);
        let critic_body = self.critic_body.as_ref().map(|cb| T::body(&**cb));
        let critic_feat = match critic_body {
            Some(cb) => cb.features(critic_body_cache),
            None => feat,
        };
        self.critic.backward(
            p,
            critic_feat,
            n,
            critic,
            &d_value[..n],
            Some(d_feat_critic),
            grads,
        );
        match critic_body {
            Some(cb) => {
                body.backward_seq(p, body_cache, d_feat, grads);
                cb.backward_seq(p, critic_body_cache, d_feat_critic, grads);
            }
            None => {
                d_feat
                    .iter_mut()
                    .zip(d_feat_critic.iter())
                    .for_each(|(x, y)| *x += *y);
                body.backward_seq(p, body_cache, d_feat, grads);
            }
        }
    }
}

/// Reusable buffers for [`ActorCritic::step`]. Create once with `Default` and keep.
#[derive(Debug, Default)]
pub struct StepWorkspace<T> {
    body: BodyCache,
    critic_body: BodyCache,
    actor: MlpCache<T>,
    critic: MlpCache<T>,
    h_actor: Vec<T>,
    h_critic: Vec<T>,
}

/// Splits the rows of `h` (`[rows, left + right]`) into their leading `left` and trailing
/// `right` columns (`[rows, left]`, `[rows, right]`).
fn split_columns<T: Copy>(
    h: &[T],
    rows: usize,
    left: usize,
    right: usize,
    l: &mut Vec<T>,
    r: &mut Vec<T>,
) {
    l.clear();
    r.clear();
    if left + right == 0 {
        return;
    }
    for row in h[..rows * (left + right)].chunks_exact(left + right) {
        l.extend_from_slice(&row[..left]);
        r.extend_from_slice(&row[left..]);
    }
}

/// The inverse of [`split_columns`]: the rows of `l` and `r` side by side into `out`
/// (`[rows, left + right]`).
fn join_columns<T: Copy>(l: &[T], r: &[T], rows: usize, left: usize, right: usize, out: &mut [T]) {
    if left + right == 0 {
        return;
    }
    for (i, row) in out[..rows * (left + right)]
        .chunks_exact_mut(left + right)
        .enumerate()
    {
        row[..left].copy_from_slice(&l[i * left..(i + 1) * left]);
        row[left..].copy_from_slice(&r[i * right..(i + 1) * right]);
    }
}

/// Activations of one [`ActorCritic::forward_seq`] call, plus scratch for
/// [`ActorCritic::backward_seq`]. Create once with `Default` and reuse across minibatches.
#[derive(Debug, Default)]
pub struct SeqCache<T> {
    t: usize,
    b: usize,
    body: BodyCache,
    critic_body: BodyCache,
    h_actor: Vec<T>,
    h_critic: Vec<T>,
    final_h: Vec<T>,
    actor: MlpCache<T>,
    critic: MlpCache<T>,
    d_feat: Vec<T>,
    d_feat_critic: Vec<T>,
}

impl<T: Real> SeqCache<T> {
    /// Action means of the last forward pass, `[t * b, action_dim]`, time-major.
    pub fn means(&self) -> &[T] {
        self.actor.output()
    }
    /// Values of the last forward pass, `[t * b]`, time-major.
    pub fn values(&self) -> &[T] {
        self.critic.output()
    }
    /// Sequence length and batch of the last forward pass.
    pub fn shape(&self) -> (usize, usize) {
        (self.t, self.b)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::BodyConfig;
    use crate::gradcheck::rand_vec;

    fn small_config(body: BodyConfig) -> NetConfig {
        crate::gradcheck::small_config(body)
    }

    #[test]
    fn attention_fused_omi_gradients_match_finite_differences_through_time() {
        crate::gradcheck::check_model_gradients(&small_config(
            crate::body::omi::OmiOptions {
                perception: vec![6, 4],
                state: vec![5, 4],
                gru: 4,
                fusion: crate::body::omi::Fusion::Attention,
                attention_width: 3,
                map: vec![],
            }
            .to_config(),
        ));
    }

    #[test]
    fn attention_needs_tokens_of_one_width() {
        let cfg = small_config(
            crate::body::omi::OmiOptions {
                perception: vec![6, 4],
                state: vec![5, 3],
                gru: 4,
                fusion: crate::body::omi::Fusion::Attention,
                attention_width: 3,
                map: vec![],
            }
            .to_config(),
        );
        let err = ActorCritic::<f64>::new(&cfg, 0).unwrap_err().to_string();
        assert!(err.contains("perception") && err.contains("state"), "{err}");
    }

    /// OMI with its own map MLP over a window of 4 trailing state entries (`[map]`).
    fn omi_with_map() -> NetConfig {
        NetConfig {
            state_dim: 3 + 4,
            map_dim: 4,
            ..small_config(
                crate::body::omi::OmiOptions {
                    perception: vec![6, 4],
                    state: vec![5, 3],
                    gru: 4,
                    map: vec![5, 2],
                    ..Default::default()
                }
                .to_config(),
            )
        }
    }

    #[test]
    fn omi_with_a_map_mlp_gradients_match_finite_differences_through_time() {
        let cfg = omi_with_map();
        crate::gradcheck::check_model_gradients(&cfg);
        let net = ActorCritic::<f64>::new(&cfg, 0).unwrap();
        // The state MLP reads the state alone, the map MLP the window, the GRU all three.
        assert_eq!(net.tensor("state.0.weight").unwrap().shape, vec![5, 3]);
        assert_eq!(net.tensor("map.0.weight").unwrap().shape, vec![5, 4]);
        assert_eq!(
            net.tensor("gru.weight_ih_l0").unwrap().shape,
            vec![12, 4 + 3 + 2]
        );
        crate::gradcheck::check_model_gradients(&NetConfig {
            separate_critic: true,
            ..cfg
        });
    }

    /// The window changes what the map MLP reads and nothing else: a network without the
    /// option reads the same window through its state MLP.
    #[test]
    fn omi_map_option_needs_a_window_and_plain_concatenation() {
        let no_window = NetConfig {
            state_dim: 3,
            map_dim: 0,
            ..omi_with_map()
        };
        let err = ActorCritic::<f64>::new(&no_window, 0)
            .unwrap_err()
            .to_string();
        assert!(err.contains("`map`") && err.contains("[sim.map]"), "{err}");
        let mut attention = omi_with_map();
        attention
            .body
            .options
            .insert("fusion".into(), "attention".into());
        attention
            .body
            .options
            .insert("state".into(), serde_json::json!([5, 4]));
        let err = ActorCritic::<f64>::new(&attention, 0)
            .unwrap_err()
            .to_string();
        assert!(err.contains("attention") && err.contains("`map`"), "{err}");
        let too_wide = NetConfig {
            map_dim: 8,
            ..omi_with_map()
        };
        let err = too_wide.validate().unwrap_err().to_string();
        assert!(err.contains("map_dim"), "{err}");
        // Without the option the window is state: the paper's body over 7 state entries.
        let plain = NetConfig {
            body: BodyConfig {
                kind: "omi".into(),
                options: crate::body::omi::OmiOptions {
                    perception: vec![6, 4],
                    state: vec![5, 3],
                    gru: 4,
                    ..Default::default()
                }
                .to_config()
                .options,
            },
            ..omi_with_map()
        };
        let net = ActorCritic::<f64>::new(&plain, 0).unwrap();
        assert_eq!(net.tensor("state.0.weight").unwrap().shape, vec![5, 7]);
        assert!(net.tensor("map.0.weight").is_none());
    }

    #[test]
    fn every_registered_body_passes_the_finite_difference_check() {
        let kinds = crate::gradcheck::check_registered_bodies();
        assert!(
            kinds.contains(&"omi") && kinds.contains(&"mlp"),
            "{kinds:?}"
        );
    }

    /// Separate actor and critic networks (Stable-Baselines3's `MlpPolicy`): an MLP body
    /// with no layer passes the observation to both heads; gradients still check, and
    /// step and sequence passes agree.
    #[test]
    fn an_mlp_body_without_layers_gives_separate_actor_and_critic_networks() {
        let cfg = small_config(crate::body::mlp::MlpOptions { hidden: vec![] }.to_config());
        crate::gradcheck::check_model_gradients(&cfg);
        let net = ActorCritic::<f64>::new(&cfg, 3).unwrap();
        assert!(net.tensors().iter().all(|t| !t.name.starts_with("mlp.")));
    }

    /// The critic's own copy of the body (sb3-contrib's `RecurrentPPO` default): its
    /// tensors are named `critic_body.*`, its GRU state follows the actor's in `h`, the
    /// actor's outputs do not depend on it, and one step agrees with a sequence pass.
    #[test]
    fn a_separate_critic_has_its_own_body_and_state() {
        let shared = NetConfig::default();
        let cfg = NetConfig {
            separate_critic: true,
            ..NetConfig::default()
        };
        let net = ActorCritic::<f64>::new(&cfg, 5).unwrap();
        let plain = ActorCritic::<f64>::new(&shared, 5).unwrap();
        assert_eq!(net.hidden_size(), 256);
        assert_eq!(net.actor_hidden_size(), 128);
        assert!(net.separate_critic() && !plain.separate_critic());
        assert!(net.tensor("critic_body.gru.weight_hh_l0").is_some());
        assert_eq!(
            net.num_params() - plain.num_params(),
            plain
                .tensors()
                .iter()
                .filter(|t| !t.name.starts_with("actor.")
                    && !t.name.starts_with("critic.")
                    && t.name != "log_std")
                .map(|t| t.len())
                .sum::<usize>()
        );
        // The shared network's layout is a prefix-free subset: same names, same order.
        let names = |n: &ActorCritic<f64>| -> Vec<String> {
            n.tensors()
                .iter()
                .map(|t| t.name.clone())
                .filter(|s| !s.starts_with(CRITIC_BODY_PREFIX))
                .collect()
        };
        assert_eq!(names(&net), names(&plain));
        // Step = sequence, and the critic's half of h does not move the actor's outputs.
        let (t, b, hs) = (3, 2, net.hidden_size());
        let obs = rand_vec(t * b * 64, 7);
        let starts = vec![0.0; t * b];
        let h0 = rand_vec(b * hs, 8);
        let cache = assert_step_matches_forward_seq(&net, &obs, &starts, &h0, t, b);
        let mut h_other = h0.clone();
        for row in h_other.chunks_mut(hs) {
            row[128..].iter_mut().for_each(|x| *x += 1.0);
        }
        let mut other = SeqCache::default();
        net.forward_seq(&obs, &h_other, &starts, t, b, &mut other);
        assert_eq!(other.means(), cache.means());
        assert_ne!(other.values(), cache.values());
    }

    #[test]
    fn reset_cuts_the_gradient_into_earlier_steps() {
        // With a start at step 2 for every env, outputs at steps >= 2 do not depend on obs
        // at steps < 2, and h0 only reaches steps 0 and 1.
        let cfg = small_config(
            crate::body::omi::OmiOptions {
                perception: vec![4],
                state: vec![3],
                gru: 3,
                ..Default::default()
            }
            .to_config(),
        );
        let net = ActorCritic::<f64>::new(&cfg, 1).unwrap();
        let (t, b) = (4, 2);
        let obs = rand_vec(t * b * cfg.obs_dim(), 1);
        let mut starts = vec![0.0; t * b];
        starts[2 * b..3 * b].fill(1.0);
        let run = |h0: &[f64]| {
            let mut c = SeqCache::default();
            net.forward_seq(&obs, h0, &starts, t, b, &mut c);
            c.values().to_vec()
        };
        let a = run(&[0.0; 6]);
        let z = run(&[0.9; 6]);
        assert_ne!(a[..2 * b], z[..2 * b]);
        assert_eq!(a[2 * b..], z[2 * b..]);
    }

    #[test]
    fn step_matches_forward_seq() {
        let net = ActorCritic::<f64>::new(&NetConfig::default(), 9).unwrap();
        let (t, b, hs) = (3, 4, net.hidden_size());
        let obs = rand_vec(t * b * 64, 2);
        let mut starts = vec![0.0; t * b];
        starts[b + 2] = 1.0;
        let h0 = rand_vec(b * hs, 3);
        assert_step_matches_forward_seq(&net, &obs, &starts, &h0, t, b);
    }

    /// The learner splits a rollout's inference step into blocks of rows, one per thread
    /// (`reppo-ppo`'s `infer_rows`): a step over some rows must give those rows the bits
    /// of a step over all of them, for every registered body and the paper's network.
    #[test]
    fn a_step_over_a_block_of_rows_gives_those_rows_the_same_bits() {
        for cfg in &every_config() {
            let net = ActorCritic::<f32>::new(cfg, 4).unwrap();
            let (d, hs, a) = (net.obs_dim(), net.hidden_size(), net.action_dim());
            for &n in &[5usize, 20, 40] {
                let obs: Vec<f32> = rand_vec(n * d, 1).iter().map(|&x| x as f32).collect();
                let h0: Vec<f32> = rand_vec(n * hs, 2).iter().map(|&x| x as f32).collect();
                let step = |r: std::ops::Range<usize>| {
                    let mut h = h0[r.start * hs..r.end * hs].to_vec();
                    let (mut m, mut v) = (vec![0.0f32; r.len() * a], vec![0.0f32; r.len()]);
                    let o = &obs[r.start * d..r.end * d];
                    net.step(
                        o,
                        &mut h,
                        r.len(),
                        &mut m,
                        &mut v,
                        &mut StepWorkspace::default(),
                    );
                    (h, m, v)
                };
                let all = step(0..n);
                for cut in [1, n / 2, n - 1] {
                    let (x, y) = (step(0..cut), step(cut..n));
                    let joined = (
                        [x.0, y.0].concat(),
                        [x.1, y.1].concat(),
                        [x.2, y.2].concat(),
                    );
                    let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                    assert_eq!(
                        bits(&joined.0),
                        bits(&all.0),
                        "{:?} n {n} cut {cut}: h",
                        cfg.body.kind
                    );
                    assert_eq!(
                        bits(&joined.1),
                        bits(&all.1),
                        "{:?} n {n} cut {cut}: means",
                        cfg.body.kind
                    );
                    assert_eq!(
                        bits(&joined.2),
                        bits(&all.2),
                        "{:?} n {n} cut {cut}: values",
                        cfg.body.kind
                    );
                }
            }
        }
    }

    /// Every network configuration a test builds: each registered body's example, the
    /// paper's network, the paper's with a separate critic, and `re-ppo-attn`'s.
    fn every_config() -> Vec<NetConfig> {
        let mut configs: Vec<NetConfig> = crate::body::body_entries()
            .iter()
            .map(|e| {
                small_config(BodyConfig {
                    kind: e.kind.into(),
                    options: (e.example)(),
                })
            })
            .collect();
        configs.push(NetConfig::default());
        configs.push(NetConfig {
            separate_critic: true,
            ..NetConfig::default()
        });
        // The attention-fused OMI (`re-ppo-attn`): the registry's example is concatenated.
        configs.push(NetConfig {
            body: crate::body::omi::attention_default(),
            ..NetConfig::default()
        });
        configs.push(omi_with_map());
        configs
    }

    /// One step over `n` rows of `obs` from `h0`: the new state, the means, the values.
    fn one_step(
        net: &ActorCritic<f32>,
        obs: &[f32],
        h0: &[f32],
        n: usize,
    ) -> (Vec<f32>, Vec<f32>, Vec<f32>) {
        let mut h = h0.to_vec();
        let (mut m, mut v) = (vec![0.0f32; n * net.action_dim()], vec![0.0f32; n]);
        net.step(
            obs,
            &mut h,
            n,
            &mut m,
            &mut v,
            &mut StepWorkspace::default(),
        );
        (h, m, v)
    }

    fn bits(v: &[f32]) -> Vec<u32> {
        v.iter().map(|x| x.to_bits()).collect()
    }

    /// An inference step reads the weights transposed (`ActorCritic::step_params`); it
    /// must give the bits of `forward_seq` over one step, which reads them as stored,
    /// for every body, for row counts on both sides of the thin products' limit.
    #[test]
    fn a_step_gives_the_bits_of_a_one_step_sequence() {
        for cfg in &every_config() {
            let net = ActorCritic::<f32>::new(cfg, 5).unwrap();
            let (d, hs) = (net.obs_dim(), net.hidden_size());
            for &n in &[1usize, 5, 8, 16, 17, 40] {
                let obs: Vec<f32> = rand_vec(n * d, 3).iter().map(|&x| x as f32).collect();
                let h0: Vec<f32> = rand_vec(n * hs, 4).iter().map(|&x| x as f32).collect();
                let (h, m, v) = one_step(&net, &obs, &h0, n);
                let mut cache = SeqCache::default();
                net.forward_seq(&obs, &h0, &vec![0.0; n], 1, n, &mut cache);
                let kind = &cfg.body.kind;
                assert_eq!(bits(&m), bits(cache.means()), "{kind} n {n}: means");
                assert_eq!(bits(&v), bits(cache.values()), "{kind} n {n}: values");
                assert_eq!(bits(&h), bits(net.final_hidden(&cache)), "{kind} n {n}: h");
            }
        }
    }

    /// Regression guard for the transposed weights an inference step reads: they are
    /// built from the parameters once, so a change through `params_mut` (the optimiser,
    /// a checkpoint) must reach the next step: after a change the step equals a fresh
    /// network's built from the changed parameters, and after undoing it the first step.
    #[test]
    fn a_step_after_the_parameters_change_reads_the_new_weights() {
        let mut net = ActorCritic::<f32>::new(&NetConfig::default(), 6).unwrap();
        let (d, hs, n) = (net.obs_dim(), net.hidden_size(), 4);
        let obs: Vec<f32> = rand_vec(n * d, 7).iter().map(|&x| x as f32).collect();
        let h0: Vec<f32> = rand_vec(n * hs, 8).iter().map(|&x| x as f32).collect();
        let before = one_step(&net, &obs, &h0, n);
        let fresh = |net: &ActorCritic<f32>| {
            let mut f = ActorCritic::<f32>::new(&NetConfig::default(), 99).unwrap();
            f.params_mut().copy_from_slice(net.params());
            one_step(&f, &obs, &h0, n)
        };
        for v in net.params_mut().iter_mut() {
            *v *= 0.5;
        }
        let after = one_step(&net, &obs, &h0, n);
        assert_ne!(bits(&after.1), bits(&before.1), "the step did not change");
        assert_eq!(bits(&after.1), bits(&fresh(&net).1));
        assert_eq!(bits(&after.0), bits(&fresh(&net).0));
        // A second change, after the step above built the transposed copy again.
        for v in net.params_mut().iter_mut() {
            *v *= 2.0;
        }
        let again = one_step(&net, &obs, &h0, n);
        assert_eq!(bits(&again.1), bits(&before.1));
        assert_eq!(bits(&again.0), bits(&before.0));
    }

    /// Steps `net` one step at a time over `t x b` observations (64 wide, 2 actions),
    /// zeroing the state where an episode starts, and checks every mean, value and the
    /// final state against `forward_seq`; returns the sequence's cache.
    fn assert_step_matches_forward_seq(
        net: &ActorCritic<f64>,
        obs: &[f64],
        starts: &[f64],
        h0: &[f64],
        t: usize,
        b: usize,
    ) -> SeqCache<f64> {
        let hs = net.hidden_size();
        let mut cache = SeqCache::default();
        net.forward_seq(obs, h0, starts, t, b, &mut cache);
        let mut h = h0.to_vec();
        let mut ws = StepWorkspace::default();
        let (mut mean, mut value) = (vec![0.0; b * 2], vec![0.0; b]);
        for s in 0..t {
            for e in 0..b {
                if starts[s * b + e] != 0.0 {
                    h[e * hs..(e + 1) * hs].fill(0.0);
                }
            }
            net.step(
                &obs[s * b * 64..(s + 1) * b * 64],
                &mut h,
                b,
                &mut mean,
                &mut value,
                &mut ws,
            );
            let (want_m, want_v) = (
                &cache.means()[s * b * 2..(s + 1) * b * 2],
                &cache.values()[s * b..(s + 1) * b],
            );
            assert!(mean.iter().zip(want_m).all(|(x, y)| (x - y).abs() < 1e-12));
            assert!(value.iter().zip(want_v).all(|(x, y)| (x - y).abs() < 1e-12));
        }
        assert_eq!(h, net.final_hidden(&cache));
        cache
    }

    #[test]
    fn init_is_deterministic_and_follows_cleanrl() {
        let cfg = NetConfig::default();
        let a = ActorCritic::<f32>::new(&cfg, 17).unwrap();
        let b = ActorCritic::<f32>::new(&cfg, 17).unwrap();
        let c = ActorCritic::<f32>::new(&cfg, 18).unwrap();
        assert_eq!(a.params(), b.params());
        assert_ne!(a.params(), c.params());
        let d = ActorCritic::<f64>::new(&cfg, 17).unwrap();
        assert!(a
            .params()
            .iter()
            .zip(d.params())
            .all(|(x, y)| (*x as f64 - y).abs() < 1e-6));
        // Biases are zero; the actor mean output has row norms 0.01 (orthogonal rows).
        let t = a.tensor("actor.4.weight").unwrap();
        assert_eq!(t.shape, vec![2, 64]);
        let w = &a.params()[t.range()];
        for row in w.chunks(64) {
            let norm: f32 = row.iter().map(|x| x * x).sum::<f32>().sqrt();
            assert!((norm - 0.01).abs() < 1e-6, "{norm}");
        }
        for ti in a.tensors().iter().filter(|t| t.name.contains("bias")) {
            assert!(
                a.params()[ti.range()].iter().all(|x| *x == 0.0),
                "{}",
                ti.name
            );
        }
        assert_eq!(a.log_std(), &[0.0, 0.0]);
    }

    #[test]
    fn tensor_table_uses_pytorch_names_and_shapes() {
        let net = ActorCritic::<f32>::new(&NetConfig::default(), 0).unwrap();
        let names: Vec<(&str, Vec<usize>)> = net
            .tensors()
            .iter()
            .map(|t| (t.name.as_str(), t.shape.clone()))
            .collect();
        let want: Vec<(&str, Vec<usize>)> = vec![
            ("perception.0.weight", vec![128, 60]),
            ("perception.0.bias", vec![128]),
            ("perception.2.weight", vec![64, 128]),
            ("perception.2.bias", vec![64]),
            ("state.0.weight", vec![128, 4]),
            ("state.0.bias", vec![128]),
            ("state.2.weight", vec![64, 128]),
            ("state.2.bias", vec![64]),
            ("gru.weight_ih_l0", vec![384, 128]),
            ("gru.weight_hh_l0", vec![384, 128]),
            ("gru.bias_ih_l0", vec![384]),
            ("gru.bias_hh_l0", vec![384]),
            ("actor.0.weight", vec![64, 128]),
            ("actor.0.bias", vec![64]),
            ("actor.2.weight", vec![64, 64]),
            ("actor.2.bias", vec![64]),
            ("actor.4.weight", vec![2, 64]),
            ("actor.4.bias", vec![2]),
            ("critic.0.weight", vec![64, 128]),
            ("critic.0.bias", vec![64]),
            ("critic.2.weight", vec![64, 64]),
            ("critic.2.bias", vec![64]),
            ("critic.4.weight", vec![1, 64]),
            ("critic.4.bias", vec![1]),
            ("log_std", vec![2]),
        ];
        assert_eq!(names, want);
        let total: usize = net.tensors().iter().map(|t| t.len()).sum();
        assert_eq!(total, net.num_params());
        let mlp = ActorCritic::<f32>::new(
            &NetConfig {
                body: BodyConfig::mlp_default(),
                ..NetConfig::default()
            },
            0,
        )
        .unwrap();
        assert_eq!(mlp.hidden_size(), 0);
        assert_eq!(mlp.tensor("mlp.2.weight").unwrap().shape, vec![128, 128]);
        assert_eq!(mlp.tensor("actor.0.weight").unwrap().shape, vec![64, 128]);
    }
}
