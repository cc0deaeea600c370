//! Adam with `torch.optim.Adam` semantics, and `clip_grad_norm_`.

use crate::real::Real;
use serde::{Deserialize, Serialize};

/// Adam over one flat parameter buffer, matching `torch.optim.Adam` (no weight decay,
/// no amsgrad) step for step:
///
/// ```text
/// m = m + (1 - beta1) * (g - m)          (torch's lerp)
/// v = beta2 * v + (1 - beta2) * g * g
/// denom = sqrt(v) / sqrt(1 - beta2^t) + eps
/// p = p - lr / (1 - beta1^t) * m / denom
/// ```
///
/// The state (`m`, `v`, `step`) is public so it can be checkpointed and restored.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Adam<T> {
    /// Learning rate.
    pub lr: f64,
    /// First-moment decay (0.9).
    pub beta1: f64,
    /// Second-moment decay (0.999).
    pub beta2: f64,
    /// Denominator epsilon (1e-8).
    pub eps: f64,
    /// First moment, same layout as the parameters.
    pub m: Vec<T>,
    /// Second moment, same layout as the parameters.
    pub v: Vec<T>,
    /// Number of steps taken.
    pub step: u64,
}

impl<T: Real> Adam<T> {
    /// A fresh optimiser for `n` parameters with torch's default betas and epsilon.
    pub fn new(n: usize, lr: f64) -> Self {
        Self {
            lr,
            beta1: 0.9,
            beta2: 0.999,
            eps: 1e-8,
            m: vec![T::ZERO; n],
            v: vec![T::ZERO; n],
            step: 0,
        }
    }

    /// One update of `params` with `grads`.
    ///
    /// # Panics
    /// If the lengths differ from the optimiser's.
    pub fn step(&mut self, params: &mut [T], grads: &[T]) {
        assert_eq!(params.len(), self.m.len(), "Adam: params length");
        assert_eq!(grads.len(), self.m.len(), "Adam: grads length");
        let step = self.begin_step();
        step.apply(params, grads, T::ONE, &mut self.m, &mut self.v);
    }

    /// Starts the next step (advances the step count) and returns its constants, so the
    /// step can be applied to the parameters in pieces, on several threads
    /// ([`AdamStep::apply`] on each range of the parameters, their gradients and moments).
    pub fn begin_step(&mut self) -> AdamStep<T> {
        self.step += 1;
        // Bias corrections in f64, as torch computes them with Python floats.
        let t = self.step as i32;
        let bc1 = 1.0 - self.beta1.powi(t);
        let bc2_sqrt = (1.0 - self.beta2.powi(t)).sqrt();
        AdamStep {
            w1: T::from_f64(1.0 - self.beta1),
            b2: T::from_f64(self.beta2),
            w2: T::from_f64(1.0 - self.beta2),
            step_size: T::from_f64(self.lr / bc1),
            bc2_sqrt: T::from_f64(bc2_sqrt),
            eps: T::from_f64(self.eps),
        }
    }
}

/// The constants of one Adam step ([`Adam::begin_step`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AdamStep<T> {
    w1: T,
    b2: T,
    w2: T,
    step_size: T,
    bc2_sqrt: T,
    eps: T,
}

impl<T: Real> AdamStep<T> {
    /// Applies the step to one range of the parameters, given the same range of the
    /// gradients (each multiplied by `grad_scale` first, e.g. [`clip_factor`]; a scale of 1
    /// changes no bit) and of the moments. Every element gets the arithmetic of
    /// [`Adam::step`], so the parameters come out bit for bit the same however they are
    /// split.
    ///
    /// # Panics
    /// If the four slices differ in length.
    pub fn apply(&self, params: &mut [T], grads: &[T], grad_scale: T, m: &mut [T], v: &mut [T]) {
        let n = params.len();
        assert!(
            grads.len() == n && m.len() == n && v.len() == n,
            "AdamStep::apply: slices of {n}, {}, {} and {} elements",
            grads.len(),
            m.len(),
            v.len()
        );
        let Self {
            w1,
            b2,
            w2,
            step_size,
            bc2_sqrt,
            eps,
        } = *self;
        // Zipped slices: no bounds checks, so the loop vectorises (the same operations on
        // every element, so the same bits).
        let moments = m.iter_mut().zip(v.iter_mut());
        for ((p, &g), (m, v)) in params.iter_mut().zip(grads).zip(moments) {
            let g = g * grad_scale;
            let m1 = *m + w1 * (g - *m);
            let v1 = b2 * *v + w2 * g * g;
            *m = m1;
            *v = v1;
            let denom = v1.sqrt() / bc2_sqrt + eps;
            *p -= step_size * (m1 / denom);
        }
    }
}

/// The global L2 norm of `grads`, summed in index order in `f64` (bit-for-bit
/// reproducible), as [`clip_grad_norm`] computes it.
pub fn grad_norm<T: Real>(grads: &[T]) -> f64 {
    grads
        .iter()
        .fold(0.0f64, |s, g| s + g.to_f64() * g.to_f64())
        .sqrt()
}

/// The factor [`clip_grad_norm`] scales gradients of global norm `norm` by:
/// `max_norm / (norm + 1e-6)` where that is below 1, else 1.
pub fn clip_factor(norm: f64, max_norm: f64) -> f64 {
    let coef = max_norm / (norm + 1e-6);
    coef.min(1.0)
}

/// Scales `grads` in place so their global L2 norm is at most `max_norm`, like
/// `torch.nn.utils.clip_grad_norm_` (coefficient `max_norm / (norm + 1e-6)`, applied only when
/// below 1). Returns the norm before clipping.
///
/// The sum of squares runs sequentially in index order, accumulated in `f64`, so the result
/// is bit-for-bit reproducible.
pub fn clip_grad_norm<T: Real>(grads: &mut [T], max_norm: f64) -> f64 {
    let total = grad_norm(grads);
    let coef = clip_factor(total, max_norm);
    if coef < 1.0 {
        let c = T::from_f64(coef);
        grads.iter_mut().for_each(|g| *g *= c);
    }
    total
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn adam_matches_hand_computed_steps() {
        let mut opt = Adam::<f64>::new(2, 0.1);
        let mut p = vec![1.0, -2.0];
        // Step 1: m = 0.1 g, v = 0.001 g^2, m_hat = g, v_hat = g^2: p -= lr * g / (|g| + eps).
        opt.step(&mut p, &[0.5, -4.0]);
        assert!((p[0] - (1.0 - 0.1 * 0.5 / (0.5 + 1e-8))).abs() < 1e-12);
        assert!((p[1] - (-2.0 + 0.1 * 4.0 / (4.0 + 1e-8))).abs() < 1e-12);
        // Step 2 with g = 1 on the first entry, by the formula.
        let p0 = p[0];
        opt.step(&mut p, &[1.0, 0.0]);
        let m = 0.9 * 0.05 + 0.1 * 1.0;
        let v = 0.999 * 0.00025 + 0.001 * 1.0;
        let want =
            p0 - 0.1 / (1.0 - 0.81) * m / (v.sqrt() / (1.0 - 0.999f64 * 0.999).sqrt() + 1e-8);
        assert!((p[0] - want).abs() < 1e-12, "{} vs {want}", p[0]);
        assert_eq!(opt.step, 2);
    }

    #[test]
    fn clip_grad_norm_scales_only_above_max() {
        let mut g = vec![3.0f32, 4.0];
        assert!((clip_grad_norm(&mut g, 10.0) - 5.0).abs() < 1e-12);
        assert_eq!(g, vec![3.0, 4.0]);
        let n = clip_grad_norm(&mut g, 1.0);
        assert!((n - 5.0).abs() < 1e-12);
        let after = (g[0] * g[0] + g[1] * g[1]).sqrt();
        assert!((after - 1.0).abs() < 1e-5);
    }

    /// The learner applies a minibatch's step in ranges on several threads, with the
    /// clipping folded in: the bits must be those of `clip_grad_norm` then `step`.
    #[test]
    fn a_step_applied_in_ranges_with_the_clip_folded_in_has_the_bits_of_clip_then_step() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_pcg::Pcg64::seed_from_u64(7);
        let n = 1_000;
        let mut whole = Adam::<f32>::new(n, 3e-4);
        let mut split = whole.clone();
        let mut p_whole: Vec<f32> = (0..n).map(|_| rng.random_range(-1.0..1.0)).collect();
        let mut p_split = p_whole.clone();
        for (round, max_norm) in [(0, 100.0), (1, 0.5), (2, 1e-3), (3, 100.0)] {
            let g: Vec<f32> = (0..n).map(|_| rng.random_range(-2.0..2.0)).collect();
            let mut clipped = g.clone();
            let norm = clip_grad_norm(&mut clipped, max_norm);
            whole.step(&mut p_whole, &clipped);
            assert_eq!(grad_norm(&g).to_bits(), norm.to_bits());
            let scale = clip_factor(norm, max_norm) as f32;
            assert_eq!(scale < 1.0, round == 1 || round == 2);
            let step = split.begin_step();
            let size = 1 + 97 * round; // ranges of several sizes, the last one shorter
            let ranges = p_split
                .chunks_mut(size)
                .zip(g.chunks(size))
                .zip(split.m.chunks_mut(size).zip(split.v.chunks_mut(size)));
            for ((w, g), (m, v)) in ranges {
                step.apply(w, g, scale, m, v);
            }
            let bits = |x: &[f32]| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&p_whole), bits(&p_split), "round {round}");
            assert_eq!(bits(&whole.m), bits(&split.m));
            assert_eq!(bits(&whole.v), bits(&split.v));
            assert_eq!(whole.step, split.step);
        }
    }
}
