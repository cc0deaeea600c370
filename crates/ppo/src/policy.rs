//! A trained network acting in the world: batched inference with per-env GRU state.

use crate::config::Method;
use reppo_nn::{ActorCritic, DiagGaussian, StepWorkspace};
use reppo_sim::SimRng;

/// Acts for `n` environments at once, carrying each one's hidden state.
pub struct PolicyRunner<'m> {
    model: &'m ActorCritic<f32>,
    /// The method (decides the observation mode).
    pub method: Method,
    n: usize,
    h: Vec<f32>,
    mean: Vec<f32>,
    value: Vec<f32>,
    ws: StepWorkspace<f32>,
}

impl<'m> PolicyRunner<'m> {
    /// A runner for `n` envs with zero hidden states.
    pub fn new(model: &'m ActorCritic<f32>, method: Method, n: usize) -> Self {
        let a = model.action_dim();
        Self {
            model,
            method,
            n,
            h: vec![0.0; n * model.hidden_size()],
            mean: vec![0.0; n * a],
            value: vec![0.0; n],
            ws: StepWorkspace::default(),
        }
    }

    /// Zeroes env `i`'s hidden state (an episode starts).
    pub fn reset(&mut self, i: usize) {
        let h = self.model.hidden_size();
        self.h[i * h..(i + 1) * h].iter_mut().for_each(|x| *x = 0.0);
    }

    /// The hidden states, `n x hidden`.
    pub fn hidden(&self) -> &[f32] {
        &self.h
    }

    /// Sets the hidden states (`n x hidden`).
    pub fn set_hidden(&mut self, h: &[f32]) {
        self.h.copy_from_slice(h);
    }

    /// One step for all `n` envs: writes actions (`n x 2`, the mean, or a sample when
    /// `rng` is given) and returns the value estimates.
    pub fn act(&mut self, obs: &[f32], actions: &mut [f32], rng: Option<&mut SimRng>) -> &[f32] {
        self.model.step(
            obs,
            &mut self.h,
            self.n,
            &mut self.mean,
            &mut self.value,
            &mut self.ws,
        );
        match rng {
            None => actions.copy_from_slice(&self.mean),
            Some(rng) => {
                let a = self.model.action_dim();
                let log_std = self.model.log_std();
                for i in 0..self.n {
                    DiagGaussian::sample(
                        &self.mean[i * a..(i + 1) * a],
                        log_std,
                        rng,
                        &mut actions[i * a..(i + 1) * a],
                    );
                }
            }
        }
        &self.value
    }
}
