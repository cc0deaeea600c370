//! The guide observation (`[guide]`, issue 42): off by default (the paper's observation
//! unchanged), the frontier explorer's next waypoint from a map of only what the
//! observation showed, inside the spec's bounds, good enough that a pilot following it
//! alone finds the target, resumed byte-identical from a snapshot, refused where it does
//! not fit.

use reppo_sim::explore::{GuideConfig, GUIDE_DIM};
use reppo_sim::map::MapObsConfig;
use reppo_sim::{ObsMode, Outcome, Pose, ScenarioKind, SimConfig, UavEnv, Vec2, VecEnv};

fn with_guide(scenario: ScenarioKind) -> SimConfig {
    let mut cfg = SimConfig::for_scenario(scenario);
    cfg.guide = Some(GuideConfig::default());
    cfg.validate().unwrap();
    cfg.check_feasible().unwrap();
    cfg
}

#[path = "support/resume.rs"]
mod resume;
use resume::action;

/// The guide's numbers of an observation.
fn guide_of(cfg: &SimConfig, obs: &[f32]) -> [f32; GUIDE_DIM] {
    let spec = cfg.spec(ObsMode::Absolute);
    let at = spec.ray_dim() + spec.state_dim;
    obs[at..at + GUIDE_DIM].try_into().unwrap()
}

#[test]
fn the_guide_is_off_by_default_and_adds_five_numbers_after_the_state() {
    let cfg = SimConfig::for_scenario(ScenarioKind::B);
    assert!(cfg.guide.is_none());
    let spec = cfg.spec(ObsMode::Absolute);
    assert_eq!((spec.guide_dim, spec.obs_dim()), (0, 64));
    assert!(!cfg.to_toml().contains("[guide]"));
    assert!(!serde_json::to_string(&spec).unwrap().contains("guide"));
    let spec = with_guide(ScenarioKind::B).spec(ObsMode::Absolute);
    assert_eq!((spec.guide_dim, spec.obs_dim()), (5, 69));
    assert_eq!(spec.net_state_dim(), 4 + 5);
    // With the map window too, the window stays last (a body reads it from the end).
    let mut both = with_guide(ScenarioKind::B);
    both.map = Some(MapObsConfig::default());
    let spec = both.spec(ObsMode::Absolute);
    assert_eq!(spec.net_state_dim(), 4 + 5 + 324);
    let env = UavEnv::new(&both, 5);
    let mut obs = vec![0.0; spec.obs_dim()];
    env.observe(ObsMode::Absolute, &mut obs);
    assert_eq!(&guide_of(&both, &obs), env.guide().unwrap().features());
    let mut only_map = both.clone();
    only_map.guide = None;
    let plain = UavEnv::new(&only_map, 5);
    let mut window = vec![0.0; only_map.spec(ObsMode::Absolute).obs_dim()];
    plain.observe(ObsMode::Absolute, &mut window);
    assert_eq!(&obs[69..], &window[64..], "the same window after the guide");
    // From a file, the section's own names.
    let toml = "scenario = \"b\"\n[guide]\ncell = 0.25\nmargin = 0.5\n";
    let cfg = SimConfig::from_toml(toml).unwrap();
    assert_eq!(
        cfg.guide,
        Some(GuideConfig {
            cell: 0.25,
            margin: 0.5,
            ..GuideConfig::default()
        })
    );
    assert!(SimConfig::from_toml(&cfg.to_toml()).unwrap().guide == cfg.guide);
    assert!(SimConfig::from_toml("scenario = \"b\"\n[guide]\nsize = 7\n").is_err());
}

#[test]
fn every_guide_observation_lies_inside_the_spec_bounds() {
    for scenario in [
        ScenarioKind::A,
        ScenarioKind::B,
        ScenarioKind::City,
        ScenarioKind::Maze,
        ScenarioKind::Forest,
    ] {
        for mode in [ObsMode::Absolute, ObsMode::Relative] {
            let cfg = with_guide(scenario);
            let spec = cfg.spec(mode);
            let (low, high) = spec.obs_bounds();
            assert_eq!(low.len(), spec.obs_dim());
            let mut env = UavEnv::new(&cfg, 3);
            let mut obs = vec![0.0; spec.obs_dim()];
            let mut had_waypoint = false;
            for k in 0..300 {
                let info = env.step(&action(k));
                env.observe(mode, &mut obs);
                for (i, v) in obs.iter().enumerate() {
                    assert!(
                        low[i] <= *v && *v <= high[i],
                        "{scenario:?} {mode:?} number {i} = {v}"
                    );
                }
                let g = guide_of(&cfg, &obs);
                assert!(g[0] == 0.0 || g[0] == 1.0);
                assert!(g[4] == 0.0 || g[4] == 1.0);
                if g[0] == 1.0 {
                    had_waypoint = true;
                    assert!((g[1].hypot(g[2]) - 1.0).abs() < 1e-4, "{g:?}");
                } else {
                    assert_eq!(g, [0.0; GUIDE_DIM]);
                }
                if info.terminated || info.truncated {
                    env.reset(k as u64 + 100);
                }
            }
            assert!(had_waypoint, "{scenario:?}: the guide never had a waypoint");
        }
    }
}

/// The guide reads only what the rays reached: two episodes alike but for a target
/// out of the sensor's reach behind the UAV give the same numbers, and a target in
/// sight turns the waypoint into the target, ahead.
#[test]
fn the_guide_knows_the_target_only_once_a_ray_has_seen_it() {
    let cfg = with_guide(ScenarioKind::A);
    let start = Pose {
        pos: Vec2::new(0.0, 0.0),
        heading: 0.0,
        speed: 0.0,
    };
    let features = |target: Vec2| {
        let mut env = UavEnv::new(&cfg, 1);
        env.set_state(start, target);
        *env.guide().unwrap().features()
    };
    let far_a = features(Vec2::new(-16.0, 4.0));
    let far_b = features(Vec2::new(-15.0, -6.0));
    assert_eq!(far_a, far_b);
    assert_eq!((far_a[0], far_a[4]), (1.0, 0.0), "a frontier: {far_a:?}");
    let ahead = features(Vec2::new(6.0, 0.5));
    assert_eq!((ahead[0], ahead[4]), (1.0, 1.0), "the target: {ahead:?}");
    assert!(ahead[1] > 0.95, "straight ahead: {ahead:?}");
    assert!(
        (ahead[3] * cfg.sensor.length - 6.0).abs() < 1.0,
        "about 6 m: {ahead:?}"
    );
}

/// A pilot that does nothing but turn towards the guide's bearing and fly finds the
/// target in the worlds a learned pilot fails (a maze, a forest), and in Scenario B: the
/// guide carries the plan, not only a direction.
#[test]
fn a_pilot_that_only_follows_the_guide_finds_the_target() {
    for (scenario, least) in [
        (ScenarioKind::B, 0.85),
        (ScenarioKind::Maze, 0.85),
        (ScenarioKind::Forest, 0.85),
    ] {
        let cfg = with_guide(scenario);
        let max_turn = cfg.uav.max_turn_deg.to_radians();
        let step = cfg.uav.max_speed * cfg.uav.dt;
        let mut found = 0;
        let episodes = 20;
        for e in 0..episodes {
            let mut env = UavEnv::new(&cfg, 1000 + e);
            loop {
                // The rule by hand from the observation's numbers, then the env's own.
                let mut obs = vec![0.0; cfg.spec(ObsMode::Absolute).obs_dim()];
                env.observe(ObsMode::Absolute, &mut obs);
                let g = guide_of(&cfg, &obs);
                let turn = g[2].atan2(g[1]);
                let act = if g[0] == 0.0 {
                    [-1.0, 1.0]
                } else if turn.abs() > max_turn {
                    [-1.0, turn.signum()]
                } else {
                    let dist = (g[3] * cfg.sensor.length).min(step);
                    [2.0 * dist / step - 1.0, turn / max_turn]
                };
                let theirs =
                    env.guide()
                        .unwrap()
                        .follower_action(max_turn, step, cfg.sensor.length);
                assert_eq!(act, theirs, "Guide::follower_action is this rule");
                let info = env.step(&act);
                if info.terminated || info.truncated {
                    found += usize::from(info.outcome == Outcome::Success);
                    break;
                }
            }
        }
        let share = found as f32 / episodes as f32;
        assert!(
            share >= least,
            "{scenario:?}: the guide's follower found {found} of {episodes}"
        );
    }
}

#[test]
fn a_slot_with_a_guide_resumes_byte_identical_through_json() {
    let mut cfg = with_guide(ScenarioKind::Forest);
    cfg.map = Some(MapObsConfig::default());
    let snap = resume::assert_slot_resumes_byte_identical(&cfg);
    assert!(snap.guide.is_some() && snap.map.is_some());
}

#[test]
fn a_snapshot_whose_guide_does_not_fit_is_refused() {
    let cfg = with_guide(ScenarioKind::B);
    let mut v = VecEnv::new(&cfg, 2, 7, ObsMode::Absolute, 1).unwrap();
    let mut snap = v.snapshot();
    snap.envs[1].guide = None;
    let err = v.restore(&snap).unwrap_err();
    assert!(err.to_string().contains("[guide]"), "{err}");
    let mut snap = v.snapshot();
    snap.envs[0].guide.as_mut().unwrap().cells.pop();
    assert!(v.restore(&snap).unwrap_err().to_string().contains("cells"));
    let plain = SimConfig::for_scenario(ScenarioKind::B);
    let mut w = VecEnv::new(&plain, 2, 7, ObsMode::Absolute, 1).unwrap();
    let err = w.restore(&v.snapshot()).unwrap_err();
    assert!(err.to_string().contains("without a guide"), "{err}");
}

#[test]
fn a_bad_guide_setting_is_refused_naming_its_field() {
    let mut cfg = SimConfig::for_scenario(ScenarioKind::B);
    for (cell, margin, field) in [
        (0.1, 0.35, "guide.cell"),
        (3.0, 0.35, "guide.cell"),
        (0.5, -0.1, "guide.margin"),
        (0.5, f32::NAN, "guide.margin"),
    ] {
        cfg.guide = Some(GuideConfig {
            cell,
            margin,
            ..GuideConfig::default()
        });
        let e = cfg.validate().unwrap_err();
        assert_eq!(e.field, field, "{e}");
    }
    let mut space = SimConfig::for_scenario(ScenarioKind::B3d);
    space.guide = Some(GuideConfig::default());
    let e = space.validate().unwrap_err();
    assert_eq!(e.field, "guide.cell");
    assert!(e.reason.contains("planar"), "{e}");
}

/// `guide.follow`: the env adds the guide's follower action to the one it is given, so a
/// zero action flies the follower (a learned pilot is a residual on the plan); without
/// it the action is used as given, and the follower alone finds the target.
#[test]
fn with_follow_a_zero_action_flies_the_guides_follower() {
    let plain = with_guide(ScenarioKind::Maze);
    let mut follow = plain.clone();
    follow.guide.as_mut().unwrap().follow = true;
    follow.validate().unwrap();
    assert!(follow.to_toml().contains("follow = true"));
    assert!(!plain.to_toml().contains("follow"));
    let max_turn = plain.uav.max_turn_deg.to_radians();
    let step = plain.uav.max_speed * plain.uav.dt;
    let (mut found, episodes) = (0, 10);
    for e in 0..episodes {
        let mut a = UavEnv::new(&follow, 200 + e);
        let mut b = UavEnv::new(&plain, 200 + e);
        for k in 0..1000 {
            let base = b
                .guide()
                .unwrap()
                .follower_action(max_turn, step, plain.sensor.length);
            let (ia, ib) = (a.step(&[0.0, 0.0]), b.step(&base));
            assert_eq!(a.pose(), b.pose(), "episode {e} step {k}");
            assert_eq!(ia.reward.to_bits(), ib.reward.to_bits());
            if ia.terminated || ia.truncated {
                found += usize::from(ia.outcome == Outcome::Success);
                break;
            }
        }
    }
    assert!(found >= 8, "the follower found {found} of {episodes}");
    // A residual moves it: full speed ahead on top of the follower is not the follower.
    let mut a = UavEnv::new(&follow, 7);
    let mut b = UavEnv::new(&follow, 7);
    a.step(&[0.0, 0.0]);
    b.step(&[0.0, 1.0]);
    assert_ne!(a.pose(), b.pose());
}

/// `guide.residual_scale`: the residual is clipped and scaled before the follower's action
/// is added, so a scale of 0.5 flies `0.5 * clip(a)` on top of the follower; absent, the
/// action is added as given and nothing is written; it needs `guide.follow`.
#[test]
fn a_residual_scale_bounds_the_residual_on_the_follower() {
    let plain = with_guide(ScenarioKind::Maze);
    let mut follow = plain.clone();
    follow.guide.as_mut().unwrap().follow = true;
    let mut scaled = follow.clone();
    scaled.guide.as_mut().unwrap().residual_scale = Some(0.5);
    scaled.validate().unwrap();
    assert!(scaled.to_toml().contains("residual_scale = 0.5"));
    assert!(!follow.to_toml().contains("residual_scale"));
    assert_eq!(
        SimConfig::from_toml(&scaled.to_toml()).unwrap().guide,
        scaled.guide
    );
    for e in 0..3 {
        let mut a = UavEnv::new(&scaled, 300 + e);
        let mut b = UavEnv::new(&follow, 300 + e);
        for k in 0..200 {
            // A residual far outside [-1, 1]: clipped to (1, -1), then halved.
            let (ia, ib) = (a.step(&[7.0, -3.0]), b.step(&[0.5, -0.5]));
            assert_eq!(a.pose(), b.pose(), "episode {e} step {k}");
            assert_eq!(ia.reward.to_bits(), ib.reward.to_bits());
            if ia.terminated || ia.truncated {
                break;
            }
        }
    }
    let mut bad = scaled.clone();
    for (s, reason) in [
        (0.0, "must be in"),
        (1.5, "must be in"),
        (f32::NAN, "must be in"),
    ] {
        bad.guide.as_mut().unwrap().residual_scale = Some(s);
        let e = bad.validate().unwrap_err();
        assert_eq!(e.field, "guide.residual_scale", "{e}");
        assert!(e.reason.contains(reason), "{e}");
    }
    let mut unfollowed = plain.clone();
    unfollowed.guide.as_mut().unwrap().residual_scale = Some(0.5);
    let e = unfollowed.validate().unwrap_err();
    assert_eq!(e.field, "guide.residual_scale");
    assert!(e.reason.contains("guide.follow"), "{e}");
}
