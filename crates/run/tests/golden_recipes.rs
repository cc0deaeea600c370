//! Golden hashes of short runs under the built-in recipes (issue 43, item 2): `strong`,
//! `strong-novelty` and their memoryless `-ppo` variants, at 1 and 2 threads. The
//! paper-settings goldens (`crates/ppo/tests/golden_runs.rs`) cover neither the recipes'
//! minibatching (32-step sequences, 8 per minibatch, two gradient shards, a separate
//! critic) nor the novelty bonus, so a change to either shows here. Pinned at 0eefba7
//! (before the learner's round-three refactor) and unchanged by it; `fast` (the fast-recipe
//! search's selection: 8-step sequences, 16 per minibatch, a 64-wide GRU) pinned when it
//! was built in.

use reppo_ppo::{Learner, TrainConfig};
use reppo_run::recipe::Recipe;
use reppo_sim::{ScenarioKind, SimConfig};

/// FNV-1a, 64 bit (as the paper-settings goldens).
fn fnv(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| {
        (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// (weights, training episodes) hashes of two updates of `recipe` in Scenario B.
fn run(recipe: &str, threads: usize) -> (u64, u64) {
    let base = TrainConfig {
        seed: 7,
        threads,
        eval_episodes: 0,
        sim: SimConfig::for_scenario(ScenarioKind::B),
        ..TrainConfig::default()
    };
    let mut cfg = Recipe::load(recipe).unwrap().apply(&base).unwrap();
    cfg.total_steps = (2 * cfg.ppo.num_envs * cfg.ppo.num_steps) as u64;
    cfg.sim.episode.max_steps = 50; // timeouts, so truncation bootstraps are covered
    cfg.validate().unwrap();
    let mut t = Learner::new(cfg).unwrap();
    let mut csv = String::new();
    while !t.finished() {
        for e in t.update().unwrap().episodes {
            csv.push_str(&e.csv_row());
            csv.push('\n');
        }
    }
    assert!(
        !csv.is_empty(),
        "{recipe}: some episodes end in two updates"
    );
    let weights: Vec<u8> = t
        .model()
        .params()
        .iter()
        .flat_map(|x| x.to_le_bytes())
        .collect();
    (fnv(&weights), fnv(csv.as_bytes()))
}

#[test]
fn recipe_runs_match_their_pinned_hashes_at_one_and_two_threads() {
    let mut got = Vec::new();
    for recipe in [
        "strong",
        "strong-novelty",
        "strong-ppo",
        "strong-novelty-ppo",
        "fast",
    ] {
        let one = run(recipe, 1);
        let two = run(recipe, 2);
        assert_eq!(one, two, "{recipe}: 1 and 2 threads differ");
        got.push((recipe.to_string(), one));
    }
    let want: Vec<(String, (u64, u64))> = [
        ("strong", (13716936723069077925, 3369094368190479551)),
        (
            "strong-novelty",
            (10628367881290329631, 16114356864190681086),
        ),
        ("strong-ppo", (2008753859521582602, 1772762046563576133)),
        (
            "strong-novelty-ppo",
            (7393323568567375055, 18395604381055204104),
        ),
        ("fast", (12125714910216717329, 9107190380215147322)),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_string(), v))
    .collect();
    assert_eq!(got, want, "a recipe run's bytes changed");
}
