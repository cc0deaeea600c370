//! A stack of Linear layers, each followed by an activation.

use crate::activation::Activation;
use crate::init::orthogonal;
use crate::linear::Linear;
use crate::params::{LayoutBuilder, StepParams};
use crate::real::Real;
use rand_pcg::Pcg64Mcg;

/// A multi-layer perceptron: `layers[i]` followed by `acts[i]`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Mlp {
    /// The Linear layers in order.
    pub layers: Vec<Linear>,
    /// The activation after each layer.
    pub acts: Vec<Activation>,
}

/// Per-layer activations from a forward pass, and scratch for the backward pass.
///
/// Buffers grow to the largest batch seen and are then reused: no allocation once warm.
#[derive(Clone, Debug, Default)]
pub struct MlpCache<T> {
    /// `outs[i]` is the output of layer `i` after its activation, `[n, out_i]`.
    pub outs: Vec<Vec<T>>,
    /// `grads[i]`: scratch for the gradient w.r.t. `outs[i]`.
    grads: Vec<Vec<T>>,
}

impl<T: Real> MlpCache<T> {
    /// The last layer's output.
    pub fn output(&self) -> &[T] {
        self.outs.last().map(|v| v.as_slice()).unwrap_or(&[])
    }
}

/// Resizes `v` to exactly `len` (keeping capacity), so slices over it have the right length.
pub fn fit<T: Real>(v: &mut Vec<T>, len: usize) {
    v.resize(len, T::ZERO);
}

impl Mlp {
    /// Appends an MLP named `prefix.{0,2,4,..}` (PyTorch `nn.Sequential` indices, the
    /// activations in between) to the layout: `widths[i]` outputs, `acts[i]` after each.
    pub fn push(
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

    /// CleanRL's initialisation: orthogonal weights with `gains[i]`, zero biases (the
    /// buffer's zeros are left in place).
    pub fn init(&self, params: &mut [f64], gains: &[f64], rng: &mut Pcg64Mcg) {
        for (l, &g) in self.layers.iter().zip(gains) {
            let w = orthogonal(l.out_dim, l.in_dim, g, rng);
            params[l.weight..l.weight + w.len()].copy_from_slice(&w);
        }
    }

    /// Floating-point operations of the matrix products of a forward pass, per row.
    pub fn flops(&self) -> u64 {
        self.layers
            .iter()
            .map(|l| 2 * (l.in_dim * l.out_dim) as u64)
            .sum()
    }

    /// Input width.
    pub fn in_dim(&self) -> usize {
        self.layers[0].in_dim
    }
    /// Output width.
    pub fn out_dim(&self) -> usize {
        self.layers.last().expect("empty Mlp").out_dim
    }

    /// Forward pass of `n` rows of `x` (`[n, in]`); outputs are left in `cache.outs`.
    pub fn forward<T: Real>(&self, params: &[T], x: &[T], n: usize, cache: &mut MlpCache<T>) {
        self.forward_layers(x, n, cache, |layer, input, out| {
            layer.forward(params, input, n, out)
        });
    }

    /// [`forward`](Self::forward) in an inference step, each layer's weight read
    /// transposed ([`Linear::forward_step`]; the same bits).
    pub fn forward_step<T: Real>(
        &self,
        p: StepParams<'_, T>,
        x: &[T],
        n: usize,
        cache: &mut MlpCache<T>,
    ) {
        self.forward_layers(x, n, cache, |layer, input, out| {
            layer.forward_step(p, input, n, out)
        });
    }

    /// The layers in order, each through `affine` (`input` to `out`, sized `n` rows),
    /// then its activation.
    fn forward_layers<T: Real>(
        &self,
        x: &[T],
        n: usize,
        cache: &mut MlpCache<T>,
        affine: impl Fn(&Linear, &[T], &mut [T]),
    ) {
        cache.outs.resize_with(self.layers.len(), Vec::new);
        cache.grads.resize_with(self.layers.len(), Vec::new);
        for (i, (layer, act)) in self.layers.iter().zip(&self.acts).enumerate() {
            let (done, rest) = cache.outs.split_at_mut(i);
            let input: &[T] = if i == 0 { x } else { &done[i - 1] };
            let out = &mut rest[0];
            fit(out, n * layer.out_dim);
            affine(layer, input, out);
            act.forward(out);
        }
    }

    /// Backward pass: `dy` is the gradient w.r.t. the final output (`[n, out]`), `x` the
    /// forward input. Parameter gradients are accumulated into `grads`; `dx`, when given, is
    /// overwritten with the gradient w.r.t. `x`.
    #[allow(clippy::too_many_arguments)]
    pub fn backward<T: Real>(
        &self,
        params: &[T],
        x: &[T],
        n: usize,
        cache: &mut MlpCache<T>,
        dy: &[T],
        dx: Option<&mut [T]>,
        grads: &mut [T],
    ) {
        let last = self.layers.len() - 1;
        fit(&mut cache.grads[last], n * self.out_dim());
        cache.grads[last].copy_from_slice(&dy[..n * self.out_dim()]);
        let mut dx = dx;
        for i in (0..=last).rev() {
            let layer = &self.layers[i];
            let (gdone, grest) = cache.grads.split_at_mut(i);
            let g = &mut grest[0];
            self.acts[i].backward(&cache.outs[i], g);
            let input: &[T] = if i == 0 { x } else { &cache.outs[i - 1] };
            if i > 0 {
                let prev = &mut gdone[i - 1];
                fit(prev, n * layer.in_dim);
                layer.backward(params, input, n, g, Some(prev), grads);
            } else {
                layer.backward(params, input, n, g, dx.as_deref_mut(), grads);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gradcheck::{assert_grad_close, fd_grad, rand_vec};

    #[test]
    fn mlp_gradients_match_finite_differences() {
        let n = 3;
        let l0 = Linear {
            in_dim: 4,
            out_dim: 6,
            weight: 0,
            bias: 24,
        };
        let l1 = Linear {
            in_dim: 6,
            out_dim: 2,
            weight: 30,
            bias: 42,
        };
        let mlp = Mlp {
            layers: vec![l0, l1],
            acts: vec![Activation::Tanh, Activation::Identity],
        };
        let params = rand_vec(44, 11);
        let x = rand_vec(n * 4, 12);
        let c = rand_vec(n * 2, 13);
        let loss = |p: &[f64], x: &[f64]| {
            let mut cache = MlpCache::default();
            mlp.forward(p, x, n, &mut cache);
            cache
                .output()
                .iter()
                .zip(&c)
                .map(|(a, b)| a * b)
                .sum::<f64>()
        };
        let mut cache = MlpCache::default();
        mlp.forward(&params, &x, n, &mut cache);
        let mut grads = vec![0.0; 44];
        let mut dx = vec![0.0; n * 4];
        mlp.backward(&params, &x, n, &mut cache, &c, Some(&mut dx), &mut grads);
        assert_grad_close(&grads, &fd_grad(&params, |p| loss(p, &x)), 1e-7);
        assert_grad_close(&dx, &fd_grad(&x, |x| loss(&params, x)), 1e-7);
    }
}
