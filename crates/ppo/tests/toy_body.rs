//! Issue 8: a body is a new file and a registration. This one, a single tanh layer over
//! the whole observation, lives outside `reppo-nn` (the block between the markers is the
//! whole body: under 60 lines); the finite-difference harness checks it and the learner
//! trains it from a config's `[net]` table.

// --- the toy body ---------------------------------------------------------------------
use reppo_nn::body::{AnyBody, Body, BodyCache, BodyEntry, BodyInput, BodyOptions, BodyPlan};
use reppo_nn::{mlp::fit, Activation, LayoutBuilder, Mlp, MlpCache, NetError, Real};

#[derive(Debug)]
struct OneLayer(Mlp);

/// The observations of the last pass (for the weight gradient) and the layer's cache.
type Cache<T> = (Vec<T>, MlpCache<T>);

impl BodyPlan for OneLayer {
    fn out_dim(&self) -> usize {
        self.0.out_dim()
    }
    fn init(&self, p: &mut [f64], rng: &mut rand_pcg::Pcg64Mcg) {
        self.0.init(p, &[1.0], rng)
    }
    fn forward_flops(&self) -> u64 {
        self.0.flops()
    }
}

impl<T: Real> Body<T> for OneLayer {
    #[rustfmt::skip]
    fn forward_seq(&self, p: &[T], obs: &[T], _: &[T], _: &[T], t: usize, b: usize, c: &mut BodyCache) {
        let ((x, mlp), rows) = (c.get::<Cache<T>>(), t * b * self.0.in_dim());
        fit(x, rows);
        x.copy_from_slice(&obs[..rows]);
        self.0.forward(p, x, t * b, mlp);
    }
    fn features<'c>(&self, c: &'c BodyCache) -> &'c [T] {
        c.peek::<Cache<T>>().map_or(&[], |c| c.1.output())
    }
    fn backward_seq(&self, p: &[T], c: &mut BodyCache, d_feat: &[T], grads: &mut [T]) {
        let (x, mlp) = c.get::<Cache<T>>();
        let n = x.len() / self.0.in_dim();
        self.0.backward(p, x, n, mlp, d_feat, None, grads);
    }
}

fn build(
    o: &BodyOptions,
    input: BodyInput,
    lb: &mut LayoutBuilder,
) -> Result<Box<dyn AnyBody>, NetError> {
    let width = [o.get("width").and_then(|w| w.as_u64()).unwrap_or(32) as usize];
    let layer = Mlp::push(lb, "toy", input.obs_dim(), &width, &[Activation::Tanh]);
    Ok(Box::new(OneLayer(layer)))
}

static TOY: BodyEntry = BodyEntry {
    kind: "toy-one-layer",
    summary: "one tanh layer over the observation (a test of the body registry)",
    build,
    example: || [("width".to_string(), 4.into())].into_iter().collect(),
};
// --- end of the toy body ----------------------------------------------------------------

use reppo_ppo::{Learner, Method, NetSpec, TrainConfig};
use reppo_sim::{ObsMode, ScenarioKind, SimConfig};

#[test]
fn a_body_registered_outside_the_crate_is_checked_and_trained() {
    reppo_nn::register_body(&TOY).unwrap();
    assert!(
        reppo_nn::register_body(&TOY).is_err(),
        "a kind registers once"
    );
    // The finite-difference harness covers it by listing it.
    assert!(reppo_nn::gradcheck::check_registered_bodies().contains(&"toy-one-layer"));
    let mut sim = SimConfig::for_scenario(ScenarioKind::A);
    sim.arena.size = 16.0;
    let mut cfg = TrainConfig {
        method: Method::PPO,
        net: Some(NetSpec {
            obs_mode: ObsMode::Relative,
            body: reppo_nn::BodyConfig {
                kind: "toy-one-layer".into(),
                options: (TOY.example)(),
            },
            actor: vec![8],
            critic: vec![8],
            separate_critic: false,
        }),
        total_steps: 4 * 4 * 32,
        threads: 1,
        sim,
        ..TrainConfig::default()
    };
    (
        cfg.ppo.num_envs,
        cfg.ppo.num_steps,
        cfg.ppo.seqs_per_minibatch,
    ) = (4, 32, 4);
    let mut learner = Learner::new(cfg.clone()).unwrap();
    assert!(learner.model().tensor("toy.0.weight").is_some());
    let before = learner.model().params().to_vec();
    while !learner.finished() {
        let u = learner.update().unwrap();
        assert!(u.metrics.policy_loss.is_finite() && u.metrics.grad_norm > 0.0);
    }
    assert_ne!(
        learner.model().params(),
        &before[..],
        "training moved the weights"
    );
    // The config round-trips through TOML with the body's options.
    let back = TrainConfig::from_toml(&cfg.to_toml()).unwrap();
    assert_eq!(back.net_config(), cfg.net_config());
}
