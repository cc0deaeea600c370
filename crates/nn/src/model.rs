//! The actor-critic network: body (OMI or MLP), actor and critic heads, `log_std`.
//!
//! See the crate documentation for the parameter names and shapes.

use crate::activation::Activation;
use crate::config::{Body, NetConfig};
use crate::gru::GruCell;
use crate::init::orthogonal;
use crate::linear::Linear;
use crate::mlp::{fit, Mlp, MlpCache};
use crate::params::{LayoutBuilder, TensorInfo};
use crate::real::Real;
use crate::NetError;
use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;

/// The feature extractor, resolved to layers.
#[derive(Clone, Debug, PartialEq)]
enum BodyNet {
    Omi {
        perception: Mlp,
        state: Mlp,
        gru: GruCell,
    },
    Mlp {
        mlp: Mlp,
    },
}

/// The actor-critic network with its parameters in one flat buffer.
#[derive(Clone, Debug, PartialEq)]
pub struct ActorCritic<T> {
    config: NetConfig,
    params: Vec<T>,
    tensors: Vec<TensorInfo>,
    body: BodyNet,
    actor: Mlp,
    critic: Mlp,
    log_std: usize,
}

/// Appends an MLP named `prefix.{0,2,4,..}` (PyTorch `nn.Sequential` indices, activations in
/// between) to the layout.
fn push_mlp(
    lb: &mut LayoutBuilder,
    prefix: &str,
    input: usize,
    widths: &[usize],
    acts: &[Activation],
) -> Mlp {
    let mut layers = Vec::with_capacity(widths.len());
    let mut in_dim = input;
    for (i, &out_dim) in widths.iter().enumerate() {
        let weight = lb.push(format!("{prefix}.{}.weight", 2 * i), &[out_dim, in_dim]);
        let bias = lb.push(format!("{prefix}.{}.bias", 2 * i), &[out_dim]);
        layers.push(Linear {
            in_dim,
            out_dim,
            weight,
            bias,
        });
        in_dim = out_dim;
    }
    Mlp {
        layers,
        acts: acts.to_vec(),
    }
}

/// Writes CleanRL's initialisation of `mlp`: orthogonal weights with `gains[i]`, zero biases.
fn init_mlp(params: &mut [f64], mlp: &Mlp, gains: &[f64], rng: &mut Pcg64Mcg) {
    for (l, &g) in mlp.layers.iter().zip(gains) {
        let w = orthogonal(l.out_dim, l.in_dim, g, rng);
        params[l.weight..l.weight + w.len()].copy_from_slice(&w);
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

impl<T: Real> ActorCritic<T> {
    /// Builds the network and initialises it deterministically from `seed`, as CleanRL's PPO
    /// does: orthogonal weights with gain sqrt(2) for hidden layers, 0.01 for the actor's mean
    /// output, 1.0 for the critic's value output, 1.0 for each GRU gate block; zero biases;
    /// `log_std = init_log_std`.
    ///
    /// Weights are drawn in `f64` in layout order, then cast: `f32` and `f64` models from the
    /// same seed agree up to rounding.
    pub fn new(config: &NetConfig, seed: u64) -> Result<Self, NetError> {
        config.validate()?;
        let relu_all = |n: usize| vec![Activation::Relu; n];
        let mut lb = LayoutBuilder::default();
        let (body, feat) = match &config.body {
            Body::Omi {
                perception,
                state,
                gru,
            } => {
                let p = push_mlp(
                    &mut lb,
                    "perception",
                    config.ray_dim,
                    perception,
                    &relu_all(perception.len()),
                );
                let s = push_mlp(
                    &mut lb,
                    "state",
                    config.state_dim,
                    state,
                    &relu_all(state.len()),
                );
                let (h, input) = (*gru, p.out_dim() + s.out_dim());
                let w_ih = lb.push("gru.weight_ih_l0", &[3 * h, input]);
                let w_hh = lb.push("gru.weight_hh_l0", &[3 * h, h]);
                let b_ih = lb.push("gru.bias_ih_l0", &[3 * h]);
                let b_hh = lb.push("gru.bias_hh_l0", &[3 * h]);
                (
                    BodyNet::Omi {
                        perception: p,
                        state: s,
                        gru: GruCell {
                            input,
                            hidden: h,
                            w_ih,
                            w_hh,
                            b_ih,
                            b_hh,
                        },
                    },
                    h,
                )
            }
            Body::Mlp { hidden } => {
                let m = push_mlp(
                    &mut lb,
                    "mlp",
                    config.obs_dim(),
                    hidden,
                    &relu_all(hidden.len()),
                );
                let f = m.out_dim();
                (BodyNet::Mlp { mlp: m }, f)
            }
        };
        let (aw, aa) = head_widths(&config.actor, config.action_dim);
        let actor = push_mlp(&mut lb, "actor", feat, &aw, &aa);
        let (cw, ca) = head_widths(&config.critic, 1);
        let critic = push_mlp(&mut lb, "critic", feat, &cw, &ca);
        let log_std = lb.push("log_std", &[config.action_dim]);

        let mut p = vec![0.0f64; lb.len()];
        let mut rng = Pcg64Mcg::seed_from_u64(seed);
        let s2 = std::f64::consts::SQRT_2;
        match &body {
            BodyNet::Omi {
                perception,
                state,
                gru,
            } => {
                init_mlp(
                    &mut p,
                    perception,
                    &vec![s2; perception.layers.len()],
                    &mut rng,
                );
                init_mlp(&mut p, state, &vec![s2; state.layers.len()], &mut rng);
                let h = gru.hidden;
                for (off, cols) in [(gru.w_ih, gru.input), (gru.w_hh, h)] {
                    for gate in 0..3 {
                        let w = orthogonal(h, cols, 1.0, &mut rng);
                        let start = off + gate * h * cols;
                        p[start..start + w.len()].copy_from_slice(&w);
                    }
                }
            }
            BodyNet::Mlp { mlp } => init_mlp(&mut p, mlp, &vec![s2; mlp.layers.len()], &mut rng),
        }
        let gains = |hidden: usize, last: f64| {
            let mut g = vec![s2; hidden];
            g.push(last);
            g
        };
        init_mlp(&mut p, &actor, &gains(config.actor.len(), 0.01), &mut rng);
        init_mlp(&mut p, &critic, &gains(config.critic.len(), 1.0), &mut rng);
        p[log_std..log_std + config.action_dim].fill(config.init_log_std);

        Ok(Self {
            config: config.clone(),
            params: p.into_iter().map(T::from_f64).collect(),
            tensors: lb.finish(),
            body,
            actor,
            critic,
            log_std,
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
            body: self.body.clone(),
            actor: self.actor.clone(),
            critic: self.critic.clone(),
            log_std: self.log_std,
        }
    }

    /// The configuration it was built from.
    pub fn config(&self) -> &NetConfig {
        &self.config
    }
    /// GRU hidden size; 0 for the MLP body (no recurrent state).
    pub fn hidden_size(&self) -> usize {
        match &self.body {
            BodyNet::Omi { gru, .. } => gru.hidden,
            BodyNet::Mlp { .. } => 0,
        }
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
        &mut self.params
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
    /// Offset of `log_std` in the flat buffer (its gradient lives at the same offset).
    pub fn log_std_offset(&self) -> usize {
        self.log_std
    }
    /// Body output width (the heads' input).
    fn feat_dim(&self) -> usize {
        self.actor.in_dim()
    }

    /// Floating-point operations of the matrix products (2 m n k each) for a forward pass over
    /// `rows` rows, counting the GRU recurrence once per row.
    pub fn forward_flops(&self, rows: usize) -> u64 {
        let lin = |l: &Linear| 2 * (l.in_dim * l.out_dim) as u64;
        let mlp = |m: &Mlp| m.layers.iter().map(lin).sum::<u64>();
        let body = match &self.body {
            BodyNet::Omi {
                perception,
                state,
                gru,
            } => {
                mlp(perception) + mlp(state) + lin(&gru.input_linear()) + lin(&gru.hidden_linear())
            }
            BodyNet::Mlp { mlp: m } => mlp(m),
        };
        rows as u64 * (body + mlp(&self.actor) + mlp(&self.critic))
    }

    /// Floating-point operations of the matrix products of a backward pass over `rows` rows:
    /// one GEMM for the weight gradient of every layer, one for the input gradient of every
    /// layer but the two that read the observation.
    pub fn backward_flops(&self, rows: usize) -> u64 {
        let lin = |l: &Linear| 2 * (l.in_dim * l.out_dim) as u64;
        let first = match &self.body {
            BodyNet::Omi {
                perception, state, ..
            } => lin(&perception.layers[0]) + lin(&state.layers[0]),
            BodyNet::Mlp { mlp } => lin(&mlp.layers[0]),
        };
        2 * self.forward_flops(rows) - rows as u64 * first
    }

    /// One inference step for `batch` environments.
    ///
    /// `obs` is `[batch, obs_dim]`; `h` (`[batch, hidden_size]`, empty for the MLP body) is
    /// the recurrent state, replaced by the new one. Zero a row of `h` yourself when its
    /// episode restarts. Writes the action means `[batch, action_dim]` and values `[batch]`.
    /// Allocation-free once `ws` has seen a batch this large.
    ///
    /// # Panics
    /// If a slice is shorter than its shape.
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
        assert!(
            obs.len() >= batch * od && h.len() >= batch * hs,
            "step: obs or h too short"
        );
        assert!(
            mean_out.len() >= batch * a && value_out.len() >= batch,
            "step: outputs too short"
        );
        let p = &self.params;
        let feat: &[T] = match &self.body {
            BodyNet::Omi {
                perception,
                state,
                gru,
            } => {
                omi_features(
                    self.config.ray_dim,
                    perception,
                    state,
                    p,
                    &obs[..batch * od],
                    batch,
                    &mut ws.omi,
                );
                let g3 = 3 * hs;
                fit(&mut ws.gi, batch * g3);
                gru.input_linear()
                    .forward(p, &ws.omi.feat, &mut ws.gi, batch);
                fit(&mut ws.h_prev, batch * hs);
                ws.h_prev.copy_from_slice(&h[..batch * hs]);
                fit(&mut ws.gh, batch * g3);
                fit(&mut ws.gates, batch * g3);
                gru.step(
                    p,
                    &ws.gi,
                    &ws.h_prev,
                    &mut ws.gh,
                    &mut ws.gates,
                    &mut h[..batch * hs],
                    batch,
                );
                &h[..batch * hs]
            }
            BodyNet::Mlp { mlp } => {
                mlp.forward(p, &obs[..batch * od], batch, &mut ws.body);
                ws.body.output()
            }
        };
        self.actor.forward(p, feat, batch, &mut ws.actor);
        self.critic.forward(p, feat, batch, &mut ws.critic);
        mean_out[..batch * a].copy_from_slice(ws.actor.output());
        value_out[..batch].copy_from_slice(ws.critic.output());
    }

    /// Forward pass over a time-major sequence batch, keeping every activation in `cache`
    /// for [`backward_seq`](Self::backward_seq).
    ///
    /// `obs` is `[t, b, obs_dim]`; `h0` the state before step 0 (`[b, hidden_size]`);
    /// `starts` (`[t, b]`) is 1.0 where an episode starts at step `t`: the state entering that
    /// step is zeroed, exactly as the rollout did. For the MLP body `h0` and `starts` are
    /// ignored (they may be empty). Results: [`SeqCache::means`] (`[t * b, action_dim]`),
    /// [`SeqCache::values`] (`[t * b]`), [`SeqCache::final_hidden`].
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
        let (od, hs) = (self.obs_dim(), self.hidden_size());
        let n = t * b;
        assert!(obs.len() >= n * od, "forward_seq: obs too short");
        cache.t = t;
        cache.b = b;
        let p = &self.params;
        match &self.body {
            BodyNet::Omi {
                perception,
                state,
                gru,
            } => {
                assert!(
                    h0.len() >= b * hs && starts.len() >= n,
                    "forward_seq: h0 or starts too short"
                );
                omi_features(
                    self.config.ray_dim,
                    perception,
                    state,
                    p,
                    &obs[..n * od],
                    n,
                    &mut cache.omi,
                );
                let g3 = 3 * hs;
                fit(&mut cache.gi, n * g3);
                gru.input_linear()
                    .forward(p, &cache.omi.feat, &mut cache.gi, n);
                fit(&mut cache.starts, n);
                cache.starts.copy_from_slice(&starts[..n]);
                for buf in [&mut cache.gh, &mut cache.gates] {
                    fit(buf, n * g3);
                }
                fit(&mut cache.h_prev, n * hs);
                fit(&mut cache.hs, n * hs);
                for s in 0..t {
                    let rows = s * b..(s + 1) * b;
                    // The state entering step s: h0 or the previous output, zeroed on a start.
                    let hp = &mut cache.h_prev[rows.start * hs..rows.end * hs];
                    hp.copy_from_slice(if s == 0 {
                        &h0[..b * hs]
                    } else {
                        &cache.hs[(rows.start - b) * hs..rows.start * hs]
                    });
                    for (row, hrow) in hp.chunks_exact_mut(hs).enumerate() {
                        if starts[s * b + row] != T::ZERO {
                            hrow.fill(T::ZERO);
                        }
                    }
                    gru.step(
                        p,
                        &cache.gi[rows.start * g3..rows.end * g3],
                        &cache.h_prev[rows.start * hs..rows.end * hs],
                        &mut cache.gh[rows.start * g3..rows.end * g3],
                        &mut cache.gates[rows.start * g3..rows.end * g3],
                        &mut cache.hs[rows.start * hs..rows.end * hs],
                        b,
                    );
                }
                self.actor.forward(p, &cache.hs, n, &mut cache.actor);
                self.critic.forward(p, &cache.hs, n, &mut cache.critic);
            }
            BodyNet::Mlp { mlp } => {
                cache.hs.clear(); // no recurrent state: final_hidden() is empty
                fit(&mut cache.obs, n * od);
                cache.obs.copy_from_slice(&obs[..n * od]);
                mlp.forward(p, &cache.obs, n, &mut cache.body);
                self.actor
                    .forward(p, cache.body.output(), n, &mut cache.actor);
                self.critic
                    .forward(p, cache.body.output(), n, &mut cache.critic);
            }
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
        let (n, a, fd, hs) = (
            t * b,
            self.action_dim(),
            self.feat_dim(),
            self.hidden_size(),
        );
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
        fit(&mut cache.d_feat_critic, n * fd);
        let SeqCache {
            omi,
            gi: _,
            gh,
            gates,
            h_prev,
            hs: hs_buf,
            starts,
            obs,
            body,
            actor,
            critic,
            d_feat,
            d_feat_critic,
            dgi,
            dgh,
            dh,
            dh_prev,
            ..
        } = cache;
        let feat_in: &[T] = match &self.body {
            BodyNet::Omi { .. } => hs_buf,
            BodyNet::Mlp { .. } => body.output(),
        };
        self.actor
            .backward(p, feat_in, n, actor, &d_mean[..n * a], Some(d_feat), grads);
        self.critic.backward(
            p,
            feat_in,
            n,
            critic,
            &d_value[..n],
            Some(d_feat_critic),
            grads,
        );
        d_feat
            .iter_mut()
            .zip(d_feat_critic.iter())
            .for_each(|(x, y)| *x += *y);
        match &self.body {
            BodyNet::Omi {
                perception,
                state,
                gru,
            } => {
                let g3 = 3 * hs;
                fit(dgi, n * g3);
                fit(dgh, n * g3);
                fit(dh, b * hs);
                fit(dh_prev, b * hs);
                // dh_prev holds the gradient carried into the step being processed.
                dh_prev.fill(T::ZERO);
                for s in (0..t).rev() {
                    let r1 = s * b * hs..(s + 1) * b * hs;
                    let r3 = s * b * g3..(s + 1) * b * g3;
                    dh.iter_mut()
                        .zip(&d_feat[r1.clone()])
                        .zip(dh_prev.iter())
                        .for_each(|((d, f), c)| *d = *f + *c);
                    gru.step_backward(
                        p,
                        &gh[r3.clone()],
                        &gates[r3.clone()],
                        &h_prev[r1],
                        dh,
                        &mut dgi[r3.clone()],
                        &mut dgh[r3],
                        dh_prev,
                        b,
                    );
                    // The state entering a start step was a constant zero: nothing flows back.
                    for (row, drow) in dh_prev.chunks_exact_mut(hs).enumerate() {
                        if starts[s * b + row] != T::ZERO {
                            drow.fill(T::ZERO);
                        }
                    }
                }
                // Weight gradients of both GRU projections as one GEMM each over all rows.
                gru.hidden_linear().backward_params(h_prev, dgh, grads, n);
                let input = gru.input;
                fit(&mut omi.d_feat, n * input);
                gru.input_linear()
                    .backward(p, &omi.feat, dgi, Some(&mut omi.d_feat), grads, n);
                omi_backward(perception, state, p, n, omi, grads);
            }
            BodyNet::Mlp { mlp } => mlp.backward(p, obs, n, body, d_feat, None, grads),
        }
    }
}

/// OMI feature extraction: split the observation, run both MLPs, concatenate (perception
/// first) into `c.feat` (`[n, p_out + s_out]`).
fn omi_features<T: Real>(
    ray_dim: usize,
    perception: &Mlp,
    state: &Mlp,
    p: &[T],
    obs: &[T],
    n: usize,
    c: &mut OmiCache<T>,
) {
    let sd = state.in_dim();
    let od = ray_dim + sd;
    fit(&mut c.rays, n * ray_dim);
    fit(&mut c.state_in, n * sd);
    for (row, o) in obs.chunks_exact(od).enumerate().take(n) {
        c.rays[row * ray_dim..(row + 1) * ray_dim].copy_from_slice(&o[..ray_dim]);
        c.state_in[row * sd..(row + 1) * sd].copy_from_slice(&o[ray_dim..]);
    }
    perception.forward(p, &c.rays, n, &mut c.perception);
    state.forward(p, &c.state_in, n, &mut c.state);
    let (po, so) = (perception.out_dim(), state.out_dim());
    fit(&mut c.feat, n * (po + so));
    for row in 0..n {
        let f = &mut c.feat[row * (po + so)..(row + 1) * (po + so)];
        f[..po].copy_from_slice(&c.perception.output()[row * po..(row + 1) * po]);
        f[po..].copy_from_slice(&c.state.output()[row * so..(row + 1) * so]);
    }
}

/// Backward of [`omi_features`] given `c.d_feat`; the observation gets no gradient.
fn omi_backward<T: Real>(
    perception: &Mlp,
    state: &Mlp,
    p: &[T],
    n: usize,
    c: &mut OmiCache<T>,
    grads: &mut [T],
) {
    let (po, so) = (perception.out_dim(), state.out_dim());
    fit(&mut c.d_perception, n * po);
    fit(&mut c.d_state, n * so);
    for row in 0..n {
        let f = &c.d_feat[row * (po + so)..(row + 1) * (po + so)];
        c.d_perception[row * po..(row + 1) * po].copy_from_slice(&f[..po]);
        c.d_state[row * so..(row + 1) * so].copy_from_slice(&f[po..]);
    }
    perception.backward(
        p,
        &c.rays,
        n,
        &mut c.perception,
        &c.d_perception,
        None,
        grads,
    );
    state.backward(p, &c.state_in, n, &mut c.state, &c.d_state, None, grads);
}

/// Buffers of the OMI feature extractor.
#[derive(Clone, Debug, Default)]
struct OmiCache<T> {
    rays: Vec<T>,
    state_in: Vec<T>,
    perception: MlpCache<T>,
    state: MlpCache<T>,
    feat: Vec<T>,
    d_feat: Vec<T>,
    d_perception: Vec<T>,
    d_state: Vec<T>,
}

/// Reusable buffers for [`ActorCritic::step`]. Create once with `Default` and keep.
#[derive(Clone, Debug, Default)]
pub struct StepWorkspace<T> {
    omi: OmiCache<T>,
    gi: Vec<T>,
    gh: Vec<T>,
    gates: Vec<T>,
    h_prev: Vec<T>,
    body: MlpCache<T>,
    actor: MlpCache<T>,
    critic: MlpCache<T>,
}

/// Activations of one [`ActorCritic::forward_seq`] call, plus scratch for
/// [`ActorCritic::backward_seq`]. Create once with `Default` and reuse across minibatches.
#[derive(Clone, Debug, Default)]
pub struct SeqCache<T> {
    t: usize,
    b: usize,
    omi: OmiCache<T>,
    /// GRU input projections `[t*b, 3H]`.
    gi: Vec<T>,
    /// GRU recurrent projections per step `[t*b, 3H]`.
    gh: Vec<T>,
    /// GRU gates `[r|z|n]` per step `[t*b, 3H]`.
    gates: Vec<T>,
    /// State entering each step (after reset masking) `[t*b, H]`.
    h_prev: Vec<T>,
    /// GRU outputs `[t*b, H]`.
    hs: Vec<T>,
    starts: Vec<T>,
    obs: Vec<T>,
    body: MlpCache<T>,
    actor: MlpCache<T>,
    critic: MlpCache<T>,
    d_feat: Vec<T>,
    d_feat_critic: Vec<T>,
    dgi: Vec<T>,
    dgh: Vec<T>,
    dh: Vec<T>,
    dh_prev: Vec<T>,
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
    /// The GRU state after the last step, `[b, H]` (empty for the MLP body).
    pub fn final_hidden(&self) -> &[T] {
        let (t, b) = (self.t, self.b);
        if self.hs.is_empty() || t == 0 {
            return &[];
        }
        let hs = self.hs.len() / (t * b);
        &self.hs[(t - 1) * b * hs..t * b * hs]
    }
    /// Sequence length and batch of the last forward pass.
    pub fn shape(&self) -> (usize, usize) {
        (self.t, self.b)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testutil::{assert_grad_close, fd_grad, rand_vec};

    fn small_config(body: Body) -> NetConfig {
        NetConfig {
            ray_dim: 5,
            state_dim: 3,
            action_dim: 2,
            body,
            actor: vec![4, 3],
            critic: vec![5],
            init_log_std: -0.3,
        }
    }

    /// Loss sum(c1 * mean) + sum(c2 * value) + c3 . log_std through a T=5, B=3 unroll with
    /// episode starts in the middle; compares backward_seq with central differences in every
    /// parameter.
    fn check_model_gradients(body: Body) {
        let cfg = small_config(body);
        let mut net = ActorCritic::<f64>::new(&cfg, 3).unwrap();
        // Non-zero biases and a non-tiny actor output, so every parameter matters.
        let noise = rand_vec(net.num_params(), 40);
        net.params_mut()
            .iter_mut()
            .zip(&noise)
            .for_each(|(p, r)| *p += 0.3 * r);
        let (t, b, hs) = (5, 3, net.hidden_size());
        let obs = rand_vec(t * b * cfg.obs_dim(), 41);
        let h0 = rand_vec(b * hs, 42);
        let mut starts = vec![0.0; t * b];
        starts[2 * b + 1] = 1.0; // env 1 restarts at step 2
        starts[3 * b] = 1.0; // env 0 restarts at step 3
        let c1 = rand_vec(t * b * 2, 43);
        let c2 = rand_vec(t * b, 44);
        let c3 = rand_vec(2, 45);
        let loss = |p: &[f64]| {
            let mut m = net.clone();
            m.params_mut().copy_from_slice(p);
            let mut cache = SeqCache::default();
            m.forward_seq(&obs, &h0, &starts, t, b, &mut cache);
            let dot = |x: &[f64], y: &[f64]| x.iter().zip(y).map(|(a, b)| a * b).sum::<f64>();
            dot(cache.means(), &c1) + dot(cache.values(), &c2) + dot(m.log_std(), &c3)
        };
        let mut cache = SeqCache::default();
        net.forward_seq(&obs, &h0, &starts, t, b, &mut cache);
        let mut grads = vec![0.0; net.num_params()];
        net.backward_seq(&mut cache, &c1, &c2, &c3, &mut grads);
        let numeric = fd_grad(net.params(), loss);
        assert_grad_close(&grads, &numeric, 1e-6);
        // Every tensor gets some gradient.
        for ti in net.tensors() {
            assert!(
                grads[ti.range()].iter().any(|g| g.abs() > 1e-8),
                "{} has no gradient",
                ti.name
            );
        }
        // Accumulation: a second backward doubles the gradient.
        net.forward_seq(&obs, &h0, &starts, t, b, &mut cache);
        net.backward_seq(&mut cache, &c1, &c2, &c3, &mut grads);
        let doubled: Vec<f64> = numeric.iter().map(|g| 2.0 * g).collect();
        assert_grad_close(&grads, &doubled, 2e-6);
    }

    #[test]
    fn omi_model_gradients_match_finite_differences_through_time() {
        check_model_gradients(Body::Omi {
            perception: vec![6, 4],
            state: vec![5, 3],
            gru: 4,
        });
    }

    #[test]
    fn mlp_model_gradients_match_finite_differences() {
        check_model_gradients(Body::Mlp { hidden: vec![6, 5] });
    }

    #[test]
    fn reset_cuts_the_gradient_into_earlier_steps() {
        // With a start at step 2 for every env, outputs at steps >= 2 do not depend on obs
        // at steps < 2, and h0 only reaches steps 0 and 1.
        let cfg = small_config(Body::Omi {
            perception: vec![4],
            state: vec![3],
            gru: 3,
        });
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
        let mut cache = SeqCache::default();
        net.forward_seq(&obs, &h0, &starts, t, b, &mut cache);
        let mut h = h0.clone();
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
        assert_eq!(h, cache.final_hidden());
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
                body: Body::mlp_default(),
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
