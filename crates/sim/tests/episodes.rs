//! Episode-level invariants over many seeds: no tunnelling, arrival along the swept
//! segment, spawn rules, and a golden seeded episode.

use rand::{Rng, SeedableRng};
use reppo_sim::{ObsMode, Outcome, ScenarioKind, SimConfig, SimRng, Trace, UavEnv, Vec2};

/// 10^5 random maximum-speed steps over random B and City scenes: a UAV that did not
/// report a collision never overlaps an obstacle, at the end of the step or anywhere
/// along the segment it swept, and a segment through the target is an arrival.
#[test]
fn no_tunnelling_at_top_speed() {
    let mut rng = SimRng::seed_from_u64(11);
    let mut steps = 0usize;
    let (mut collisions, mut arrivals) = (0, 0);
    let samples = 64;
    for (scenario, total) in [
        (ScenarioKind::B, 70_000usize),
        (ScenarioKind::City, 30_000),
        (ScenarioKind::A, 5_000),
    ] {
        let cfg = SimConfig::for_scenario(scenario);
        let r = cfg.uav.radius;
        let reach = cfg.uav.radius + cfg.target.radius + cfg.reward.d_min;
        let mut env = UavEnv::new(&cfg, rng.random());
        let mut done_here = 0;
        while done_here < total {
            let p0 = env.pose().pos;
            let target = env.target();
            let info = env.step(&[1.0, rng.random_range(-1.0..1.0)]);
            let p1 = env.pose().pos;
            steps += 1;
            done_here += 1;
            match info.outcome {
                Outcome::Running | Outcome::Timeout => {
                    // The whole swept segment is free of obstacles and misses the target.
                    for k in 0..=samples {
                        let q = p0 + (p1 - p0).scale(k as f32 / samples as f32);
                        let gap = env.layout().clearance(q);
                        assert!(gap > r - 1e-4, "{scenario:?}: disc overlaps an obstacle at {q:?} (gap {gap}) without a collision");
                        assert!(
                            (q - target).length() > reach - 1e-4,
                            "{scenario:?}: passed through the target at {q:?} without arriving"
                        );
                    }
                }
                Outcome::Collision => {
                    collisions += 1;
                    let gap = env.layout().clearance(p1);
                    assert!(
                        (gap - r).abs() < 2e-3,
                        "collision must stop at contact, gap {gap}"
                    );
                }
                Outcome::Success => {
                    arrivals += 1;
                    assert!(((p1 - target).length() - reach).abs() < 2e-3);
                }
            }
            if info.terminated || info.truncated {
                env.reset(rng.random());
            }
        }
    }
    assert!(steps >= 100_000);
    assert!(collisions > 1000, "{collisions}");
    assert!(arrivals > 10, "arrivals must be exercised: {arrivals}");
}

/// A step aimed straight through the target's centre, whose end point lies beyond
/// the target, is an arrival, not a miss.
#[test]
fn regression_step_through_target_is_arrival() {
    let cfg = SimConfig::for_scenario(ScenarioKind::A);
    let mut env = UavEnv::new(&cfg, 0);
    // Target 1.4 m ahead: a 2.8 m step ends 1.4 m past its centre.
    env.set_state(
        reppo_sim::Pose {
            pos: Vec2::new(0.0, 0.0),
            heading: 0.0,
            speed: 0.0,
        },
        Vec2::new(1.4, 0.0),
    );
    // Start inside the reach? No: reach 0.9 < 1.4.
    assert_eq!(env.step(&[1.0, 0.0]).outcome, Outcome::Success);
}

/// Full-speed steps at a pillar collide instead of passing through it.
#[test]
fn regression_pillar_corner_is_not_skipped() {
    let mut cfg = SimConfig::for_scenario(ScenarioKind::B);
    cfg.layout_seed = Some(3);
    let mut env = UavEnv::new(&cfg, 0);
    let layout = env.layout().clone();
    let s = layout.shapes[0];
    let c = s.center();
    // Aim at the pillar's centre from 2 m beyond its bounding circle: the sweep must hit.
    let from = c + Vec2::new(s.bounding_radius() + 2.0, 0.0);
    assert!(
        layout.clearance(from) > 0.5,
        "test setup: start must be free"
    );
    {
        env.set_state(
            reppo_sim::Pose {
                pos: from,
                heading: std::f32::consts::PI,
                speed: 0.0,
            },
            Vec2::new(-100.0, -100.0),
        );
        let mut out = Outcome::Running;
        for _ in 0..3 {
            out = env.step(&[1.0, 0.0]).outcome;
            if out != Outcome::Running {
                break;
            }
        }
        assert_eq!(out, Outcome::Collision);
    }
}

#[test]
fn spawns_obey_the_rules_over_many_seeds() {
    for (scenario, n) in [
        (ScenarioKind::A, 2000u64),
        (ScenarioKind::B, 2000),
        (ScenarioKind::City, 400),
    ] {
        let cfg = SimConfig::for_scenario(scenario);
        let mut env = UavEnv::new(&cfg, 0);
        for seed in 0..n {
            env.reset(seed);
            let s = env.start();
            let t = env.target();
            let h = env.layout().half_size;
            assert!(
                env.layout().clearance(s.pos) >= 1.5,
                "{scenario:?} seed {seed}: start too close"
            );
            assert!(
                env.layout().clearance(t) >= 1.5,
                "{scenario:?} seed {seed}: target too close"
            );
            let d = (t - s.pos).length();
            assert!(d >= 5.0, "{scenario:?} seed {seed}: start-target {d}");
            if scenario == ScenarioKind::City {
                assert!(d <= 35.0, "seed {seed}: city target {d} m away");
            }
            assert!(s.pos.x.abs() < h && s.pos.y.abs() < h && t.x.abs() < h && t.y.abs() < h);
            assert!((-std::f32::consts::PI..std::f32::consts::PI).contains(&s.heading));
            assert_eq!(s.speed, 0.0);
        }
    }
}

#[test]
fn episode_is_a_pure_function_of_its_seed() {
    for scenario in [ScenarioKind::B, ScenarioKind::City] {
        let cfg = SimConfig::for_scenario(scenario);
        let mut a = UavEnv::new(&cfg, 5);
        let b = UavEnv::new(&cfg, 5);
        a.reset(6);
        a.reset(5);
        assert_eq!(a.layout().shapes, b.layout().shapes);
        assert_eq!(a.start(), b.start());
        assert_eq!(a.target(), b.target());
    }
}

#[test]
fn fixed_layout_seed_keeps_the_layout_and_varies_spawns() {
    let mut cfg = SimConfig::for_scenario(ScenarioKind::B);
    cfg.layout_seed = Some(17);
    let a = UavEnv::new(&cfg, 1);
    let b = UavEnv::new(&cfg, 2);
    assert_eq!(a.layout().shapes, b.layout().shapes);
    assert_ne!(a.start(), b.start());
}

/// Golden values: a seeded random-policy episode in Scenario B. If this changes, seeded
/// results of every earlier run change: bump the trace schema and say so in CHANGELOG.
#[test]
fn golden_seeded_episode_b() {
    let cfg = SimConfig::for_scenario(ScenarioKind::B);
    let mut rng = SimRng::seed_from_u64(42);
    let trace = Trace::record(&cfg, 7, "random", ObsMode::Relative, |_, _| {
        vec![rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)]
    });
    let last = trace.steps.last().unwrap();
    let checksum: f64 = trace
        .steps
        .iter()
        .flat_map(|s| s.obs.iter())
        .map(|&v| v as f64)
        .sum();
    let got = format!(
        "len={} outcome={} ret={:.6} x={:.5} y={:.5} obstacles={} checksum={:.4}",
        trace.summary.length,
        trace.summary.outcome.name(),
        trace.summary.ret,
        last.pose.pos.x,
        last.pose.pos.y,
        trace.scene.obstacles.len(),
        checksum
    );
    assert_eq!(got, GOLDEN_B, "golden episode changed");
}

const GOLDEN_B: &str =
    "len=16 outcome=collision ret=-1.435284 x=4.77235 y=-19.70000 obstacles=4 checksum=294.0802";

/// The spec's bounds hold every observation: random flights (random speed and turn, and
/// climb at free altitude) in every world, in both observation modes, through collisions,
/// arrivals and timeouts; the names have the spec's widths.
#[test]
fn every_observation_lies_inside_the_specs_bounds() {
    let mut rng = SimRng::seed_from_u64(5);
    for scenario in [
        ScenarioKind::A,
        ScenarioKind::B,
        ScenarioKind::City,
        ScenarioKind::B3d,
        ScenarioKind::City3d,
    ] {
        let mut cfg = SimConfig::for_scenario(scenario);
        cfg.episode.max_steps = 300;
        for mode in [ObsMode::Relative, ObsMode::Absolute] {
            let mut env = UavEnv::new(&cfg, rng.random());
            let spec = env.spec(mode);
            let (low, high) = spec.obs_bounds();
            assert_eq!((low.len(), high.len()), (spec.obs_dim(), spec.obs_dim()));
            assert_eq!(spec.state_names().len(), spec.state_dim);
            assert_eq!(spec.action_names().len(), spec.action_dim);
            let mut obs = vec![0.0f32; spec.obs_dim()];
            for _ in 0..4_000 {
                let a: Vec<f32> = (0..spec.action_dim)
                    .map(|_| rng.random_range(-1.0..1.0))
                    .collect();
                let info = env.step(&a);
                env.observe(mode, &mut obs);
                for (k, x) in obs.iter().enumerate() {
                    assert!(
                        (low[k]..=high[k]).contains(x),
                        "{scenario:?} {mode:?}: observation {k} = {x} outside [{}, {}]",
                        low[k],
                        high[k]
                    );
                }
                if info.terminated || info.truncated {
                    env.reset(rng.random());
                }
            }
        }
    }
}
