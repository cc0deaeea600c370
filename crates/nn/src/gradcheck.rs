//! The finite-difference harness: central differences in `f64` against the analytic
//! backward passes. Public so that a body defined outside this crate is checked exactly
//! like the built-in ones ([`check_body`]); every registered body is checked by
//! [`check_registered_bodies`] in this crate's tests.

use crate::body::{BodyConfig, BodyEntry};
use crate::config::NetConfig;
use crate::model::{ActorCritic, SeqCache};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;

/// `n` uniform draws in [-1, 1).
pub fn rand_vec(n: usize, seed: u64) -> Vec<f64> {
    let mut rng = Pcg64Mcg::seed_from_u64(seed);
    (0..n).map(|_| rng.random::<f64>() * 2.0 - 1.0).collect()
}

/// Central finite-difference gradient of `f` at `x`.
pub fn fd_grad(x: &[f64], f: impl Fn(&[f64]) -> f64) -> Vec<f64> {
    let eps = 1e-5;
    let mut x = x.to_vec();
    (0..x.len())
        .map(|i| {
            let orig = x[i];
            x[i] = orig + eps;
            let up = f(&x);
            x[i] = orig - eps;
            let down = f(&x);
            x[i] = orig;
            (up - down) / (2.0 * eps)
        })
        .collect()
}

/// Asserts `|a - b| <= tol * max(1, |a|, |b|)` element-wise (relative for large values).
pub fn assert_grad_close(analytic: &[f64], numeric: &[f64], tol: f64) {
    assert_eq!(analytic.len(), numeric.len());
    let mut nonzero = 0;
    for (i, (a, n)) in analytic.iter().zip(numeric).enumerate() {
        let scale = 1f64.max(a.abs()).max(n.abs());
        assert!(
            (a - n).abs() <= tol * scale,
            "element {i}: analytic {a} vs numeric {n}"
        );
        nonzero += usize::from(a.abs() > 1e-9);
    }
    // A check where everything is zero proves nothing.
    assert!(nonzero > 0 || analytic.is_empty(), "all gradients are zero");
}

/// A small network around `body`: 5 ray and 3 state inputs, 2 actions, tiny heads.
pub fn small_config(body: BodyConfig) -> NetConfig {
    NetConfig {
        ray_dim: 5,
        state_dim: 3,
        map_dim: 0,
        action_dim: 2,
        body,
        actor: vec![4, 3],
        critic: vec![5],
        init_log_std: -0.3,
        separate_critic: false,
    }
}

/// Checks the whole network's `backward_seq` against central differences in every
/// parameter, for the loss `sum(c1 * mean) + sum(c2 * value) + c3 . log_std` over a
/// `T = 5, B = 3` unroll with episode starts in the middle; also that every tensor gets
/// a gradient and that a second backward accumulates.
///
/// # Panics
/// On any mismatch (this is a test harness).
pub fn check_model_gradients(cfg: &NetConfig) {
    let mut net = ActorCritic::<f64>::new(cfg, 3).expect("the config builds");
    // Non-zero biases and a non-tiny actor output, so every parameter matters.
    let noise = rand_vec(net.num_params(), 40);
    net.params_mut()
        .iter_mut()
        .zip(&noise)
        .for_each(|(p, r)| *p += 0.3 * r);
    let (t, b, hs, a) = (5, 3, net.hidden_size(), cfg.action_dim);
    let obs = rand_vec(t * b * cfg.obs_dim(), 41);
    let h0 = rand_vec(b * hs, 42);
    let mut starts = vec![0.0; t * b];
    starts[2 * b + 1] = 1.0; // env 1 restarts at step 2
    starts[3 * b] = 1.0; // env 0 restarts at step 3
    let c1 = rand_vec(t * b * a, 43);
    let c2 = rand_vec(t * b, 44);
    let c3 = rand_vec(a, 45);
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
    for ti in net.tensors() {
        assert!(
            grads[ti.range()].iter().any(|g| g.abs() > 1e-8),
            "{} has no gradient",
            ti.name
        );
    }
    net.forward_seq(&obs, &h0, &starts, t, b, &mut cache);
    net.backward_seq(&mut cache, &c1, &c2, &c3, &mut grads);
    let doubled: Vec<f64> = numeric.iter().map(|g| 2.0 * g).collect();
    assert_grad_close(&grads, &doubled, 2e-6);
}

/// [`check_model_gradients`] for a registered body with its example options, shared by
/// actor and critic and again with the critic's own copy (`separate_critic`).
pub fn check_body(entry: &BodyEntry) {
    let mut cfg = small_config(BodyConfig {
        kind: entry.kind.into(),
        options: (entry.example)(),
    });
    check_model_gradients(&cfg);
    cfg.separate_critic = true;
    check_model_gradients(&cfg);
}

/// [`check_body`] for every registered body; returns the kinds checked.
pub fn check_registered_bodies() -> Vec<&'static str> {
    let entries = crate::body::body_entries();
    for e in &entries {
        check_body(e);
    }
    entries.iter().map(|e| e.kind).collect()
}
