//! The OMI body (paper section 3.2, Table 1): the ray readings through a perception MLP,
//! the state through a state MLP (ReLU after every layer of both), the two feature
//! vectors concatenated (perception first) and fed to a GRU whose state is the feature.
//!
//! Beyond the paper, the `map` option gives the map window (`[map]`, the observation's
//! last [`BodyInput::map_dim`] entries) its own MLP beside the other two, whose features
//! join the GRU's input after the state's: the map read as a map, not as 324 more
//! state numbers. Without it the state MLP reads the window with the state.
//!
//! Tensors: `perception.{0,2,..}`, `state.{0,2,..}` (PyTorch `nn.Sequential` indices),
//! `map.{0,2,..}` (with the `map` option), `gru.weight_ih_l0` `[3H, P + S (+ M)]`, `gru.weight_hh_l0` `[3H, H]`, `gru.bias_ih_l0`,
//! `gru.bias_hh_l0` (`nn.GRU`'s names and gate order `r, z, n`).

use super::{
    check_widths, parse_options, AnyBody, Body, BodyCache, BodyConfig, BodyEntry, BodyInput,
    BodyOptions, BodyPlan,
};
use crate::activation::Activation;
use crate::attention::{AttentionCache, AttentionFusion};
use crate::gru::GruCell;
use crate::init::orthogonal;
use crate::mlp::{fit, Mlp, MlpCache};
use crate::params::{LayoutBuilder, StepParams};
use crate::real::Real;
use crate::NetError;
use rand_pcg::Pcg64Mcg;
use serde::{Deserialize, Serialize};

/// How the perception and state features are joined before the GRU.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Fusion {
    /// Concatenated as they are (the paper's OMI).
    #[default]
    Concat,
    /// Weighted by additive attention, still concatenated ([`crate::attention`]; the
    /// paper's proposed improvement). Needs equal last widths of both MLPs.
    Attention,
}

impl Fusion {
    fn is_concat(&self) -> bool {
        *self == Fusion::Concat
    }
}

fn default_attention_width() -> usize {
    64
}

fn is_default_attention_width(w: &usize) -> bool {
    *w == default_attention_width()
}

/// Options of `kind = "omi"`.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OmiOptions {
    /// Perception MLP widths (paper: 60 -> 128 -> 64).
    pub perception: Vec<usize>,
    /// State MLP widths (paper: 4 -> 128 -> 64).
    pub state: Vec<usize>,
    /// GRU hidden size (paper: 128).
    pub gru: usize,
    /// How the two feature vectors are joined (default: concatenated, as the paper).
    #[serde(skip_serializing_if = "Fusion::is_concat")]
    pub fusion: Fusion,
    /// Width of the attention's projection (with `fusion = "attention"`).
    #[serde(skip_serializing_if = "is_default_attention_width")]
    pub attention_width: usize,
    /// Map MLP widths (e.g. `[128, 64]`): the map window embedded on its own, its
    /// features joining the GRU's input after the state's. Empty (the default, not
    /// written): the state MLP reads the window with the state. Needs a map window.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub map: Vec<usize>,
}

impl Default for OmiOptions {
    fn default() -> Self {
        Self {
            perception: vec![128, 64],
            state: vec![128, 64],
            gru: 128,
            fusion: Fusion::Concat,
            attention_width: default_attention_width(),
            map: Vec::new(),
        }
    }
}

impl OmiOptions {
    /// As a [`BodyConfig`].
    pub fn to_config(&self) -> BodyConfig {
        let Ok(serde_json::Value::Object(options)) = serde_json::to_value(self) else {
            unreachable!("options serialise to a map")
        };
        BodyConfig {
            kind: "omi".into(),
            options,
        }
    }
}

/// The registry entry.
pub static ENTRY: BodyEntry = BodyEntry {
    kind: "omi",
    summary: "OMI: perception MLP on the rays, state MLP on the state, GRU over both (the paper's)",
    build,
    example: || {
        OmiOptions {
            perception: vec![6, 4],
            state: vec![5, 3],
            gru: 4,
            ..OmiOptions::default()
        }
        .to_config()
        .options
    },
};

/// The attention-fused OMI of `re-ppo-attn`, as a body config.
pub fn attention_default() -> BodyConfig {
    OmiOptions {
        fusion: Fusion::Attention,
        ..OmiOptions::default()
    }
    .to_config()
}

fn build(
    options: &BodyOptions,
    input: BodyInput,
    lb: &mut LayoutBuilder,
) -> Result<Box<dyn AnyBody>, NetError> {
    let o: OmiOptions = parse_options("omi", options)?;
    check_widths("omi", "perception", &o.perception, false)?;
    check_widths("omi", "state", &o.state, false)?;
    check_widths("omi", "gru", &[o.gru], false)?;
    let bad = |reason: String| {
        Err(NetError::BodyOptions {
            kind: "omi".into(),
            reason,
        })
    };
    if input.ray_dim == 0 || input.state_dim == 0 {
        return bad("needs ray readings and a state (ray_dim > 0 and state_dim > 0)".into());
    }
    // With its own map MLP, the state MLP reads the state without the window.
    let map_dim = if o.map.is_empty() { 0 } else { input.map_dim };
    if !o.map.is_empty() {
        check_widths("omi", "map", &o.map, false)?;
        if input.map_dim == 0 || input.map_dim >= input.state_dim {
            return bad(format!(
                "`map` = {:?} embeds the map window, but the world has none (map_dim = {}): add a `[sim.map]` table, or drop `map`",
                o.map, input.map_dim
            ));
        }
        if o.fusion != Fusion::Concat {
            return bad(
                "`map` joins a third feature vector; fusion = \"attention\" weighs two: use one or the other"
                    .into(),
            );
        }
    }
    let relu = |n: usize| vec![Activation::Relu; n];
    let perception = Mlp::push(
        lb,
        "perception",
        input.ray_dim,
        &o.perception,
        &relu(o.perception.len()),
    );
    let state = Mlp::push(
        lb,
        "state",
        input.state_dim - map_dim,
        &o.state,
        &relu(o.state.len()),
    );
    let map =
        (!o.map.is_empty()).then(|| Mlp::push(lb, "map", map_dim, &o.map, &relu(o.map.len())));
    let fusion = match o.fusion {
        Fusion::Concat => None,
        Fusion::Attention => {
            check_widths("omi", "attention_width", &[o.attention_width], false)?;
            if perception.out_dim() != state.out_dim() {
                return Err(NetError::BodyOptions {
                    kind: "omi".into(),
                    reason: format!(
                        "fusion = \"attention\" weighs two tokens of one width: the last widths of `perception` ({}) and `state` ({}) must be equal",
                        perception.out_dim(),
                        state.out_dim()
                    ),
                });
            }
            Some(AttentionFusion::push(
                lb,
                "fusion",
                2,
                state.out_dim(),
                o.attention_width,
            ))
        }
    };
    let map_out = map.as_ref().map_or(0, Mlp::out_dim);
    let (h, gru_in) = (o.gru, perception.out_dim() + state.out_dim() + map_out);
    let gru = GruCell {
        input: gru_in,
        hidden: h,
        w_ih: lb.push("gru.weight_ih_l0", &[3 * h, gru_in]),
        w_hh: lb.push("gru.weight_hh_l0", &[3 * h, h]),
        b_ih: lb.push("gru.bias_ih_l0", &[3 * h]),
        b_hh: lb.push("gru.bias_hh_l0", &[3 * h]),
    };
    Ok(Box::new(Omi {
        ray_dim: input.ray_dim,
        perception,
        state,
        map,
        fusion,
        gru,
    }))
}

/// The OMI body's plan.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Omi {
    ray_dim: usize,
    perception: Mlp,
    state: Mlp,
    /// The map window's own MLP (the `map` option).
    map: Option<Mlp>,
    fusion: Option<AttentionFusion>,
    gru: GruCell,
}

/// Buffers of the OMI body.
#[derive(Debug, Default)]
struct OmiCache<T> {
    t: usize,
    b: usize,
    rays: Vec<T>,
    state_in: Vec<T>,
    map_in: Vec<T>,
    perception: MlpCache<T>,
    state: MlpCache<T>,
    map: MlpCache<T>,
    /// Concatenated MLP features `[rows, P + S (+ M)]`.
    feat: Vec<T>,
    /// The attention fusion of `feat` (its output is the GRU input when fused).
    att: AttentionCache<T>,
    /// Gradient w.r.t. `feat` when fused.
    d_concat: Vec<T>,
    /// GRU input projections `[rows, 3H]`.
    gi: Vec<T>,
    /// GRU recurrent projections per step `[rows, 3H]`.
    gh: Vec<T>,
    /// GRU gates `[r|z|n]` per step `[rows, 3H]`.
    gates: Vec<T>,
    /// State entering each step (after reset masking) `[rows, H]`.
    h_prev: Vec<T>,
    /// GRU outputs `[rows, H]`: the features.
    hs: Vec<T>,
    starts: Vec<T>,
    d_feat: Vec<T>,
    d_perception: Vec<T>,
    d_state: Vec<T>,
    d_map: Vec<T>,
    dgi: Vec<T>,
    dgh: Vec<T>,
    dh: Vec<T>,
    dh_prev: Vec<T>,
    /// `weight_hh` transposed, for sequences of a few rows (`GruCell::step`).
    w_hh_t: Vec<T>,
}

impl Omi {
    /// Splits `n` observations, runs the MLPs and concatenates (perception, state, map)
    /// into `c.feat` (`[n, P + S (+ M)]`), then the fusion where there is one. `step`: an
    /// inference step's parameters, whose transposed weights the embeddings and the fusion
    /// then read (the same bits).
    fn features_in<T: Real>(
        &self,
        p: &[T],
        step: Option<StepParams<'_, T>>,
        obs: &[T],
        n: usize,
        c: &mut OmiCache<T>,
    ) {
        let (rd, sd) = (self.ray_dim, self.state.in_dim());
        let md = self.map.as_ref().map_or(0, Mlp::in_dim);
        let od = rd + sd + md;
        fit(&mut c.rays, n * rd);
        fit(&mut c.state_in, n * sd);
        fit(&mut c.map_in, n * md);
        for (row, o) in obs.chunks_exact(od).enumerate().take(n) {
            c.rays[row * rd..(row + 1) * rd].copy_from_slice(&o[..rd]);
            c.state_in[row * sd..(row + 1) * sd].copy_from_slice(&o[rd..rd + sd]);
            c.map_in[row * md..(row + 1) * md].copy_from_slice(&o[rd + sd..]);
        }
        if let Some(sp) = step {
            self.perception
                .forward_step(sp, &c.rays, n, &mut c.perception);
            self.state.forward_step(sp, &c.state_in, n, &mut c.state);
            if let Some(m) = &self.map {
                m.forward_step(sp, &c.map_in, n, &mut c.map);
            }
        } else {
            self.perception.forward(p, &c.rays, n, &mut c.perception);
            self.state.forward(p, &c.state_in, n, &mut c.state);
            if let Some(m) = &self.map {
                m.forward(p, &c.map_in, n, &mut c.map);
            }
        }
        let (po, so) = (self.perception.out_dim(), self.state.out_dim());
        let mo = self.map.as_ref().map_or(0, Mlp::out_dim);
        let w = po + so + mo;
        fit(&mut c.feat, n * w);
        for row in 0..n {
            let f = &mut c.feat[row * w..(row + 1) * w];
            f[..po].copy_from_slice(&c.perception.output()[row * po..(row + 1) * po]);
            f[po..po + so].copy_from_slice(&c.state.output()[row * so..(row + 1) * so]);
            if mo > 0 {
                f[po + so..].copy_from_slice(&c.map.output()[row * mo..(row + 1) * mo]);
            }
        }
        match (&self.fusion, step) {
            (Some(f), Some(sp)) => f.forward_step(sp, &c.feat, n, &mut c.att),
            (Some(f), None) => f.forward(p, &c.feat, n, &mut c.att),
            (None, _) => {}
        }
    }
}

impl<T: Real> OmiCache<T> {
    /// What the GRU reads: the fused or the plain concatenated features.
    fn gru_input(&self, fused: bool) -> &[T] {
        if fused {
            self.att.output()
        } else {
            &self.feat
        }
    }
}

impl BodyPlan for Omi {
    fn out_dim(&self) -> usize {
        self.gru.hidden
    }

    fn hidden_size(&self) -> usize {
        self.gru.hidden
    }

    fn init(&self, p: &mut [f64], rng: &mut Pcg64Mcg) {
        let s2 = std::f64::consts::SQRT_2;
        self.perception
            .init(p, &vec![s2; self.perception.layers.len()], rng);
        self.state.init(p, &vec![s2; self.state.layers.len()], rng);
        if let Some(m) = &self.map {
            m.init(p, &vec![s2; m.layers.len()], rng);
        }
        if let Some(f) = &self.fusion {
            f.init(p, rng);
        }
        let (h, gru) = (self.gru.hidden, &self.gru);
        for (off, cols) in [(gru.w_ih, gru.input), (gru.w_hh, h)] {
            for gate in 0..3 {
                let w = orthogonal(h, cols, 1.0, rng);
                let start = off + gate * h * cols;
                p[start..start + w.len()].copy_from_slice(&w);
            }
        }
    }

    fn forward_flops(&self) -> u64 {
        let lin = |l: &crate::Linear| 2 * (l.in_dim * l.out_dim) as u64;
        self.perception.flops()
            + self.state.flops()
            + self.map.as_ref().map_or(0, Mlp::flops)
            + self.fusion.as_ref().map_or(0, AttentionFusion::flops)
            + lin(&self.gru.input_linear())
            + lin(&self.gru.hidden_linear())
    }

    fn backward_flops(&self) -> u64 {
        // Weight and input gradients of every product but those reading the observation.
        let lin = |l: &crate::Linear| 2 * (l.in_dim * l.out_dim) as u64;
        2 * self.forward_flops()
            - lin(&self.perception.layers[0])
            - lin(&self.state.layers[0])
            - self.map.as_ref().map_or(0, |m| lin(&m.layers[0]))
    }
}

impl<T: Real> Body<T> for Omi {
    fn step(&self, sp: StepParams<'_, T>, obs: &[T], h: &mut [T], n: usize, cache: &mut BodyCache) {
        // The embeddings, the attention fusion (where there is one) and the GRU read their
        // weights transposed.
        let p = sp.params;
        let c = cache.get::<OmiCache<T>>();
        let hs = self.gru.hidden;
        let g3 = 3 * hs;
        self.features_in(p, Some(sp), obs, n, c);
        fit(&mut c.gi, n * g3);
        let fused = self.fusion.is_some();
        let mut gi_buf = std::mem::take(&mut c.gi);
        self.gru
            .input_linear()
            .forward_step(sp, c.gru_input(fused), n, &mut gi_buf);
        c.gi = gi_buf;
        fit(&mut c.h_prev, n * hs);
        c.h_prev.copy_from_slice(&h[..n * hs]);
        fit(&mut c.gh, n * g3);
        fit(&mut c.gates, n * g3);
        fit(&mut c.hs, n * hs);
        self.gru.step(
            p,
            Some(self.gru.hidden_linear().weight_t(sp)),
            &c.gi,
            &c.h_prev,
            n,
            &mut c.gh,
            &mut c.gates,
            &mut c.hs,
        );
        h[..n * hs].copy_from_slice(&c.hs);
        (c.t, c.b) = (1, n);
    }

    fn forward_seq(
        &self,
        p: &[T],
        obs: &[T],
        h0: &[T],
        starts: &[T],
        t: usize,
        b: usize,
        cache: &mut BodyCache,
    ) {
        let c = cache.get::<OmiCache<T>>();
        let hs = self.gru.hidden;
        let (n, g3) = (t * b, 3 * hs);
        assert!(
            h0.len() >= b * hs && starts.len() >= n,
            "Omi::forward_seq: h0 or starts too short"
        );
        (c.t, c.b) = (t, b);
        self.features_in(p, None, obs, n, c);
        fit(&mut c.gi, n * g3);
        let fused = self.fusion.is_some();
        let mut gi_buf = std::mem::take(&mut c.gi);
        self.gru
            .input_linear()
            .forward(p, c.gru_input(fused), n, &mut gi_buf);
        c.gi = gi_buf;
        fit(&mut c.starts, n);
        c.starts.copy_from_slice(&starts[..n]);
        for buf in [&mut c.gh, &mut c.gates] {
            fit(buf, n * g3);
        }
        fit(&mut c.h_prev, n * hs);
        fit(&mut c.hs, n * hs);
        // A few sequences per step: read the recurrent weight transposed (same bits). Not
        // in a bf16 scope, which packs the weight itself once (`crate::bf16`).
        let thin = b <= crate::thin_gemm::THIN_ROWS && !crate::bf16::active();
        if thin {
            self.gru.hidden_linear().transpose_weight(p, &mut c.w_hh_t);
        }
        for s in 0..t {
            let rows = s * b..(s + 1) * b;
            // The state entering step s: h0 or the previous output, zeroed on a start.
            let hp = &mut c.h_prev[rows.start * hs..rows.end * hs];
            hp.copy_from_slice(if s == 0 {
                &h0[..b * hs]
            } else {
                &c.hs[(rows.start - b) * hs..rows.start * hs]
            });
            for (row, hrow) in hp.chunks_exact_mut(hs).enumerate() {
                if starts[s * b + row] != T::ZERO {
                    hrow.fill(T::ZERO);
                }
            }
            self.gru.step(
                p,
                thin.then_some(&c.w_hh_t[..]),
                &c.gi[rows.start * g3..rows.end * g3],
                &c.h_prev[rows.start * hs..rows.end * hs],
                b,
                &mut c.gh[rows.start * g3..rows.end * g3],
                &mut c.gates[rows.start * g3..rows.end * g3],
                &mut c.hs[rows.start * hs..rows.end * hs],
            );
        }
    }

    fn features<'c>(&self, cache: &'c BodyCache) -> &'c [T] {
        cache.peek::<OmiCache<T>>().map_or(&[], |c| &c.hs)
    }

    fn final_hidden<'c>(&self, cache: &'c BodyCache) -> &'c [T] {
        let Some(c) = cache.peek::<OmiCache<T>>() else {
            return &[];
        };
        let (t, b, hs) = (c.t, c.b, self.gru.hidden);
        if t == 0 {
            return &[];
        }
        &c.hs[(t - 1) * b * hs..t * b * hs]
    }

    fn backward_seq(&self, p: &[T], cache: &mut BodyCache, d_feat: &[T], grads: &mut [T]) {
        let c = cache.get::<OmiCache<T>>();
        let (t, b, hs) = (c.t, c.b, self.gru.hidden);
        let (n, g3) = (t * b, 3 * hs);
        fit(&mut c.dgi, n * g3);
        fit(&mut c.dgh, n * g3);
        fit(&mut c.dh, b * hs);
        fit(&mut c.dh_prev, b * hs);
        // dh_prev holds the gradient carried into the step being processed.
        c.dh_prev.fill(T::ZERO);
        for s in (0..t).rev() {
            let r1 = s * b * hs..(s + 1) * b * hs;
            let r3 = s * b * g3..(s + 1) * b * g3;
            c.dh.iter_mut()
                .zip(&d_feat[r1.clone()])
                .zip(c.dh_prev.iter())
                .for_each(|((d, f), h)| *d = *f + *h);
            self.gru.step_backward(
                p,
                &c.gh[r3.clone()],
                &c.gates[r3.clone()],
                &c.h_prev[r1],
                &c.dh,
                b,
                &mut c.dgi[r3.clone()],
                &mut c.dgh[r3],
                &mut c.dh_prev,
            );
            // The state entering a start step was a constant zero: nothing flows back.
            for (row, drow) in c.dh_prev.chunks_exact_mut(hs).enumerate() {
                if c.starts[s * b + row] != T::ZERO {
                    drow.fill(T::ZERO);
                }
            }
        }
        // Weight gradients of both GRU projections as one GEMM each over all rows.
        self.gru
            .hidden_linear()
            .backward_params(&c.h_prev, n, &c.dgh, grads);
        fit(&mut c.d_feat, n * self.gru.input);
        let fused = self.fusion.is_some();
        let mut d_feat_buf = std::mem::take(&mut c.d_feat);
        self.gru.input_linear().backward(
            p,
            c.gru_input(fused),
            n,
            &c.dgi,
            Some(&mut d_feat_buf),
            grads,
        );
        c.d_feat = d_feat_buf;
        if let Some(f) = &self.fusion {
            fit(&mut c.d_concat, n * f.dim());
            f.backward(p, n, &mut c.att, &c.d_feat, &mut c.d_concat, grads);
            std::mem::swap(&mut c.d_feat, &mut c.d_concat);
        }
        let (po, so) = (self.perception.out_dim(), self.state.out_dim());
        let mo = self.map.as_ref().map_or(0, Mlp::out_dim);
        let w = po + so + mo;
        fit(&mut c.d_perception, n * po);
        fit(&mut c.d_state, n * so);
        fit(&mut c.d_map, n * mo);
        for row in 0..n {
            let f = &c.d_feat[row * w..(row + 1) * w];
            c.d_perception[row * po..(row + 1) * po].copy_from_slice(&f[..po]);
            c.d_state[row * so..(row + 1) * so].copy_from_slice(&f[po..po + so]);
            c.d_map[row * mo..(row + 1) * mo].copy_from_slice(&f[po + so..]);
        }
        self.perception.backward(
            p,
            &c.rays,
            n,
            &mut c.perception,
            &c.d_perception,
            None,
            grads,
        );
        self.state
            .backward(p, &c.state_in, n, &mut c.state, &c.d_state, None, grads);
        if let Some(m) = &self.map {
            m.backward(p, &c.map_in, n, &mut c.map, &c.d_map, None, grads);
        }
    }
}
