//! The frontier explorer (issue 42; at free altitude issue 44): it reads only what a
//! learned pilot observes, solves a hand-made maze it has never seen, flies `b3d` and
//! `city3d`, and flies the same bytes twice.

use reppo_pilots::{AStarOracle, Frontier, Reactive};
use reppo_ppo::eval::evaluate_pilot;
use reppo_ppo::Pilot;
use reppo_sim::{ObsMode, ScenarioKind, Scene, SimConfig, UavEnv};

/// A world of one scene, from TOML text.
fn scene_world(text: &str) -> SimConfig {
    let mut sim = SimConfig::for_scenario(ScenarioKind::Scene);
    sim.set_scene(Scene::from_toml(text).expect("the test's scene parses"));
    sim
}

/// A serpentine of three bands in a 40 m arena, a fixed start in the south-west facing
/// east and the target in the north-east: the target is out of every ray's reach from the
/// start and the way to it turns twice.
const MAZE: &str = r#"
name = "hand-made maze"
[arena]
size = [40.0, 40.0]
[[obstacles]]
kind = "box"
center = [4.0, -7.0]
size = [32.0, 1.0]
[[obstacles]]
kind = "box"
center = [-4.0, 7.0]
size = [32.0, 1.0]
[[obstacles]]
kind = "circle"
center = [0.0, -14.0]
radius = 1.5
[spawn]
pairs = [{ start = [-15.0, -15.0], target = [15.0, 15.0], heading_deg = 0.0 }]
"#;

/// Flies `pilot` alone in `env` for at most `steps` steps, returning each step's
/// observation and action (the world's action width: 2 in the plane, 3 at free altitude).
fn fly(pilot: &mut dyn Pilot, env: &mut UavEnv, steps: usize) -> Vec<(Vec<f32>, Vec<f32>)> {
    let spec = env.config().spec(ObsMode::Absolute);
    pilot.begin(&[&*env]);
    let mut out = Vec::new();
    for _ in 0..steps {
        let mut obs = vec![0.0; spec.obs_dim()];
        env.observe(ObsMode::Absolute, &mut obs);
        let mut action = vec![0.0f32; spec.action_dim];
        pilot.act(&[0], &[&*env], &obs, &mut action);
        let st = env.step(&action);
        out.push((obs, action));
        if st.terminated || st.truncated {
            break;
        }
    }
    out
}

#[test]
fn frontier_solves_a_hand_made_maze_without_colliding() {
    let sim = scene_world(MAZE);
    let r = evaluate_pilot(&mut Frontier::default(), &sim, 20, 3, false);
    eprintln!(
        "frontier in the hand-made maze: SR {:.2} TR {:.2} CR {:.2} SPL {:.3}",
        r.success_rate, r.timeout_rate, r.collision_rate, r.spl
    );
    assert_eq!(r.success_rate, 1.0, "{r:?}");
    // The floor does not: the way leads away from the target twice.
    let floor = evaluate_pilot(&mut Reactive, &sim, 20, 3, false);
    assert!(floor.success_rate < r.success_rate, "reactive {floor:?}");
    // The ceiling knows the way: a searcher's path is longer, never shorter.
    let ceiling = evaluate_pilot(&mut AStarOracle::default(), &sim, 20, 3, false);
    assert!(
        r.spl < ceiling.spl && r.spl > 0.2,
        "SPL {} vs oracle {}",
        r.spl,
        ceiling.spl
    );
}

#[test]
fn frontier_acts_only_on_what_its_rays_saw() {
    // Two worlds that differ only in a pillar in the north band. Until a ray reaches it,
    // the observations are the same, so the actions must be too: the pilot is handed
    // the env (as every pilot is), and this shows it does not read the layout from it.
    let with_pillar = MAZE.replace(
        "[spawn]",
        "[[obstacles]]\nkind = \"circle\"\ncenter = [-8.0, 14.0]\nradius = 1.0\n[spawn]",
    );
    let (a, b) = (scene_world(MAZE), scene_world(&with_pillar));
    let seed = 5;
    let (mut ea, mut eb) = (UavEnv::new(&a, seed), UavEnv::new(&b, seed));
    assert_eq!(ea.pose(), eb.pose(), "the same fixed start");
    let fa = fly(&mut Frontier::default(), &mut ea, 1000);
    let fb = fly(&mut Frontier::default(), &mut eb, 1000);
    let same_obs = fa.iter().zip(&fb).take_while(|(x, y)| x.0 == y.0).count();
    assert!(
        same_obs >= 30,
        "the pillar is seen only after the pilot has flown a while: {same_obs} steps"
    );
    for (t, (x, y)) in fa.iter().zip(&fb).take(same_obs).enumerate() {
        assert_eq!(
            x.1, y.1,
            "step {t}: the same observations, different actions"
        );
    }
}

#[test]
fn frontier_flies_the_same_episodes_twice_and_in_any_batch() {
    let sim = SimConfig::for_scenario(ScenarioKind::Maze);
    let once = evaluate_pilot(&mut Frontier::default(), &sim, 12, 9, false);
    let twice = evaluate_pilot(&mut Frontier::default(), &sim, 12, 9, false);
    assert_eq!(once.results, twice.results);
    // A batch of one flies each episode as the batch of twelve does: a slot's map is its
    // own.
    let alone = evaluate_pilot(&mut Frontier::default(), &sim, 1, 9, false);
    assert_eq!(alone.results[0], once.results[0]);
}

/// At free altitude (issue 44) the layered explorer finds the target in `b3d` and
/// `city3d` without a collision, below the 3D oracle's SPL; it flies the same episodes
/// twice and alone as in a batch.
#[test]
fn frontier_flies_free_altitude_without_colliding() {
    for (scenario, episodes, floor) in [
        (ScenarioKind::B3d, 60, 0.9),
        (ScenarioKind::City3d, 24, 0.8),
    ] {
        let sim = SimConfig::for_scenario(scenario);
        let r = evaluate_pilot(&mut Frontier::default(), &sim, episodes, 1001, false);
        eprintln!(
            "frontier in {scenario}: SR {:.2} TR {:.2} CR {:.2} SPL {:.3}",
            r.success_rate, r.timeout_rate, r.collision_rate, r.spl
        );
        assert!(r.success_rate >= floor, "{scenario}: {r:?}");
        assert_eq!(r.collision_rate, 0.0, "{scenario}");
        let ceiling = evaluate_pilot(&mut AStarOracle::default(), &sim, episodes, 1001, false);
        assert!(
            r.spl > 0.1 && r.spl < ceiling.spl,
            "SPL {} vs oracle {}",
            r.spl,
            ceiling.spl
        );
        let twice = evaluate_pilot(&mut Frontier::default(), &sim, episodes, 1001, false);
        assert_eq!(r.results, twice.results);
        let alone = evaluate_pilot(&mut Frontier::default(), &sim, 1, 1001, false);
        assert_eq!(alone.results[0], r.results[0]);
    }
}

/// At free altitude too it acts only on what its rays saw: two `b3d` worlds whose
/// layouts differ (the pillars' count range) give the same actions for as long as they
/// give the same observations, and the observations do differ at some point.
#[test]
fn frontier_at_free_altitude_acts_only_on_what_its_rays_saw() {
    let a = SimConfig::for_scenario(ScenarioKind::B3d);
    let mut b = a.clone();
    // Another layout under the same episode seed: different pillars, and the same start
    // and target only where the spawn draws them alike; the test needs only the first
    // observations' agreement, so it looks for a seed where the first one agrees.
    b.pillars.min_count = 8;
    b.pillars.max_count = 8;
    let mut checked = 0;
    for seed in 0..200u64 {
        let (mut ea, mut eb) = (UavEnv::new(&a, seed), UavEnv::new(&b, seed));
        let fa = fly(&mut Frontier::default(), &mut ea, 1000);
        let fb = fly(&mut Frontier::default(), &mut eb, 1000);
        let same_obs = fa.iter().zip(&fb).take_while(|(x, y)| x.0 == y.0).count();
        if same_obs < 3 || same_obs == fa.len().min(fb.len()) {
            continue;
        }
        for (t, (x, y)) in fa.iter().zip(&fb).take(same_obs).enumerate() {
            assert_eq!(
                x.1, y.1,
                "seed {seed}, step {t}: the same observations, different actions"
            );
        }
        checked += 1;
        if checked == 3 {
            return;
        }
    }
    panic!("found only {checked} episodes whose observations agree for a while and then differ");
}

/// With the climb held (and no climb speed at all) the explorer flies level and finds the
/// targets its ball can reach from its altitude (the unit test
/// `regression_a_held_climb_flies_level_towards_a_target_off_its_altitude` pins the step).
#[test]
fn frontier_flies_level_when_the_climb_is_held() {
    let mut sim = SimConfig::for_scenario(ScenarioKind::B3d);
    let sp = sim.space_mut();
    sp.climb_held = true;
    sp.climb_speed = 0.0;
    (sp.start_min_altitude, sp.start_max_altitude) = (3.0, 3.0);
    // A target a little above the UAV's altitude, within reach of its ball flying level.
    (sp.target_min_altitude, sp.target_max_altitude) = (3.3, 3.5);
    let r = evaluate_pilot(&mut Frontier::default(), &sim, 30, 1001, false);
    assert!(r.success_rate >= 0.9, "{r:?}");
    assert_eq!(r.collision_rate, 0.0);
}

#[test]
fn frontier_is_refused_at_free_altitude_without_a_horizontal_fan() {
    let mut sim = SimConfig::for_scenario(ScenarioKind::B3d);
    sim.space_mut().elevations_deg = vec![-30.0, 30.0];
    let err = Frontier::default().check_world(&sim).unwrap_err();
    assert!(
        err.contains("frontier") && err.contains("horizontal"),
        "{err}"
    );
}

/// Regression: the hand-written pilots read each observation row as rays plus the
/// plane's state, so in a world with a map observation (`[map]`: a window after the
/// state) they read every row after the first at the wrong place. They now take the row
/// width from the world's spec, and the window changes none of their actions.
#[test]
fn regression_hand_written_pilots_read_rows_of_a_world_with_a_map_observation() {
    let plain = SimConfig::for_scenario(ScenarioKind::B);
    let mut mapped = plain.clone();
    mapped.map = Some(reppo_sim::map::MapObsConfig::default());
    let strip = |mut r: reppo_ppo::EvalReport| {
        r.scenario.clear();
        r.results
    };
    let f = |sim: &SimConfig| strip(evaluate_pilot(&mut Frontier::default(), sim, 8, 4, false));
    assert_eq!(f(&plain), f(&mapped));
    let r = |sim: &SimConfig| strip(evaluate_pilot(&mut Reactive, sim, 8, 4, false));
    assert_eq!(r(&plain), r(&mapped));
}

/// A hand-written pilot gives the action to fly: a world whose env adds the guide's
/// follower to it (`guide.follow`) is refused, naming the field.
#[test]
fn the_hand_written_pilots_refuse_a_world_that_follows_the_guide() {
    let mut sim = reppo_sim::SimConfig::for_scenario(reppo_sim::ScenarioKind::B);
    sim.guide = Some(reppo_sim::explore::GuideConfig {
        follow: true,
        ..Default::default()
    });
    for name in reppo_pilots::PILOTS {
        let p = reppo_pilots::pilot_by_name(name).unwrap();
        let e = p.check_world(&sim).unwrap_err();
        assert!(e.contains("guide.follow"), "{name}: {e}");
    }
    sim.guide.as_mut().unwrap().follow = false;
    for name in reppo_pilots::PILOTS {
        reppo_pilots::pilot_by_name(name)
            .unwrap()
            .check_world(&sim)
            .unwrap();
    }
}
