//! Issue 23: a world is a new file and a registration. This one, a ring of round
//! pillars around the arena's centre, lives outside `reppo-sim` (the block between the
//! markers is the whole world); configs name it, and it trains, evaluates, flies,
//! traces, renders and exports as the built-in worlds do.

// --- the toy world --------------------------------------------------------------------
use reppo_sim::geometry::{Shape, Vec2};
use reppo_sim::{ConfigError, Layout, LayoutError, SimConfig, SimRng, World, WorldParam};

/// Six round pillars of radius 1 on a circle of radius `world.ring_fraction` times the
/// arena's side, the ring turned by a random angle each episode.
struct Ring;

static RING_PARAMS: [WorldParam; 1] = [WorldParam {
    name: "ring_fraction",
    default: 0.25,
    low: 0.1,
    high: 0.4,
    doc: "the ring's radius over the arena's side",
}];

impl World for Ring {
    fn name(&self) -> &'static str {
        "toy-ring"
    }
    fn label(&self) -> &'static str {
        "Ring"
    }
    fn title(&self) -> &'static str {
        "the ring"
    }
    fn summary(&self) -> &'static str {
        "six round pillars on a ring (a test of the world registry)"
    }
    fn side(&self, cfg: &SimConfig) -> f32 {
        cfg.arena.size
    }
    fn params(&self) -> &'static [WorldParam] {
        &RING_PARAMS
    }
    fn check(&self, cfg: &SimConfig) -> Result<(), ConfigError> {
        if cfg.arena.size < 12.0 {
            return Err(ConfigError::new(
                "arena.size",
                cfg.arena.size,
                "the ring needs at least 12 m",
            ));
        }
        Ok(())
    }
    fn draw(
        &self,
        cfg: &SimConfig,
        layout: &mut Layout,
        rng: &mut SimRng,
    ) -> Result<(), LayoutError> {
        let turn = reppo_sim::rng::uniform(rng, 0.0, std::f32::consts::TAU);
        for k in 0..6 {
            let a = turn + k as f32 * std::f32::consts::TAU / 6.0;
            let r = cfg.world_param("ring_fraction") * cfg.arena.size;
            let center = Vec2::new(a.cos(), a.sin()).scale(r);
            layout.shapes.push(Shape::Circle {
                center,
                radius: 1.0,
            });
        }
        Ok(())
    }
}

static RING: Ring = Ring;
// --- end of the toy world -------------------------------------------------------------

mod common;
use reppo_sim::{ObsMode, ScenarioKind, Trace};

#[test]
fn a_world_registered_outside_the_crate_trains_evaluates_renders_traces_and_exports() {
    let ring = reppo_sim::register_world(&RING).unwrap();
    assert!(
        reppo_sim::register_world(&RING).is_err(),
        "a name registers once"
    );
    assert_eq!(ScenarioKind::parse("Toy-Ring").unwrap(), ring);
    assert!(reppo_sim::registered_worlds()
        .iter()
        .any(|w| w.name() == "toy-ring"));

    // A config names it, round-trips through TOML and is checked by its own rules.
    let mut sim = SimConfig::from_toml("scenario = \"toy-ring\"\n[arena]\nsize = 20.0\n").unwrap();
    assert_eq!(sim.scenario, ring);
    assert_eq!(SimConfig::from_toml(&sim.to_toml()).unwrap(), sim);
    assert_eq!(sim.world_label(), "toy-ring");
    sim.arena.size = 10.0;
    assert_eq!(sim.validate().unwrap_err().field, "arena.size");
    sim.arena.size = 20.0;
    sim.check_feasible().unwrap();
    let layout = Layout::generate(&sim, 5).unwrap();
    assert_eq!(layout.shapes.len(), 6);
    assert_eq!(layout.half_size, 10.0);
    let ring_radius = |l: &Layout| match l.shapes[0] {
        Shape::Circle { center, .. } => center.length(),
        _ => unreachable!("the ring is circles"),
    };
    assert!(
        (ring_radius(&layout) - 5.0).abs() < 1e-4,
        "the default 0.25 x 20 m"
    );

    // Its own numbers come from the open `[world]` table, checked against what it declares.
    let wide = SimConfig::from_toml(
        "scenario = \"toy-ring\"\n[arena]\nsize = 20.0\n[world]\nring_fraction = 0.35\n",
    )
    .unwrap();
    wide.check_feasible().unwrap();
    assert_eq!(SimConfig::from_toml(&wide.to_toml()).unwrap(), wide);
    assert!((ring_radius(&Layout::generate(&wide, 5).unwrap()) - 7.0).abs() < 1e-4);
    let mut bad = wide.clone();
    bad.world.insert("ring_fraction".into(), 0.9);
    let e = bad.validate().unwrap_err();
    assert_eq!(e.field, "world.ring_fraction");
    assert!(e.reason.contains("[0.1, 0.4]"), "{e}");
    let mut bad = wide.clone();
    bad.world.insert("spokes".into(), 3.0);
    let e = bad.validate().unwrap_err();
    assert_eq!(e.field, "world.spokes");
    assert!(e.reason.contains("ring_fraction"), "{e}");
    let mut builtin = SimConfig::for_scenario(ScenarioKind::B);
    builtin.world.insert("ring_fraction".into(), 0.3);
    assert!(builtin
        .validate()
        .unwrap_err()
        .reason
        .contains("(its parameters: none)"));

    // It trains and evaluates as a run, and its episodes fly.
    let dir = tempfile::tempdir().unwrap();
    let (config, ck, traces) = common::tiny_run(&sim, reppo_ppo::Method::RE_PPO, dir.path(), 2);
    assert!(config.contains("scenario = \"toy-ring\""), "{config}");

    // They trace, render, and the model exports.
    assert_eq!(traces.len(), 2);
    assert_eq!(traces[0].scene.scenario, ring);
    let json = serde_json::to_string(&traces[0]).unwrap();
    assert!(json.contains("\"toy-ring\""));
    let back: Trace = serde_json::from_str(&json).unwrap();
    assert_eq!(back.scene.scenario, ring);
    let still = Trace::record(&sim, 3, "still", ObsMode::Absolute, |_, _| vec![-1.0, 0.0]);
    assert_eq!(still.scene.obstacles.len(), 6);
    let png = dir.path().join("ring.png");
    reppo_viz::render_episode_frames(&traces[0], reppo_viz::DEFAULT_FRAMES, &png).unwrap();
    assert!(std::fs::metadata(&png).unwrap().len() > 1000);
    let onnx = reppo_export::to_onnx(&ck).unwrap();
    assert!(!onnx.is_empty());
}
