//! Issue 23: a sensor output is a new file and a registration. This one writes a single
//! number per ray, the free distance over the ray length (1 for void), and lives outside
//! `reppo-sim` (the block between the markers is the whole encoding); a config selects
//! it, and the contract, training, evaluation, traces and the ONNX export follow it.

// --- the toy sensor encoding -------------------------------------------------------------
use reppo_sim::sensor::{HitKind, RayHit};
use reppo_sim::RayEncoding;

/// Depth only: `distance / length`, 1 when the ray hit nothing.
struct DepthOnly;

impl RayEncoding for DepthOnly {
    fn name(&self) -> &'static str {
        "toy-depth"
    }
    fn summary(&self) -> &'static str {
        "free distance over the ray length, one number per ray (a test of the seam)"
    }
    fn features(&self) -> &'static [&'static str] {
        &["depth"]
    }
    fn bounds(&self) -> &'static [(f32, f32)] {
        &[(0.0, 1.0)]
    }
    fn encode(&self, hits: &[RayHit], length: f32, out: &mut [f32]) {
        for (h, o) in hits.iter().zip(out.iter_mut()) {
            *o = match h.kind {
                HitKind::Void => 1.0,
                _ => (h.distance / length).clamp(0.0, 1.0),
            };
        }
    }
}

static DEPTH: DepthOnly = DepthOnly;
// --- end of the toy sensor encoding --------------------------------------------------------

mod common;
use reppo_sim::{ObsMode, SimConfig, Trace, UavEnv};

#[test]
fn an_encoding_registered_outside_the_crate_shapes_the_contract_and_trains() {
    let depth = reppo_sim::register_ray_encoding(&DEPTH).unwrap();
    assert!(
        reppo_sim::register_ray_encoding(&DEPTH).is_err(),
        "a name registers once"
    );

    let mut sim =
        SimConfig::from_toml("scenario = \"b\"\n[sensor]\nencoding = \"toy-depth\"\n").unwrap();
    assert_eq!(sim.sensor.encoding, depth);
    assert_eq!(SimConfig::from_toml(&sim.to_toml()).unwrap(), sim);
    let err = SimConfig::from_toml("[sensor]\nencoding = \"sonar\"\n").unwrap_err();
    assert!(
        err.to_string().contains("paper") && err.to_string().contains("toy-depth"),
        "{err}"
    );

    // The contract: one number per ray, its bounds and its name.
    let spec = sim.spec(ObsMode::Relative);
    assert_eq!((spec.rays, spec.ray_features, spec.obs_dim()), (15, 1, 19));
    assert_eq!(spec.ray_feature_names(), ["depth"]);
    let (low, high) = spec.obs_bounds();
    assert_eq!((low.len(), high.len()), (19, 19));
    let mut env = UavEnv::new(&sim, 4);
    let mut obs = vec![0.0; spec.obs_dim()];
    for _ in 0..50 {
        env.observe(ObsMode::Relative, &mut obs);
        for (k, x) in obs.iter().enumerate() {
            assert!(low[k] <= *x && *x <= high[k], "observation {k} = {x}");
        }
        let v = env.hits().iter().map(|h| match h.kind {
            HitKind::Void => 1.0,
            _ => (h.distance / sim.sensor.length).clamp(0.0, 1.0),
        });
        assert!(v.zip(&obs[..15]).all(|(a, b)| a == *b));
        let info = env.step(&[0.3, 0.2]);
        if info.terminated || info.truncated {
            env = UavEnv::new(&sim, 5);
        }
    }

    // The paper's rule refuses it by name; a learned policy trains on it.
    assert!(reppo_pilots::pilot_by_name("reactive")
        .unwrap()
        .check_world(&sim)
        .unwrap_err()
        .contains("toy-depth"));
    sim.spawn.min_distance = 5.0;
    let dir = tempfile::tempdir().unwrap();
    let (config, ck, traces) = common::tiny_run(&sim, reppo_ppo::Method::RE_PPO, dir.path(), 1);
    assert!(config.contains("encoding = \"toy-depth\""), "{config}");
    assert_eq!(traces[0].steps[0].obs.len(), 19);
    let json = serde_json::to_string(&traces[0]).unwrap();
    let _: Trace = serde_json::from_str(&json).unwrap();
    assert!(!reppo_export::to_onnx(&ck).unwrap().is_empty());
}
