//! Attention-weighted fusion of feature tokens: the paper's proposed improvement of OMI
//! (section 5: "the direct concatenation ignores the weight between the perception and
//! the state information ... an attention mechanism can be introduced to weigh the
//! fusion").
//!
//! Each row holds `K` tokens of width `E` side by side (`[n, K * E]`, e.g. the perception
//! and the state embeddings of OMI). Additive (Bahdanau) attention scores each token and
//! the tokens are re-weighted by the softmax of the scores, keeping the concatenated
//! layout so the GRU after it reads the same width:
//!
//! ```text
//! u_k   = tanh(W x_k + b)            W [A, E], b [A]      (`<prefix>.proj`)
//! s_k   = w . u_k                     w [1, A], no bias    (`<prefix>.score`)
//! a     = softmax_k(s_k)
//! y_k   = a_k x_k                     y = [y_1 | ... | y_K]
//! ```
//!
//! In PyTorch: `a = softmax(score(tanh(proj(tokens))).squeeze(-1), -1)`,
//! `y = (a.unsqueeze(-1) * tokens).flatten(1)` with `proj = nn.Linear(E, A)`,
//! `score = nn.Linear(A, 1, bias=False)`.

use crate::activation::Activation;
use crate::init::orthogonal;
use crate::linear::Linear;
use crate::mlp::fit;
use crate::params::{LayoutBuilder, StepParams};
use crate::real::Real;
use rand_pcg::Pcg64Mcg;

/// The fusion layer: shapes and offsets into a flat parameter buffer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct AttentionFusion {
    /// Tokens per row.
    pub tokens: usize,
    /// Width of each token.
    pub width: usize,
    /// The projection `E -> A`.
    pub proj: Linear,
    /// Offset of the score vector `w` (`[1, A]`).
    pub score: usize,
}

/// Activations of one forward pass, and scratch for the backward pass.
#[derive(Clone, Debug, Default)]
pub struct AttentionCache<T> {
    /// The tokens `[n * K, E]` (the layer's input).
    x: Vec<T>,
    /// `tanh(W x + b)`, `[n * K, A]`.
    u: Vec<T>,
    /// Attention weights `[n, K]`.
    alpha: Vec<T>,
    /// The output `[n, K * E]`.
    y: Vec<T>,
    du: Vec<T>,
    dx: Vec<T>,
}

impl<T: Real> AttentionCache<T> {
    /// The output of the last forward pass.
    pub fn output(&self) -> &[T] {
        &self.y
    }
    /// The attention weights of the last forward pass, `[n, K]`.
    pub fn weights(&self) -> &[T] {
        &self.alpha
    }
}

impl AttentionFusion {
    /// Appends the layer's tensors (`<prefix>.proj.weight`, `<prefix>.proj.bias`,
    /// `<prefix>.score.weight`) to the layout.
    pub fn push(
        lb: &mut LayoutBuilder,
        prefix: &str,
        tokens: usize,
        width: usize,
        attn: usize,
    ) -> Self {
        let weight = lb.push(format!("{prefix}.proj.weight"), &[attn, width]);
        let bias = lb.push(format!("{prefix}.proj.bias"), &[attn]);
        let score = lb.push(format!("{prefix}.score.weight"), &[1, attn]);
        Self {
            tokens,
            width,
            proj: Linear {
                in_dim: width,
                out_dim: attn,
                weight,
                bias,
            },
            score,
        }
    }

    /// Output width `K * E` (the input's).
    pub fn dim(&self) -> usize {
        self.tokens * self.width
    }

    /// Orthogonal weights (gain 1: tanh and a linear score), zero bias.
    pub fn init(&self, p: &mut [f64], rng: &mut Pcg64Mcg) {
        let w = orthogonal(self.proj.out_dim, self.proj.in_dim, 1.0, rng);
        p[self.proj.weight..self.proj.weight + w.len()].copy_from_slice(&w);
        let s = orthogonal(1, self.proj.out_dim, 1.0, rng);
        p[self.score..self.score + s.len()].copy_from_slice(&s);
    }

    /// Floating-point operations of the matrix products, per row.
    pub fn flops(&self) -> u64 {
        (self.tokens * (2 * self.width * self.proj.out_dim + 2 * self.proj.out_dim)) as u64
    }

    /// Forward over `n` rows of `x` (`[n, K * E]`); the result is [`AttentionCache::output`].
    pub fn forward<T: Real>(&self, p: &[T], x: &[T], n: usize, c: &mut AttentionCache<T>) {
        self.forward_with(p, None, x, n, c);
    }

    /// [`forward`](Self::forward) in an inference step: the projection reads its weight
    /// transposed ([`Linear::forward_step`]; the same bits, faster for a few rows).
    pub fn forward_step<T: Real>(
        &self,
        sp: StepParams<'_, T>,
        x: &[T],
        n: usize,
        c: &mut AttentionCache<T>,
    ) {
        self.forward_with(sp.params, Some(sp), x, n, c);
    }

    fn forward_with<T: Real>(
        &self,
        p: &[T],
        step: Option<StepParams<'_, T>>,
        x: &[T],
        n: usize,
        c: &mut AttentionCache<T>,
    ) {
        let (k, e, a) = (self.tokens, self.width, self.proj.out_dim);
        let rows = n * k;
        fit(&mut c.x, rows * e);
        c.x.copy_from_slice(&x[..rows * e]);
        fit(&mut c.u, rows * a);
        match step {
            Some(sp) => self.proj.forward_step(sp, &c.x, rows, &mut c.u),
            None => self.proj.forward(p, &c.x, rows, &mut c.u),
        }
        Activation::Tanh.forward(&mut c.u);
        let w = &p[self.score..self.score + a];
        fit(&mut c.alpha, rows);
        for (s, u) in c.alpha.iter_mut().zip(c.u.chunks_exact(a)) {
            *s = u.iter().zip(w).fold(T::ZERO, |acc, (u, w)| acc + *u * *w);
        }
        // Softmax over each row's tokens (max-subtracted).
        for scores in c.alpha.chunks_exact_mut(k) {
            let m = scores
                .iter()
                .copied()
                .fold(scores[0], |m, s| if s > m { s } else { m });
            let mut sum = T::ZERO;
            for s in scores.iter_mut() {
                *s = (*s - m).exp();
                sum += *s;
            }
            for s in scores.iter_mut() {
                *s /= sum;
            }
        }
        fit(&mut c.y, rows * e);
        for ((y, xr), al) in
            c.y.chunks_exact_mut(e)
                .zip(c.x.chunks_exact(e))
                .zip(&c.alpha)
        {
            y.iter_mut().zip(xr).for_each(|(y, x)| *y = *al * *x);
        }
    }

    /// Backward of the last [`forward`](Self::forward) given `dy` (`[n, K * E]`);
    /// accumulates parameter gradients into `grads` and overwrites `dx` (`[n, K * E]`).
    pub fn backward<T: Real>(
        &self,
        p: &[T],
        n: usize,
        c: &mut AttentionCache<T>,
        dy: &[T],
        dx: &mut [T],
        grads: &mut [T],
    ) {
        let (k, e, a) = (self.tokens, self.width, self.proj.out_dim);
        let rows = n * k;
        // d alpha_k = dy_k . x_k, and the direct path dx_k = alpha_k dy_k.
        let mut dlogit = vec![T::ZERO; rows];
        for ((dl, dyr), xr) in dlogit
            .iter_mut()
            .zip(dy.chunks_exact(e))
            .zip(c.x.chunks_exact(e))
        {
            *dl = dyr.iter().zip(xr).fold(T::ZERO, |s, (d, x)| s + *d * *x);
        }
        for (dx_row, (dyr, al)) in dx[..rows * e]
            .chunks_exact_mut(e)
            .zip(dy.chunks_exact(e).zip(&c.alpha))
        {
            dx_row.iter_mut().zip(dyr).for_each(|(d, g)| *d = *al * *g);
        }
        // Softmax: d s_k = a_k (d a_k - sum_j a_j d a_j).
        for (dl, al) in dlogit.chunks_exact_mut(k).zip(c.alpha.chunks_exact(k)) {
            let dot = dl.iter().zip(al).fold(T::ZERO, |s, (d, a)| s + *d * *a);
            for (d, a) in dl.iter_mut().zip(al) {
                *d = *a * (*d - dot);
            }
        }
        // The score: dw += sum_k d s_k u_k, du_k = d s_k w.
        let w = &p[self.score..self.score + a];
        fit(&mut c.du, rows * a);
        for ((du, u), ds) in
            c.du.chunks_exact_mut(a)
                .zip(c.u.chunks_exact(a))
                .zip(&dlogit)
        {
            for ((g, uu), (d, ww)) in grads[self.score..self.score + a]
                .iter_mut()
                .zip(u)
                .zip(du.iter_mut().zip(w))
            {
                *g += *ds * *uu;
                *d = *ds * *ww;
            }
        }
        // Through tanh, then the projection; its input gradient adds to dx.
        Activation::Tanh.backward(&c.u, &mut c.du);
        fit(&mut c.dx, rows * e);
        self.proj
            .backward(p, &c.x, rows, &c.du, Some(&mut c.dx), grads);
        dx[..rows * e]
            .iter_mut()
            .zip(&c.dx)
            .for_each(|(d, g)| *d += *g);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gradcheck::{assert_grad_close, fd_grad, rand_vec};

    #[test]
    fn attention_gradients_match_finite_differences() {
        let (n, k, e, a) = (3, 2, 4, 5);
        let mut lb = LayoutBuilder::default();
        lb.push("pad", &[3]);
        let f = AttentionFusion::push(&mut lb, "fusion", k, e, a);
        let params = rand_vec(lb.len(), 7);
        let x = rand_vec(n * k * e, 8);
        let c = rand_vec(n * k * e, 9);
        let loss = |p: &[f64], x: &[f64]| {
            let mut cache = AttentionCache::default();
            f.forward(p, x, n, &mut cache);
            cache
                .output()
                .iter()
                .zip(&c)
                .map(|(y, c)| y * c)
                .sum::<f64>()
        };
        let mut cache = AttentionCache::default();
        f.forward(&params, &x, n, &mut cache);
        let w = cache.weights();
        for row in w.chunks(k) {
            assert!(
                (row.iter().sum::<f64>() - 1.0).abs() < 1e-12,
                "weights sum to 1"
            );
        }
        let mut grads = vec![0.0; params.len()];
        let mut dx = vec![0.0; n * k * e];
        f.backward(&params, n, &mut cache, &c, &mut dx, &mut grads);
        assert_grad_close(&grads, &fd_grad(&params, |p| loss(p, &x)), 1e-7);
        assert_grad_close(&dx, &fd_grad(&x, |x| loss(&params, x)), 1e-7);
        assert!(
            grads[..3].iter().all(|g| *g == 0.0),
            "nothing outside the layer"
        );
    }
}
