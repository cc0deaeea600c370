//! Element-wise activations, applied in place, with backward passes written in terms of the
//! activation's *output* (all three admit it), so the pre-activation need not be stored.

use crate::real::Real;

/// An element-wise activation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Activation {
    /// No activation.
    Identity,
    /// `max(x, 0)`.
    Relu,
    /// `tanh(x)`.
    Tanh,
}

impl Activation {
    /// Applies the activation in place.
    pub fn forward<T: Real>(self, x: &mut [T]) {
        match self {
            Activation::Identity => {}
            // A select (not a branch) so the loop vectorises; NaN maps to 0.
            Activation::Relu => x
                .iter_mut()
                .for_each(|v| *v = if *v > T::ZERO { *v } else { T::ZERO }),
            Activation::Tanh => x.iter_mut().for_each(|v| *v = v.tanh()),
        }
    }

    /// Turns `dy` (gradient w.r.t. the output `y`) into the gradient w.r.t. the input, in place.
    ///
    /// ReLU's derivative at 0 is taken as 0, as PyTorch does.
    pub fn backward<T: Real>(self, y: &[T], dy: &mut [T]) {
        match self {
            Activation::Identity => {}
            Activation::Relu => dy
                .iter_mut()
                .zip(y)
                .for_each(|(d, y)| *d = if *y > T::ZERO { *d } else { T::ZERO }),
            Activation::Tanh => dy
                .iter_mut()
                .zip(y)
                .for_each(|(d, y)| *d *= T::ONE - *y * *y),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gradcheck::{assert_grad_close, fd_grad, rand_vec};

    #[test]
    fn activation_gradients_match_finite_differences() {
        // Values away from ReLU's kink so the central difference is exact.
        let x: Vec<f64> = rand_vec(20, 4)
            .into_iter()
            .map(|v| if v.abs() < 0.05 { v + 0.2 } else { v })
            .collect();
        let c = rand_vec(20, 5);
        for act in [Activation::Identity, Activation::Relu, Activation::Tanh] {
            let loss = |x: &[f64]| {
                let mut y = x.to_vec();
                act.forward(&mut y);
                y.iter().zip(&c).map(|(a, b)| a * b).sum::<f64>()
            };
            let mut y = x.clone();
            act.forward(&mut y);
            let mut d = c.clone();
            act.backward(&y, &mut d);
            assert_grad_close(&d, &fd_grad(&x, loss), 1e-7);
        }
    }

    #[test]
    fn relu_and_tanh_values() {
        let mut v = vec![-1.0f32, 0.0, 2.0];
        Activation::Relu.forward(&mut v);
        assert_eq!(v, vec![0.0, 0.0, 2.0]);
        let mut t = vec![0.5f64];
        Activation::Tanh.forward(&mut t);
        assert!((t[0] - 0.5f64.tanh()).abs() < 1e-15);
    }
}
