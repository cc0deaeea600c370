//! Golden hashes of short training runs, pinned before the run-lifecycle redesign so
//! that it (and any later refactor) provably keeps every result bit-identical: the
//! final weights, Adam's moments, the training episodes and a held-out evaluation of
//! each method in each scenario, for 1 and 2 threads.

use reppo_ppo::eval::evaluate;
use reppo_ppo::{EpisodeRecord, Learner, Method, TrainConfig};
use reppo_sim::{ScenarioKind, SimConfig};

/// FNV-1a, 64 bit: a stable hash with no dependency (the values below are pinned).
fn fnv(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| {
        (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

fn floats(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

/// (weights, episodes.csv rows without nothing time-dependent, evaluation) hashes.
fn run(method: Method, scenario: ScenarioKind, threads: usize) -> (u64, u64, u64) {
    run_in(method, SimConfig::for_scenario(scenario), threads)
}

/// [`run`] in the world of `sim`.
fn run_in(method: Method, sim: SimConfig, threads: usize) -> (u64, u64, u64) {
    let mut cfg = TrainConfig {
        method,
        total_steps: 3 * 4 * 32,
        seed: 7,
        threads,
        eval_episodes: 0,
        sim,
        ..TrainConfig::default()
    };
    cfg.ppo.num_envs = 4;
    cfg.ppo.num_steps = 32;
    cfg.ppo.seqs_per_minibatch = 4;
    cfg.ppo.update_epochs = 2;
    cfg.sim.episode.max_steps = 40; // some timeouts, so truncation bootstraps are covered
    let mut t = Learner::new(cfg.clone()).unwrap();
    // The bytes `episodes.csv` had before the redesign: header, then one line per episode,
    // without the progress column added later (these runs have no `P` reward: their
    // progress sums are 0, asserted, so the hash pins the same data).
    let mut csv = format!("{}\n", EpisodeRecord::CSV_HEADER_WITHOUT_PROGRESS);
    while !t.finished() {
        for e in t.update().unwrap().episodes {
            assert_eq!(
                e.components[3], 0.0,
                "a run without the P reward has no progress"
            );
            let row = e.csv_row();
            let (without_progress, _) = row.rsplit_once(',').expect("a csv row");
            csv.push_str(without_progress);
            csv.push('\n');
        }
    }
    let weights = fnv(&floats(t.model().params()));
    let episodes = fnv(csv.as_bytes());
    let (name, mode) = (method.name(), method.obs_mode());
    let r = evaluate(t.model(), name, mode, &cfg.sim, 6, 3, false);
    let s = evaluate(t.model(), name, mode, &cfg.sim, 6, 3, true);
    let mut ev = Vec::new();
    for e in r.results.iter().chain(&s.results) {
        ev.extend_from_slice(&e.seed.to_le_bytes());
        ev.extend_from_slice(&e.length.to_le_bytes());
        ev.extend_from_slice(&e.ret.to_le_bytes());
        ev.push(e.outcome as u8);
    }
    (weights, episodes, fnv(&ev))
}

#[test]
fn short_runs_match_their_pinned_hashes() {
    let mut got = Vec::new();
    for scenario in [ScenarioKind::A, ScenarioKind::B] {
        for method in Method::ALL {
            let one = run(method, scenario, 1);
            let two = run(method, scenario, 2);
            assert_eq!(
                one, two,
                "{method} {scenario}: thread count changed the result"
            );
            got.push((format!("{scenario}-{method}"), one));
        }
    }
    got.push((
        "city-re-ppo".into(),
        run(Method::RE_PPO, ScenarioKind::City, 2),
    ));
    for (name, h) in &got {
        eprintln!(
            "(\"{name}\", ({:#018x}, {:#018x}, {:#018x})),",
            h.0, h.1, h.2
        );
    }
    let want: &[(&str, (u64, u64, u64))] = &[
        (
            "a-re-ppo",
            (0x8e863bddf19fb1fb, 0x322edcc44e5344c6, 0x43bda9a30451dcd9),
        ),
        (
            "a-omi-ppo",
            (0x24d19077aa49673e, 0x42aab6a2548fab8b, 0x94022d33a84dc418),
        ),
        (
            "a-drpar-ppo",
            (0x40556de3dd2200ec, 0x4e62c0f1b62f5dbf, 0x0aabc9a5a0ac7a8c),
        ),
        (
            "a-ppo",
            (0x1ce04ffe7d34913a, 0xdd38cf03b5779825, 0xa3be84aebd9c145b),
        ),
        (
            "b-re-ppo",
            (0xf026376d52dda46d, 0x5cc390a13cc8e088, 0xda5dbac228b6a25b),
        ),
        (
            "b-omi-ppo",
            (0x4c1716a89a061453, 0xb0b728ab2dcdd017, 0x9e7d2af3347bd997),
        ),
        (
            "b-drpar-ppo",
            (0x61e3b586fb000667, 0xc2126d11a7d0f259, 0x216efa489c448437),
        ),
        (
            "b-ppo",
            (0x91077ffd94dbcdda, 0xbf60f5d8d34f4c16, 0x0b28ecb6c21db57a),
        ),
        (
            "city-re-ppo",
            (0x04af33f30a5cf789, 0x10b206c74eac02bd, 0x2b92cd9481ff96f6),
        ),
    ];
    assert_eq!(got.len(), want.len());
    for ((name, h), (wname, w)) in got.iter().zip(want) {
        assert_eq!(name, wname);
        assert_eq!(h, w, "{name}: weights/episodes/eval hashes changed");
    }
}

/// Pinned before the worlds-as-types redesign (issue 23, its first commit), so that it
/// keeps these bit-identical too: the attention body in B, a scene file (the committed
/// maze), and free altitude (`b3d`), each at 1 and 2 threads.
#[test]
fn attention_scene_and_space_runs_match_their_pinned_hashes() {
    let maze =
        reppo_sim::Scene::from_toml(include_str!("../../../examples/scenes/maze.toml")).unwrap();
    let cases = [
        (
            "b-re-ppo-attn",
            Method::RE_PPO_ATTN,
            SimConfig::for_scenario(ScenarioKind::B),
        ),
        ("maze-re-ppo", Method::RE_PPO, SimConfig::for_scene(maze)),
        (
            "b3d-re-ppo",
            Method::RE_PPO,
            SimConfig::for_scenario(ScenarioKind::B3d),
        ),
        (
            "b3d-ppo",
            Method::PPO,
            SimConfig::for_scenario(ScenarioKind::B3d),
        ),
        // The envelope before issue 44 (`SpaceConfig::open()`): its hashes are the ones
        // `b3d-ppo` had then, so the old world stays reachable and its training unchanged.
        ("b3d-open-ppo", Method::PPO, {
            let mut sim = SimConfig::for_scenario(ScenarioKind::B3d);
            sim.space = Some(reppo_sim::config::SpaceConfig::open());
            sim
        }),
    ];
    let mut got = Vec::new();
    for (name, method, sim) in cases {
        let one = run_in(method, sim.clone(), 1);
        assert_eq!(
            one,
            run_in(method, sim, 2),
            "{name}: thread count changed the result"
        );
        eprintln!(
            "(\"{name}\", ({:#018x}, {:#018x}, {:#018x})),",
            one.0, one.1, one.2
        );
        got.push((name, one));
    }
    let want: &[(&str, (u64, u64, u64))] = &[
        (
            "b-re-ppo-attn",
            (0xb9877dee043c055b, 0xe8c5873bd1dbb186, 0x6f9df82b4b325fa9),
        ),
        (
            "maze-re-ppo",
            (0x8afba038e85bd74c, 0x3da6c7eda918addb, 0x569ad489a7a7d586),
        ),
        // b3d's default envelope changed (issue 44, the envelope study's `low`): new
        // hashes for these two, 2026-12-25.
        (
            "b3d-re-ppo",
            (0x5f54e3826620de52, 0x108ae831c174d79e, 0xf236917684c6d84a),
        ),
        (
            "b3d-ppo",
            (0xc7de8c5a1d53c3cf, 0xd851df83b455546b, 0x8509e0881e0cfece),
        ),
        (
            "b3d-open-ppo",
            (0x534b3ac532775474, 0x05cb486a2ef4d680, 0x9adb5e9cbad283e6),
        ),
    ];
    assert_eq!(got, want, "weights/episodes/eval hashes changed");
}

/// The final weights of a short run of `method` in B, its PPO settings changed by `set`.
fn short_run_weights(method: Method, set: impl FnOnce(&mut reppo_ppo::PpoConfig)) -> u64 {
    let mut cfg = TrainConfig {
        method,
        total_steps: 3 * 4 * 32,
        seed: 7,
        threads: 1,
        eval_episodes: 0,
        sim: SimConfig::for_scenario(ScenarioKind::B),
        ..TrainConfig::default()
    };
    cfg.ppo.num_envs = 4;
    cfg.ppo.num_steps = 32;
    cfg.ppo.seqs_per_minibatch = 4;
    cfg.ppo.update_epochs = 2;
    set(&mut cfg.ppo);
    let mut t = Learner::new(cfg).unwrap();
    while !t.finished() {
        t.update().unwrap();
    }
    fnv(&floats(t.model().params()))
}

/// A short PPO run with `ent_coef` and an optional schedule.
fn weights_with_entropy(ent: f64, ent_final: Option<f64>) -> u64 {
    short_run_weights(Method::PPO, |p| {
        p.ent_coef = ent;
        p.ent_coef_final = ent_final;
    })
}

#[test]
fn an_entropy_schedule_changes_training_only_when_it_moves() {
    let constant = weights_with_entropy(0.01, None);
    // A schedule that stays at ent_coef is the constant coefficient, bit for bit.
    assert_eq!(weights_with_entropy(0.01, Some(0.01)), constant);
    // One that decays to 0 trains differently (the bonus shapes the updates after the first).
    assert_ne!(weights_with_entropy(0.01, Some(0.0)), constant);
    // Its first update is the constant one's: ent_coef at update 0.
    assert_ne!(weights_with_entropy(0.0, None), constant);
}

/// A short RE-PPO run with the novelty bonus and an optional schedule for it.
fn weights_with_novelty(coef: f64, coef_final: Option<f64>) -> u64 {
    short_run_weights(Method::RE_PPO, |p| {
        p.novelty_coef = coef;
        p.novelty_coef_final = coef_final;
    })
}

#[test]
fn a_novelty_schedule_changes_training_only_when_it_moves() {
    let constant = weights_with_novelty(0.05, None);
    // A schedule that stays at novelty_coef is the constant bonus, bit for bit.
    assert_eq!(weights_with_novelty(0.05, Some(0.05)), constant);
    // One that decays to 0 trains differently (its later rollouts earn less bonus).
    let decayed = weights_with_novelty(0.05, Some(0.0));
    assert_ne!(decayed, constant);
    // And it is not the run without the bonus (its first rollout had the bonus).
    assert_ne!(decayed, weights_with_novelty(0.0, None));
}
