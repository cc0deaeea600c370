//! A fully connected layer `y = x W^T + b` over a batch of rows.
//!
//! Every layer of the engine takes its arguments in one order: parameters, the input,
//! the row count, then what is written (`forward(params, x, n, y)`,
//! `backward(params, x, n, dy, dx, grads)`).

use crate::gemm::{gemm, MatRef};
use crate::params::StepParams;
use crate::real::Real;

/// Writes the transpose of `w` (`[o, i]`, row-major) into `wt` (`[i, o]`).
///
/// In square tiles, so that both the rows read and the rows written stay in cache (a
/// sequence of the recurrent recipe transposes its 384 x 128 weight once; done element
/// by element with one side strided it took 4% of training, `perf` 2026-12-23).
pub(crate) fn transpose<T: Copy>(w: &[T], o: usize, i: usize, wt: &mut [T]) {
    const TILE: usize = 16;
    assert!(
        w.len() == o * i && wt.len() == o * i,
        "transpose: not [o, i]"
    );
    for r0 in (0..o).step_by(TILE) {
        let r1 = (r0 + TILE).min(o);
        for q0 in (0..i).step_by(TILE) {
            let q1 = (q0 + TILE).min(i);
            for r in r0..r1 {
                let row = &w[r * i + q0..r * i + q1];
                for (q, &x) in (q0..q1).zip(row) {
                    wt[q * o + r] = x;
                }
            }
        }
    }
}

/// A Linear layer: a view into a flat parameter buffer, holding only shapes and offsets.
///
/// The weight is stored as PyTorch stores it, `[out, in]` row-major, at `weight`; the bias
/// `[out]` at `bias`. Inputs and outputs are row-major `[batch, features]`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Linear {
    /// Input features.
    pub in_dim: usize,
    /// Output features.
    pub out_dim: usize,
    /// Offset of the weight in the parameter buffer.
    pub weight: usize,
    /// Offset of the bias in the parameter buffer.
    pub bias: usize,
}

impl Linear {
    /// Number of scalars in the weight.
    pub fn weight_len(&self) -> usize {
        self.in_dim * self.out_dim
    }

    /// `y[n, out] = x[n, in] W^T + b`; `y` is overwritten.
    pub fn forward<T: Real>(&self, params: &[T], x: &[T], n: usize, y: &mut [T]) {
        let w = &params[self.weight..self.weight + self.weight_len()];
        self.affine(params, MatRef::rows_t(w, self.in_dim), x, n, y);
    }

    /// `y = x W^T + b` with `W^T` given as a view (`[in, out]`): the product, then the bias.
    fn affine<T: Real>(&self, params: &[T], wt: MatRef<'_, T>, x: &[T], n: usize, y: &mut [T]) {
        let b = &params[self.bias..self.bias + self.out_dim];
        gemm(
            n,
            self.in_dim,
            self.out_dim,
            T::ONE,
            MatRef::rows(x, self.in_dim),
            wt,
            T::ZERO,
            y,
        );
        for row in y[..n * self.out_dim].chunks_exact_mut(self.out_dim) {
            row.iter_mut().zip(b).for_each(|(y, b)| *y += *b);
        }
    }

    /// [`forward`](Self::forward) with the weight given transposed, `wt = W^T`
    /// (`[in, out]`, row-major; [`transpose_weight`](Self::transpose_weight)): the same
    /// bits, but a product of a few rows then reads contiguous rows instead of packing
    /// `W` on every call ([`crate::thin_gemm`]). The bias is read from `params`.
    pub fn forward_transposed<T: Real>(
        &self,
        params: &[T],
        wt: &[T],
        x: &[T],
        n: usize,
        y: &mut [T],
    ) {
        assert_eq!(
            wt.len(),
            self.weight_len(),
            "forward_transposed: wt is not [in, out]"
        );
        self.affine(params, MatRef::rows(wt, self.out_dim), x, n, y);
    }

    /// Writes `W^T` (`[in, out]`) into `wt`, resized to fit (in tiles: [`transpose`]).
    pub fn transpose_weight<T: Real>(&self, params: &[T], wt: &mut Vec<T>) {
        let (i, o) = (self.in_dim, self.out_dim);
        // Every element is overwritten below, so only a change of length needs a resize.
        wt.resize(o * i, T::ZERO);
        transpose(&params[self.weight..self.weight + o * i], o, i, wt);
    }

    /// [`forward`](Self::forward) in an inference step: the weight is read transposed
    /// from [`StepParams::transposed`] ([`forward_transposed`](Self::forward_transposed),
    /// the same bits), the bias from the parameters.
    pub fn forward_step<T: Real>(&self, p: StepParams<'_, T>, x: &[T], n: usize, y: &mut [T]) {
        self.affine(
            p.params,
            MatRef::rows(self.weight_t(p), self.out_dim),
            x,
            n,
            y,
        );
    }

    /// `W^T` (`[in, out]`, row-major) in an inference step's parameters.
    pub fn weight_t<'a, T>(&self, p: StepParams<'a, T>) -> &'a [T] {
        &p.transposed[self.weight..self.weight + self.weight_len()]
    }

    /// Backward pass given the forward input `x` and the output gradient `dy[n, out]`.
    ///
    /// Accumulates `dW += dy^T x` and `db += sum_rows dy` into `grads` (same layout as the
    /// parameters), and, when `dx` is given, overwrites it with `dy W` (`[n, in]`).
    pub fn backward<T: Real>(
        &self,
        params: &[T],
        x: &[T],
        n: usize,
        dy: &[T],
        dx: Option<&mut [T]>,
        grads: &mut [T],
    ) {
        self.backward_params(x, n, dy, grads);
        if let Some(dx) = dx {
            self.backward_input(params, n, dy, dx);
        }
    }

    /// The parameter half of [`backward`](Self::backward): `dW += dy^T x`, `db += sum_rows dy`.
    pub fn backward_params<T: Real>(&self, x: &[T], n: usize, dy: &[T], grads: &mut [T]) {
        let (i, o) = (self.in_dim, self.out_dim);
        gemm(
            o,
            n,
            i,
            T::ONE,
            MatRef::rows_t(dy, o),
            MatRef::rows(x, i),
            T::ONE,
            &mut grads[self.weight..self.weight + o * i],
        );
        // Rows are summed in order, so the result is deterministic.
        let db = &mut grads[self.bias..self.bias + o];
        for row in dy[..n * o].chunks_exact(o) {
            db.iter_mut().zip(row).for_each(|(g, d)| *g += *d);
        }
    }

    /// The input half of [`backward`](Self::backward): overwrites `dx` with `dy W`.
    pub fn backward_input<T: Real>(&self, params: &[T], n: usize, dy: &[T], dx: &mut [T]) {
        let (i, o) = (self.in_dim, self.out_dim);
        let w = &params[self.weight..self.weight + o * i];
        gemm(
            n,
            o,
            i,
            T::ONE,
            MatRef::rows(dy, o),
            MatRef::rows(w, i),
            T::ZERO,
            dx,
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gradcheck::{assert_grad_close, fd_grad, rand_vec};

    #[test]
    fn linear_gradients_match_finite_differences() {
        let (n, i, o) = (4, 5, 3);
        let lin = Linear {
            in_dim: i,
            out_dim: o,
            weight: 2,
            bias: 2 + i * o,
        };
        let params = rand_vec(2 + i * o + o + 1, 1);
        let x = rand_vec(n * i, 2);
        let c = rand_vec(n * o, 3);
        // Scalar loss L = sum(c * y); dL/dy = c.
        let loss = |p: &[f64], x: &[f64]| {
            let mut y = vec![0.0; n * o];
            lin.forward(p, x, n, &mut y);
            y.iter().zip(&c).map(|(a, b)| a * b).sum::<f64>()
        };
        let mut grads = vec![0.0; params.len()];
        let mut dx = vec![0.0; n * i];
        lin.backward(&params, &x, n, &c, Some(&mut dx), &mut grads);
        assert_grad_close(&grads, &fd_grad(&params, |p| loss(p, &x)), 1e-7);
        assert_grad_close(&dx, &fd_grad(&x, |x| loss(&params, x)), 1e-7);
        // Parameters outside the layer get no gradient.
        assert_eq!(grads[0], 0.0);
        assert_eq!(grads[params.len() - 1], 0.0);
    }

    /// The tiled transpose writes every element of `W^T`, for shapes that are not
    /// multiples of its tile, into a buffer that held something else before.
    #[test]
    fn transpose_weight_is_the_transpose_for_any_shape() {
        for &(i, o) in &[
            (1usize, 1usize),
            (5, 3),
            (16, 16),
            (17, 33),
            (128, 384),
            (60, 7),
        ] {
            let lin = Linear {
                in_dim: i,
                out_dim: o,
                weight: 3,
                bias: 3 + i * o,
            };
            let params = rand_vec(3 + i * o + o, 9);
            let mut wt = vec![f64::NAN; (i * o) / 2 + 1];
            lin.transpose_weight(&params, &mut wt);
            assert_eq!(wt.len(), i * o);
            for r in 0..o {
                for q in 0..i {
                    assert_eq!(
                        wt[q * o + r],
                        params[3 + r * i + q],
                        "{i} x {o} at {r}, {q}"
                    );
                }
            }
        }
    }
}
