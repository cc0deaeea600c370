//! Every pretrained model's card (`models/<name>/card.json`) holds against its model
//! (issue 25): each row reflies exactly with `reppo eval --model NAME <args> --seed S
//! --episodes N`, and 200 fresh episodes (seed S + 1) of the card's first row, the world
//! the model is for, agree with that row: their Wilson 95% interval meets the row's. (The
//! fresh check is made on the first row only, the world the card is about; a card has up
//! to seven rows, and each extra check is one more chance of a false alarm.)
//! So a card cannot drift from its model, nor a model from its card.

use reppo_run::models::{wilson95, ModelCard, CARD_FILE};
use std::path::{Path, PathBuf};
use std::process::Command;

const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");

fn cards() -> Vec<ModelCard> {
    let dir = Path::new(ROOT).join("models");
    let mut out: Vec<ModelCard> = std::fs::read_dir(&dir)
        .expect("models/ exists")
        .filter_map(|e| e.ok())
        .map(|e| e.path().join(CARD_FILE))
        .filter(|p| p.is_file())
        .map(|p| {
            serde_json::from_str(&std::fs::read_to_string(&p).unwrap())
                .unwrap_or_else(|e| panic!("{}: {e}", p.display()))
        })
        .collect();
    out.sort_by(|a, b| a.name.cmp(&b.name));
    out
}

/// `reppo eval --model NAME ARGS --seed S --episodes N`, run from the repository's root,
/// as its parsed report.
fn eval(name: &str, args: &[String], seed: u64, episodes: usize, out: &Path) -> serde_json::Value {
    let o = Command::new(env!("CARGO_BIN_EXE_reppo"))
        .current_dir(ROOT)
        .args(["eval", "--model", name])
        .args(args)
        .args([
            "--seed",
            &seed.to_string(),
            "--episodes",
            &episodes.to_string(),
        ])
        .arg("--out")
        .arg(out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_str(&std::fs::read_to_string(out).unwrap()).unwrap()
}

#[test]
fn the_repository_ships_the_generalist_and_a_specialist_for_a_b_and_the_city() {
    let names: Vec<String> = cards().into_iter().map(|c| c.name).collect();
    for want in ["a", "b", "city"] {
        assert!(
            names.iter().any(|n| n == want),
            "models/{want} is missing: {names:?}"
        );
    }
}

#[test]
fn every_card_reproduces_exactly_and_fresh_episodes_agree_with_its_interval() {
    let dir = tempfile::tempdir().unwrap();
    for card in cards() {
        for (k, row) in card.evaluations.iter().enumerate() {
            let out: PathBuf = dir.path().join(format!("{}-{k}.json", card.name));
            let r = eval(&card.name, &row.args, row.seed, row.episodes, &out);
            let f = |key: &str| r[key].as_f64().unwrap();
            assert_eq!(
                (f("success_rate"), f("collision_rate"), f("spl")),
                (row.success_rate, row.collision_rate, row.spl),
                "models/{}: `{}` does not reproduce",
                card.name,
                row.world
            );
            // The card's interval is the Wilson interval of its own count.
            let wins = (row.success_rate * row.episodes as f64).round() as usize;
            let want = wilson95(wins, row.episodes);
            assert!(
                (0..2).all(|i| (row.success_wilson95[i] - want[i]).abs() < 1e-9),
                "models/{}: `{}` has interval {:?}, Wilson gives {want:?}",
                card.name,
                row.world,
                row.success_wilson95
            );
        }
        // Fresh episodes agree with the card when their own Wilson interval meets the
        // card's (two intervals of 95% that do not meet differ at about the 0.5% level).
        // Not "the fresh rate inside the card's interval": a second sample's point falls
        // outside the first's 95% interval about one time in six for a correct card (the
        // refreshed `b`: 0.96 on its card, 197 of 200 fresh).
        let first = &card.evaluations[0];
        let out = dir.path().join(format!("{}-fresh.json", card.name));
        let fresh = eval(&card.name, &first.args, first.seed + 1, 200, &out)["success_rate"]
            .as_f64()
            .unwrap();
        let [lo, hi] = first.success_wilson95;
        let [flo, fhi] = wilson95((fresh * 200.0).round() as usize, 200);
        assert!(
            flo <= hi && lo <= fhi,
            "models/{}: 200 fresh episodes in `{}` succeed {fresh} [{flo}, {fhi}], apart from the card's [{lo}, {hi}]",
            card.name,
            first.world
        );
    }
}

#[test]
fn an_unknown_model_is_refused_naming_the_ones_there_are() {
    let o = Command::new(env!("CARGO_BIN_EXE_reppo"))
        .args(["eval", "--model", "no-such-model", "--episodes", "1"])
        .output()
        .unwrap();
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("no-such-model") && e.contains("available") && e.contains("city"),
        "{e}"
    );
}
