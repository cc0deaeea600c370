//! A GRU cell with exactly PyTorch's `nn.GRU` convention, so weights map 1:1.
//!
//! Gate blocks are stacked in the order `r, z, n` along the first axis of
//! `weight_ih` (`[3H, in]`), `weight_hh` (`[3H, H]`), `bias_ih` and `bias_hh` (`[3H]`):
//!
//! ```text
//! r  = sigmoid(W_ir x + b_ir + W_hr h + b_hr)
//! z  = sigmoid(W_iz x + b_iz + W_hz h + b_hz)
//! n  = tanh(W_in x + b_in + r * (W_hn h + b_hn))
//! h' = (1 - z) * n + z * h
//! ```
//!
//! The input projection `gi = x W_ih^T + b_ih` does not depend on `h`, so a sequence computes
//! it for all `T * B` rows in one GEMM ([`GruCell::input_linear`]); only the recurrent
//! product `gh = h W_hh^T + b_hh` runs per step ([`GruCell::step`]).

use crate::linear::Linear;
use crate::real::Real;

/// A GRU cell: shapes and offsets into a flat parameter buffer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct GruCell {
    /// Input features.
    pub input: usize,
    /// Hidden size `H`.
    pub hidden: usize,
    /// Offset of `weight_ih` `[3H, input]`.
    pub w_ih: usize,
    /// Offset of `weight_hh` `[3H, H]`.
    pub w_hh: usize,
    /// Offset of `bias_ih` `[3H]`.
    pub b_ih: usize,
    /// Offset of `bias_hh` `[3H]`.
    pub b_hh: usize,
}

impl GruCell {
    /// The input projection as a Linear layer `input -> 3H`.
    pub fn input_linear(&self) -> Linear {
        Linear {
            in_dim: self.input,
            out_dim: 3 * self.hidden,
            weight: self.w_ih,
            bias: self.b_ih,
        }
    }

    /// The recurrent projection as a Linear layer `H -> 3H`.
    pub fn hidden_linear(&self) -> Linear {
        Linear {
            in_dim: self.hidden,
            out_dim: 3 * self.hidden,
            weight: self.w_hh,
            bias: self.b_hh,
        }
    }

    /// One step for `b` rows.
    ///
    /// `gi` (`[b, 3H]`) is the precomputed input projection; `h_prev` (`[b, H]`) the previous
    /// state. Writes `gh = h_prev W_hh^T + b_hh` and the gates `[r | z | n]` (both `[b, 3H]`,
    /// kept for the backward pass) and the new state `h_out` (`[b, H]`).
    /// `w_hh_t`, when given, is `weight_hh` transposed (`hidden_linear().transpose_weight`):
    /// the same bits, faster for a few rows (a sequence transposes it once for all its steps).
    #[allow(clippy::too_many_arguments)]
    pub fn step<T: Real>(
        &self,
        params: &[T],
        w_hh_t: Option<&[T]>,
        gi: &[T],
        h_prev: &[T],
        b: usize,
        gh: &mut [T],
        gates: &mut [T],
        h_out: &mut [T],
    ) {
        let hs = self.hidden;
        match w_hh_t {
            Some(wt) => self
                .hidden_linear()
                .forward_transposed(params, wt, h_prev, b, gh),
            None => self.hidden_linear().forward(params, h_prev, b, gh),
        }
        // Row by row, with the gate blocks split into equal-length slices so the loop has no
        // bounds checks and vectorises.
        let rows = gi
            .chunks_exact(3 * hs)
            .zip(gh.chunks_exact(3 * hs))
            .zip(gates.chunks_exact_mut(3 * hs));
        for (((gi, gh), g), (hp, ho)) in rows
            .zip(h_prev.chunks_exact(hs).zip(h_out.chunks_exact_mut(hs)))
            .take(b)
        {
            let (gi_r, gi) = gi.split_at(hs);
            let (gi_z, gi_n) = gi.split_at(hs);
            let (gh_r, gh) = gh.split_at(hs);
            let (gh_z, gh_n) = gh.split_at(hs);
            let (g_r, g) = g.split_at_mut(hs);
            let (g_z, g_n) = g.split_at_mut(hs);
            for j in 0..hs {
                let r = (gi_r[j] + gh_r[j]).sigmoid();
                let z = (gi_z[j] + gh_z[j]).sigmoid();
                let n = (gi_n[j] + r * gh_n[j]).tanh();
                g_r[j] = r;
                g_z[j] = z;
                g_n[j] = n;
                ho[j] = (T::ONE - z) * n + z * hp[j];
            }
        }
    }

    /// Backward of one [`step`](Self::step), except the recurrent weight gradient.
    ///
    /// `dh` is the gradient w.r.t. `h_out`. Overwrites `dgi` (`[b, 3H]`, gradient w.r.t. the
    /// input projection) and `dgh` (`[b, 3H]`, gradient w.r.t. the recurrent projection), and
    /// `dh_prev` (`[b, H]`) with the gradient w.r.t. `h_prev`.
    ///
    /// Neither weight gradient is accumulated here: they do not feed back into the recursion,
    /// so a sequence keeps every step's `dgi` / `dgh` and does each as ONE GEMM over all
    /// `T * B` rows afterwards (`input_linear().backward(..)` and
    /// `hidden_linear().backward_params(h_prev_all, dgh_all, ..)`), which is much faster than
    /// `T` thin products.
    #[allow(clippy::too_many_arguments)]
    pub fn step_backward<T: Real>(
        &self,
        params: &[T],
        gh: &[T],
        gates: &[T],
        h_prev: &[T],
        dh: &[T],
        b: usize,
        dgi: &mut [T],
        dgh: &mut [T],
        dh_prev: &mut [T],
    ) {
        let hs = self.hidden;
        // Row by row, each gate block its own equal-length slice (as in `step`), so the
        // inner loop has no bounds checks and vectorises; the arithmetic per element is
        // unchanged.
        let rows = gates
            .chunks_exact(3 * hs)
            .zip(gh.chunks_exact(3 * hs))
            .zip(
                dgi.chunks_exact_mut(3 * hs)
                    .zip(dgh.chunks_exact_mut(3 * hs)),
            )
            .zip(h_prev.chunks_exact(hs).zip(dh.chunks_exact(hs)))
            .take(b);
        for (((g, gh), (dgi, dgh)), (hp, dh)) in rows {
            let (g_r, g) = g.split_at(hs);
            let (g_z, g_n) = g.split_at(hs);
            let gh_n = &gh[2 * hs..];
            let (dgi_r, dgi) = dgi.split_at_mut(hs);
            let (dgi_z, dgi_n) = dgi.split_at_mut(hs);
            let (dgh_r, dgh) = dgh.split_at_mut(hs);
            let (dgh_z, dgh_n) = dgh.split_at_mut(hs);
            for j in 0..hs {
                let (r, z, n) = (g_r[j], g_z[j], g_n[j]);
                let d = dh[j];
                let hp = hp[j];
                // h' = (1 - z) n + z h
                let dn = d * (T::ONE - z);
                let dz = d * (hp - n);
                // n = tanh(a_n), a_n = gi_n + r * gh_n
                let da_n = dn * (T::ONE - n * n);
                let dr = da_n * gh_n[j];
                let da_r = dr * r * (T::ONE - r);
                let da_z = dz * z * (T::ONE - z);
                dgi_r[j] = da_r;
                dgi_z[j] = da_z;
                dgi_n[j] = da_n;
                dgh_r[j] = da_r;
                dgh_z[j] = da_z;
                dgh_n[j] = da_n * r;
            }
        }
        // dh_prev = dgh W_hh, then the direct path through `z * h`.
        self.hidden_linear()
            .backward_input(params, b, &dgh[..b * 3 * hs], dh_prev);
        let rows = dh_prev
            .chunks_exact_mut(hs)
            .zip(dh.chunks_exact(hs).zip(gates.chunks_exact(3 * hs)))
            .take(b);
        for (dp, (d, g)) in rows {
            let z = &g[hs..2 * hs];
            for j in 0..hs {
                dp[j] += d[j] * z[j];
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gradcheck::{assert_grad_close, fd_grad, rand_vec};

    fn cell(input: usize, hidden: usize) -> GruCell {
        let w_ih = 0;
        let w_hh = w_ih + 3 * hidden * input;
        let b_ih = w_hh + 3 * hidden * hidden;
        let b_hh = b_ih + 3 * hidden;
        GruCell {
            input,
            hidden,
            w_ih,
            w_hh,
            b_ih,
            b_hh,
        }
    }

    /// Runs `steps` steps from `h0` and returns the final state.
    fn unroll(c: &GruCell, p: &[f64], xs: &[f64], h0: &[f64], b: usize, steps: usize) -> Vec<f64> {
        let hs = c.hidden;
        let mut h = h0.to_vec();
        for t in 0..steps {
            let x = &xs[t * b * c.input..(t + 1) * b * c.input];
            let mut gi = vec![0.0; b * 3 * hs];
            c.input_linear().forward(p, x, b, &mut gi);
            let (mut gh, mut g, mut out) = (
                vec![0.0; b * 3 * hs],
                vec![0.0; b * 3 * hs],
                vec![0.0; b * hs],
            );
            c.step(p, None, &gi, &h, b, &mut gh, &mut g, &mut out);
            h = out;
        }
        h
    }

    /// The transposed recurrent weight gives the step's outputs to the bit, at the row
    /// counts a training shard uses and above them.
    #[test]
    fn a_step_with_the_transposed_weight_is_bit_identical() {
        use rand::{Rng, SeedableRng};
        let c = GruCell {
            input: 0,
            hidden: 128,
            w_ih: 0,
            w_hh: 0,
            b_ih: 0,
            b_hh: 3 * 128 * 128,
        };
        let mut rng = rand_pcg::Pcg64::seed_from_u64(3);
        let p: Vec<f32> = (0..3 * 128 * 128 + 3 * 128)
            .map(|_| rng.random_range(-0.2..0.2))
            .collect();
        let mut wt = Vec::new();
        c.hidden_linear().transpose_weight(&p, &mut wt);
        for b in [1usize, 4, 8, 9, 32] {
            let gi: Vec<f32> = (0..b * 384).map(|_| rng.random_range(-1.0..1.0)).collect();
            let h: Vec<f32> = (0..b * 128).map(|_| rng.random_range(-1.0..1.0)).collect();
            let run = |wt: Option<&[f32]>| {
                let (mut gh, mut g, mut out) =
                    (vec![0.0; b * 384], vec![0.0; b * 384], vec![0.0; b * 128]);
                c.step(&p, wt, &gi, &h, b, &mut gh, &mut g, &mut out);
                (gh, g, out)
            };
            let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            let (x, y) = (run(None), run(Some(&wt)));
            assert_eq!(bits(&x.0), bits(&y.0), "gh, {b} rows");
            assert_eq!(bits(&x.2), bits(&y.2), "h, {b} rows");
        }
    }

    #[test]
    fn gru_matches_hand_computed_formula() {
        // in = 1, H = 1: weight_ih = [w_ir, w_iz, w_in], weight_hh = [w_hr, w_hz, w_hn].
        let c = cell(1, 1);
        let p = [
            0.5, -0.3, 0.8, 0.2, 0.7, -0.6, 0.1, 0.05, -0.2, 0.3, -0.1, 0.4,
        ];
        let (x, h) = (1.5f64, -0.4f64);
        let sig = |v: f64| 1.0 / (1.0 + (-v).exp());
        let r = sig(0.5 * x + 0.1 + 0.2 * h + 0.3);
        let z = sig(-0.3 * x + 0.05 + 0.7 * h - 0.1);
        let n = (0.8 * x - 0.2 + r * (-0.6 * h + 0.4)).tanh();
        let want = (1.0 - z) * n + z * h;
        let got = unroll(&c, &p, &[x], &[h], 1, 1);
        assert!((got[0] - want).abs() < 1e-15, "{} vs {want}", got[0]);
    }

    #[test]
    fn gru_gradients_match_finite_differences_through_three_steps() {
        let (input, hs, b, steps) = (3, 4, 2, 3);
        let c = cell(input, hs);
        let np = c.b_hh + 3 * hs;
        let p = rand_vec(np, 21);
        let xs = rand_vec(steps * b * input, 22);
        let h0 = rand_vec(b * hs, 23);
        let w = rand_vec(b * hs, 24);
        let loss = |p: &[f64], xs: &[f64], h0: &[f64]| {
            unroll(&c, p, xs, h0, b, steps)
                .iter()
                .zip(&w)
                .map(|(a, b)| a * b)
                .sum::<f64>()
        };
        // Forward keeping every step's cache.
        let n3 = b * 3 * hs;
        let mut hsv = vec![h0.clone()];
        let (mut gis, mut ghs, mut gts) = (vec![], vec![], vec![]);
        for t in 0..steps {
            let mut gi = vec![0.0; n3];
            c.input_linear()
                .forward(&p, &xs[t * b * input..(t + 1) * b * input], b, &mut gi);
            let (mut gh, mut g, mut out) = (vec![0.0; n3], vec![0.0; n3], vec![0.0; b * hs]);
            c.step(&p, None, &gi, &hsv[t], b, &mut gh, &mut g, &mut out);
            gis.push(gi);
            ghs.push(gh);
            gts.push(g);
            hsv.push(out);
        }
        let mut grads = vec![0.0; np];
        let mut dh = w.clone();
        let mut dxs = vec![0.0; xs.len()];
        for t in (0..steps).rev() {
            let (mut dgi, mut dgh, mut dhp) = (vec![0.0; n3], vec![0.0; n3], vec![0.0; b * hs]);
            c.step_backward(
                &p, &ghs[t], &gts[t], &hsv[t], &dh, b, &mut dgi, &mut dgh, &mut dhp,
            );
            c.hidden_linear()
                .backward_params(&hsv[t], b, &dgh, &mut grads);
            let x = &xs[t * b * input..(t + 1) * b * input];
            c.input_linear().backward(
                &p,
                x,
                b,
                &dgi,
                Some(&mut dxs[t * b * input..(t + 1) * b * input]),
                &mut grads,
            );
            dh = dhp;
        }
        assert_grad_close(&grads, &fd_grad(&p, |p| loss(p, &xs, &h0)), 1e-7);
        assert_grad_close(&dxs, &fd_grad(&xs, |x| loss(&p, x, &h0)), 1e-7);
        assert_grad_close(&dh, &fd_grad(&h0, |h| loss(&p, &xs, h)), 1e-7);
    }
}
