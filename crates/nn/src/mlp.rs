//! A stack of Linear layers, each followed by an activation.

use crate::activation::Activation;
use crate::linear::Linear;
use crate::real::Real;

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
pub(crate) fn fit<T: Real>(v: &mut Vec<T>, len: usize) {
    v.resize(len, T::ZERO);
}

impl Mlp {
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
        cache.outs.resize_with(self.layers.len(), Vec::new);
        cache.grads.resize_with(self.layers.len(), Vec::new);
        for (i, (layer, act)) in self.layers.iter().zip(&self.acts).enumerate() {
            let (done, rest) = cache.outs.split_at_mut(i);
            let input: &[T] = if i == 0 { x } else { &done[i - 1] };
            let out = &mut rest[0];
            fit(out, n * layer.out_dim);
            layer.forward(params, input, out, n);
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
                layer.backward(params, input, g, Some(prev), grads, n);
            } else {
                layer.backward(params, input, g, dx.as_deref_mut(), grads, n);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testutil::{assert_grad_close, fd_grad, rand_vec};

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
