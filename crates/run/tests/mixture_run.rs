//! A run on a mixture of worlds (`reppo train --worlds`): the options resolve it (the
//! flags win over the file, the reward set holds in every world), it trains with a pair
//! of per-world columns in `metrics.csv`, resumes to the same bytes as an unbroken run,
//! and its evaluation reports each world's share.

use reppo_run::{read_metrics, Run, TrainEnd, TrainOptions};
use reppo_sim::RewardSet;
use std::path::{Path, PathBuf};

const MIX: &str = r#"
name = "trio"
[state]
position_scale = 30.0

[[worlds]]
scenario = "b"

[[worlds]]
name = "far"
scenario = "b"
weight = 2
spawn = { min_distance = 25.0 }

[[worlds]]
scenario = "city"
"#;

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("reppo-mix-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn options(mix: &Path) -> TrainOptions {
    TrainOptions {
        worlds: Some(mix.to_path_buf()),
        method: Some("ppo".into()),
        rewards: Some("AS".into()),
        steps: Some(3 * 4 * 64),
        threads: Some(1),
        eval_episodes: Some(12),
        ..Default::default()
    }
}

fn small(mix: &Path) -> reppo_ppo::TrainConfig {
    let mut cfg = options(mix).resolve(None).unwrap();
    cfg.ppo.num_envs = 4;
    cfg.ppo.num_steps = 64;
    cfg.checkpoint_every = 1;
    cfg
}

/// Trains `cfg` into `broken`, stopped after one update and resumed, and checks its files
/// are the unbroken run `whole`'s.
fn stopped_and_resumed_writes_the_same_files(
    cfg: reppo_ppo::TrainConfig,
    whole: &Path,
    broken: &Path,
) {
    let mut run = Run::create(cfg, broken).unwrap();
    assert_eq!(run.train(|_| false).unwrap(), TrainEnd::Stopped);
    drop(run);
    let mut run = Run::resume(broken).unwrap();
    assert_eq!(run.train(|_| true).unwrap(), TrainEnd::Finished);
    run.finish().unwrap();
    for f in [
        "config.toml",
        "episodes.csv",
        "eval.json",
        "checkpoints/latest.safetensors",
    ] {
        assert_eq!(
            std::fs::read(whole.join(f)).unwrap(),
            std::fs::read(broken.join(f)).unwrap(),
            "{f}"
        );
    }
}

#[test]
fn the_options_make_a_run_on_every_world_of_the_file() {
    let dir = tmp("options");
    let mix = dir.join("trio.toml");
    std::fs::write(&mix, MIX).unwrap();
    let cfg = options(&mix).resolve(None).unwrap();
    let worlds = cfg.worlds.as_ref().unwrap();
    assert_eq!(cfg.total_steps, 3 * 4 * 64, "--steps wins over the budget");
    assert_eq!(worlds.entries.len(), 3);
    let set = RewardSet::parse("AS").unwrap();
    assert!(worlds.entries.iter().all(|e| e.sim.reward.set == set));
    assert_eq!(&cfg.sim, worlds.first());
    assert_eq!(reppo_run::run_name(&cfg), "ppo-trio-AS-s1");
    // The config round-trips through config.toml.
    let back = reppo_ppo::TrainConfig::from_toml(&cfg.to_toml()).unwrap();
    assert_eq!(back.to_toml(), cfg.to_toml());
    assert_eq!(back.worlds, cfg.worlds);
    // Not with a scenario.
    let bad = TrainOptions {
        scenario: Some("b".into()),
        ..options(&mix)
    };
    assert_eq!(bad.resolve(None).unwrap_err().field, "worlds");
    let missing = TrainOptions {
        worlds: Some(dir.join("missing.toml")),
        ..Default::default()
    };
    let e = missing.resolve(None).unwrap_err();
    assert_eq!(e.field, "worlds");
    assert!(e.reason.contains("cannot read"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_mixture_run_logs_each_world_resumes_exactly_and_evaluates_each_world() {
    let dir = tmp("run");
    let mix = dir.join("trio.toml");
    std::fs::write(&mix, MIX).unwrap();
    let whole = dir.join("whole");
    let mut run = Run::create(small(&mix), &whole).unwrap();
    assert_eq!(run.train(|_| true).unwrap(), TrainEnd::Finished);
    let eval = run.finish().unwrap().unwrap();
    drop(run);
    let (names, rows) = read_metrics(&whole).unwrap();
    assert!(names.contains(&"worlds/far/success_rate".to_string()));
    assert_eq!(rows.len(), 3);
    assert_eq!(eval.scenario, "trio");
    assert_eq!(eval.worlds.len(), 3);
    assert_eq!(
        eval.worlds.iter().map(|w| w.episodes).sum::<usize>(),
        eval.episodes
    );
    assert!(eval.results.iter().all(|r| r.world.is_some()));
    let report = std::fs::read_to_string(whole.join("report.md")).unwrap();
    assert!(report.contains("| far | b |"), "{report}");

    // Stopped after one update and resumed: the same files.
    let broken = dir.join("broken");
    stopped_and_resumed_writes_the_same_files(small(&mix), &whole, &broken);
    let strip_sps = |p: &Path| -> Vec<String> {
        std::fs::read_to_string(p.join("metrics.csv"))
            .unwrap()
            .lines()
            .map(|l| {
                let mut c: Vec<&str> = l.split(',').collect();
                c[2] = "";
                c.join(",")
            })
            .collect()
    };
    assert_eq!(strip_sps(&whole), strip_sps(&broken));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A mixture whose second world cannot be solved (one largest step, 2.8 m, falls short of
/// any target) beside one a random pilot sometimes solves, with a curriculum.
const CURRICULUM_MIX: &str = r#"
name = "lesson"
[[worlds]]
name = "easy"
scenario = "b"
spawn = { min_distance = 1.0 }
arena = { size = 12.0 }
pillars = { min_count = 0, max_count = 0 }

[[worlds]]
name = "hopeless"
scenario = "b"
episode = { max_steps = 1 }
spawn = { min_distance = 5.0 }
arena = { size = 12.0 }
pillars = { min_count = 0, max_count = 0 }

[curriculum]
floor = 0.5
window = 20
"#;

/// The curriculum by success (`reppo_sim::Curriculum`): the learner's shares follow the
/// documented rule applied to its own training episodes in the order they finished, move
/// towards the world it fails, are logged per world, and a run stopped and resumed draws
/// the same worlds (the same bytes).
#[test]
fn a_curriculum_moves_weight_to_the_world_it_fails_and_resumes_exactly() {
    use reppo_ppo::Learner;
    use reppo_sim::{Curriculum, Outcome};
    let dir = tmp("curriculum");
    let mix = dir.join("lesson.toml");
    std::fs::write(&mix, CURRICULUM_MIX).unwrap();
    let cfg = small(&mix);
    let c = cfg.worlds.as_ref().unwrap().curriculum.unwrap();
    assert_eq!((c.floor, c.window), (0.5, 20));
    let mut learner = Learner::new(cfg.clone()).unwrap();
    assert_eq!(
        learner.world_shares(),
        vec![0.5, 0.5],
        "starts at the fixed shares"
    );
    let mut state = Curriculum::start(2);
    let mut wins = [0usize; 2];
    while !learner.finished() {
        let u = learner.update().unwrap();
        for e in &u.episodes {
            let won = e.outcome == Outcome::Success;
            wins[e.world as usize] += won as usize;
            c.observe(&mut state, e.world as usize, won);
        }
        let w = c.weights(&[1.0, 1.0], &state);
        let shares: Vec<f64> = w.iter().map(|x| x / (w[0] + w[1])).collect();
        assert_eq!(learner.world_shares(), shares);
        assert_eq!(u.metrics.world_weights, shares);
    }
    assert_eq!(wins[1], 0, "the hopeless world is never solved");
    assert!(wins[0] > 0, "the easy one is: {wins:?}");
    let shares = learner.world_shares();
    assert!(
        shares[1] > 0.5,
        "weight moved to the failing world: {shares:?}"
    );
    drop(learner);
    // And the envs draw by those shares: more hopeless episodes than under fixed weights.
    let hopeless = |cfg: reppo_ppo::TrainConfig| {
        let mut l = Learner::new(cfg).unwrap();
        let mut n = 0;
        while !l.finished() {
            n += l
                .update()
                .unwrap()
                .episodes
                .iter()
                .filter(|e| e.world == 1)
                .count();
        }
        n
    };
    let mut fixed = cfg.clone();
    fixed.worlds.as_mut().unwrap().curriculum = None;
    let (with, without) = (hopeless(cfg.clone()), hopeless(fixed));
    assert!(
        with > without,
        "hopeless episodes {with} with the curriculum, {without} without"
    );

    let whole = dir.join("whole");
    let mut run = Run::create(cfg.clone(), &whole).unwrap();
    assert_eq!(run.train(|_| true).unwrap(), TrainEnd::Finished);
    run.finish().unwrap();
    drop(run);
    let (names, rows) = read_metrics(&whole).unwrap();
    let col = names
        .iter()
        .position(|n| n == "worlds/hopeless/weight")
        .unwrap();
    assert_eq!(rows.last().unwrap()[col], shares[1]);
    let broken = dir.join("broken");
    stopped_and_resumed_writes_the_same_files(cfg, &whole, &broken);
    let (_, a) = read_metrics(&whole).unwrap();
    let (_, b) = read_metrics(&broken).unwrap();
    let weights = |rows: &[Vec<f64>]| rows.iter().map(|r| r[col]).collect::<Vec<_>>();
    assert_eq!(weights(&a), weights(&b), "the logged weights");
    std::fs::remove_dir_all(&dir).unwrap();
}
