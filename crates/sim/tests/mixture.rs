//! A mixture of worlds (`reppo_sim::mixture`): every episode flies the world its seed
//! picks, results stay independent of the thread count, a mixture of one world is that
//! world, snapshots restore into the right world, and the state scale does not depend on
//! the world's size when set.

use rand::SeedableRng;
use reppo_sim::rng::uniform;
use reppo_sim::{
    MixEntry, ObsMode, ScenarioKind, SimConfig, SimRng, Slot, UavEnv, VecEnv, WorldMix,
};

fn scaled(kind: ScenarioKind) -> SimConfig {
    let mut s = SimConfig::for_scenario(kind);
    s.state.position_scale = Some(40.0);
    s
}

fn mix() -> WorldMix {
    let entry = |name: &str, weight, sim| MixEntry {
        name: name.into(),
        weight,
        sim,
    };
    let mut far = scaled(ScenarioKind::B);
    far.spawn.min_distance = 25.0;
    let m = WorldMix {
        name: "three".into(),
        entries: vec![
            entry("b", 1.0, scaled(ScenarioKind::B)),
            entry("b-far", 1.0, far),
            entry("city", 2.0, scaled(ScenarioKind::City)),
        ],
        curriculum: None,
    };
    m.check_feasible().unwrap();
    m
}

/// Random actions for `steps` steps: observations, rewards, and the (world, seed) of
/// every ended episode.
fn fly(mut v: VecEnv, steps: usize) -> (Vec<f32>, Vec<f32>, Vec<(u16, u64)>) {
    let n = v.len();
    let mut rng = SimRng::seed_from_u64(5);
    let (mut rewards, mut ended) = (Vec::new(), Vec::new());
    let mut actions = vec![0.0; 2 * n];
    for _ in 0..steps {
        actions
            .iter_mut()
            .for_each(|a| *a = uniform(&mut rng, -1.0, 1.0));
        v.step(&actions);
        rewards.extend(v.steps().iter().map(|s| s.reward));
        ended.extend(
            v.steps()
                .iter()
                .filter(|s| s.ended())
                .map(|s| (s.world, s.episode_seed)),
        );
    }
    (v.obs().to_vec(), rewards, ended)
}

#[test]
fn episodes_fly_the_world_their_seed_picks_on_any_thread_count() {
    let m = mix();
    let one = fly(
        VecEnv::new_mixed(&m, 12, 3, ObsMode::Relative, 1).unwrap(),
        600,
    );
    let two = fly(
        VecEnv::new_mixed(&m, 12, 3, ObsMode::Relative, 2).unwrap(),
        600,
    );
    assert_eq!(one, two);
    let ended = &one.2;
    assert!(ended.len() > 30, "{} episodes", ended.len());
    for &(world, seed) in ended {
        assert_eq!(world as usize, m.pick(seed));
    }
    for w in 0..3u16 {
        assert!(ended.iter().any(|e| e.0 == w), "world {w} never flown");
    }
}

#[test]
fn an_episode_of_a_mixture_is_the_episode_of_its_world_alone() {
    let m = mix();
    for seed in [1u64, 2, 77, 1 << 40] {
        let slot = Slot::with_mixed_episode(&m, seed);
        let world = &m.entries[m.pick(seed)].sim;
        let alone = UavEnv::new(world, seed);
        assert_eq!(slot.env().config(), world);
        assert_eq!(slot.env().pose(), alone.pose());
        assert_eq!(slot.env().target(), alone.target());
        assert_eq!(slot.env().layout().shapes, alone.layout().shapes);
    }
}

#[test]
fn a_mixture_of_one_world_steps_as_that_world() {
    let cfg = SimConfig::for_scenario(ScenarioKind::B);
    let a = fly(VecEnv::new(&cfg, 6, 9, ObsMode::Absolute, 1).unwrap(), 400);
    let b = fly(
        VecEnv::new_mixed(&WorldMix::single(cfg), 6, 9, ObsMode::Absolute, 1).unwrap(),
        400,
    );
    assert_eq!(a, b);
}

#[test]
fn a_snapshot_restores_each_env_into_its_world() {
    let m = mix();
    let mut v = VecEnv::new_mixed(&m, 8, 11, ObsMode::Relative, 1).unwrap();
    let mut rng = SimRng::seed_from_u64(2);
    let mut actions = vec![0.0; 16];
    for _ in 0..150 {
        actions
            .iter_mut()
            .for_each(|a| *a = uniform(&mut rng, -1.0, 1.0));
        v.step(&actions);
    }
    let snap = v.snapshot();
    let worlds: Vec<usize> = (0..8).map(|i| v.world(i)).collect();
    let mut back = VecEnv::new_mixed(&m, 8, 0, ObsMode::Relative, 1).unwrap();
    back.restore(&snap).unwrap();
    assert_eq!(v.obs(), back.obs());
    assert_eq!(worlds, (0..8).map(|i| back.world(i)).collect::<Vec<_>>());
    assert_eq!(fly(v, 200), fly(back, 200));
}

/// Random actions until every env has ended at least one episode.
fn warm(v: &mut VecEnv, steps: usize) {
    let mut rng = SimRng::seed_from_u64(2);
    let mut actions = vec![0.0; 2 * v.len()];
    for _ in 0..steps {
        actions
            .iter_mut()
            .for_each(|a| *a = uniform(&mut rng, -1.0, 1.0));
        v.step(&actions);
    }
}

/// A curriculum moves the weights while episodes run: a restore must put each running
/// episode back in the world it flies, not in the one its seed picks under the new
/// weights; and new episodes follow the weights.
#[test]
fn reweighted_envs_resume_their_running_episodes_in_their_worlds_and_follow_the_weights() {
    let m = mix();
    let mut v = VecEnv::new_mixed(&m, 8, 11, ObsMode::Relative, 1).unwrap();
    warm(&mut v, 150);
    // Almost everything to the first world: new episodes go there.
    let weights = [1.0, 1e-6, 1e-6];
    v.set_weights(&weights).unwrap();
    let before: Vec<usize> = (0..8).map(|i| v.world(i)).collect();
    assert!(
        before.iter().any(|&w| w != 0),
        "some episode runs elsewhere"
    );
    let snap = v.snapshot();
    assert!(snap.envs.iter().all(|s| s.world.is_some()));
    let mut back = VecEnv::new_mixed(&m, 8, 0, ObsMode::Relative, 1).unwrap();
    back.set_weights(&weights).unwrap();
    back.restore(&snap).unwrap();
    assert_eq!(before, (0..8).map(|i| back.world(i)).collect::<Vec<_>>());
    assert_eq!(v.obs(), back.obs());
    let (a, b) = (fly(v, 400), fly(back, 400));
    assert_eq!(a, b);
    let ended = &a.2;
    assert!(ended.len() > 8);
    // Only the running episodes (at most one per env) end outside the first world.
    let elsewhere = |w: &mut dyn Iterator<Item = usize>| w.filter(|&w| w != 0).count();
    assert!(
        elsewhere(&mut ended.iter().map(|(w, _)| *w as usize))
            <= elsewhere(&mut before.iter().copied()),
        "{ended:?}"
    );

    // Without the named worlds, the new weights would re-draw some running episodes.
    let mut v = VecEnv::new_mixed(&m, 8, 11, ObsMode::Relative, 1).unwrap();
    warm(&mut v, 150);
    v.set_weights(&weights).unwrap();
    let mut stripped = v.snapshot();
    stripped.envs.iter_mut().for_each(|s| s.world = None);
    let mut wrong = VecEnv::new_mixed(&m, 8, 0, ObsMode::Relative, 1).unwrap();
    wrong.set_weights(&weights).unwrap();
    wrong.restore(&stripped).unwrap();
    assert_ne!(before, (0..8).map(|i| wrong.world(i)).collect::<Vec<_>>());
}

#[test]
fn weights_and_snapshot_worlds_that_cannot_be_the_mixtures_are_refused() {
    let m = mix();
    let mut v = VecEnv::new_mixed(&m, 4, 1, ObsMode::Relative, 1).unwrap();
    for bad in [&[1.0, 1.0][..], &[1.0, 0.0, 1.0], &[1.0, f64::NAN, 1.0]] {
        let e = v.set_weights(bad).unwrap_err();
        assert!(e.to_string().contains("mixture weights"), "{e}");
    }
    v.set_weights(&[1.0, 2.0, 3.0]).unwrap();
    let before = v.snapshot();
    let mut snap = before.clone();
    snap.envs[2].world = Some(3);
    let e = v.restore(&snap).unwrap_err();
    assert!(
        e.to_string()
            .contains("env 2 of the snapshot flies world 3"),
        "{e}"
    );
    assert_eq!(v.snapshot(), before, "a refused restore changes nothing");
    // The slot's own check says the same (Python's pickles go through it).
    assert!(Slot::with_mixed_episode(&m, 1)
        .check_snapshot(&snap.envs[2])
        .unwrap_err()
        .contains("world 3, in a slot of 3 worlds"));
}

#[test]
fn a_set_position_scale_divides_positions_by_the_same_metres_in_every_world() {
    let m = mix();
    let spec = m.spec(ObsMode::Absolute);
    let (low, high) = spec.obs_bounds();
    let rays = spec.ray_dim();
    for seed in 0..40u64 {
        let slot = Slot::with_mixed_episode(&m, seed);
        let mut obs = vec![0.0; spec.obs_dim()];
        slot.env().observe(ObsMode::Absolute, &mut obs);
        let p = slot.env().pose().pos;
        assert_eq!((obs[rays], obs[rays + 1]), (p.x / 40.0, p.y / 40.0));
        for (k, v) in obs.iter().enumerate() {
            assert!(low[k] <= *v && *v <= high[k], "number {k} = {v}");
        }
    }
    // The paper's scale is unchanged without the option.
    let b = SimConfig::for_scenario(ScenarioKind::B);
    let env = UavEnv::new(&b, 3);
    let mut obs = vec![0.0; b.spec(ObsMode::Absolute).obs_dim()];
    env.observe(ObsMode::Absolute, &mut obs);
    let r = b.spec(ObsMode::Absolute).ray_dim();
    assert_eq!(obs[r], env.pose().pos.x / env.layout().half_size);
}

#[test]
fn layouts_limits_episodes_to_that_many_distinct_layouts_and_spawns_still_vary() {
    let mut cfg = SimConfig::for_scenario(ScenarioKind::B);
    cfg.layouts = Some(3);
    cfg.check_feasible().unwrap();
    let mut distinct: Vec<Vec<reppo_sim::Shape>> = Vec::new();
    let mut starts = std::collections::BTreeSet::new();
    for seed in (0..60u64).chain((0..20).map(|k| (1u64 << 63) + k)) {
        let env = UavEnv::new(&cfg, seed);
        let shapes = env.layout().shapes.clone();
        if !distinct.contains(&shapes) {
            distinct.push(shapes);
        }
        starts.insert(format!("{:?}", env.start().pos));
        // Layout `seed mod 3`, the same for a training and an evaluation seed.
        let twin = UavEnv::new(&cfg, seed % 3 + 3 * 1000);
        assert_eq!(env.layout().shapes, twin.layout().shapes);
    }
    assert_eq!(distinct.len(), 3);
    assert!(starts.len() > 50, "spawns vary: {}", starts.len());
    // Unset, every episode has its own layout, as before.
    let free = SimConfig::for_scenario(ScenarioKind::B);
    assert_ne!(
        UavEnv::new(&free, 1).layout().shapes,
        UavEnv::new(&free, 4).layout().shapes
    );
    let mut both = cfg.clone();
    both.layout_seed = Some(2);
    assert_eq!(both.validate().unwrap_err().field, "layouts");
}
