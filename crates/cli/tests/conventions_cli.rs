//! Issue 41, items 4 and 5: help that lists what exists, a generator's numbers printed,
//! and inputs refused (or resolved and said) instead of silently accepted.

use std::process::Command;

fn reppo() -> Command {
    Command::new(env!("CARGO_BIN_EXE_reppo"))
}

fn run_ok(cmd: &mut Command) -> (String, String) {
    let out = cmd.output().expect("reppo runs");
    let (so, se) = (
        String::from_utf8_lossy(&out.stdout).to_string(),
        String::from_utf8_lossy(&out.stderr).to_string(),
    );
    assert!(out.status.success(), "failed: {so}\n{se}");
    (so, se)
}

fn run_err(cmd: &mut Command) -> String {
    let out = cmd.output().expect("reppo runs");
    assert!(!out.status.success(), "should have failed");
    String::from_utf8_lossy(&out.stderr).to_string()
}

/// `--scenario`'s help had listed 5 of the 10 worlds, `--recipe` 2 of the 6 built-in
/// recipes, `--rewards` no progress set and `--method` no `re-ppo-attn`: now each list is
/// the registry's, so every name in it appears (checked against the registries' own
/// listings, `reppo env worlds` and the learner's method names).
#[test]
fn help_lists_every_registered_world_method_recipe_and_pilot() {
    let (train, _) = run_ok(reppo().args(["train", "--help"]));
    let (worlds, _) = run_ok(reppo().args(["env", "worlds"]));
    let names: Vec<&str> = worlds
        .lines()
        .filter_map(|l| l.split_whitespace().next())
        .collect();
    assert_eq!(names.len(), 10, "{worlds}");
    let flat = train.split_whitespace().collect::<Vec<_>>().join(" ");
    for w in &names {
        assert!(
            flat.contains(&format!(" {w},")) || flat.contains(&format!(" {w} ")),
            "--scenario's help lacks {w}: {flat}"
        );
    }
    for m in ["re-ppo", "omi-ppo", "drpar-ppo", "ppo", "re-ppo-attn"] {
        assert!(flat.contains(m), "--method's help lacks {m}");
    }
    for r in [
        "paper",
        "sb3",
        "strong",
        "strong-ppo",
        "strong-novelty",
        "strong-novelty-ppo",
    ] {
        assert!(flat.contains(&format!("{r},")) || flat.contains(&format!("{r} ")));
    }
    assert!(
        flat.contains("P (progress)") && flat.contains("ASNP"),
        "{flat}"
    );
    let (eval, _) = run_ok(reppo().args(["eval", "--help"]));
    let (models, _) = run_ok(reppo().args(["models"]));
    for p in ["astar-oracle", "reactive"] {
        assert!(eval.contains(p), "eval --help lacks {p}");
        assert!(
            models.contains(p),
            "`reppo models` lacks the pilot {p}: {models}"
        );
    }
    let (env_help, _) = run_ok(reppo().args(["env", "config", "--help"]));
    assert!(
        env_help.contains("blocks") && env_help.contains("maze"),
        "{env_help}"
    );
}

/// `reppo env config --scenario maze` printed no `[world]` table, so the generator's
/// numbers could only be found in docs/SCENES.md; now each is printed at its default with
/// its meaning and range, and the printed config reads back as the same world.
#[test]
fn env_config_prints_a_generators_world_table_with_defaults_and_ranges() {
    for (world, key) in [
        ("maze", "cell = 8.0"),
        ("forest", "="),
        ("clutter", "="),
        ("blocks", "="),
    ] {
        let (toml, _) = run_ok(reppo().args(["env", "config", "--scenario", world]));
        let table = toml
            .split("\n[world]\n")
            .nth(1)
            .unwrap_or_else(|| panic!("{world}: no [world] table:\n{toml}"));
        assert!(table.contains(key), "{world}: {table}");
        assert!(table.contains(" to "), "{world}: no range: {table}");
        // The printed config is a valid config of the same world.
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("w.toml");
        std::fs::write(&path, &toml).unwrap();
        let (again, _) = run_ok(reppo().args(["env", "config", "--scenario", world]));
        assert_eq!(again, toml);
        run_ok(
            reppo()
                .args(["env", "render", "--config"])
                .arg(&path)
                .arg("--out")
                .arg(dir.path().join("w.png")),
        );
    }
    let (b, _) = run_ok(reppo().args(["env", "config", "--scenario", "b"]));
    assert!(!b.contains("[world]"), "B has no generator numbers: {b}");
}

/// `--noise dropout=0.1,dropout=0.2` was accepted with the last value winning unsaid; a
/// key given twice is refused, naming it and what the user wrote.
#[test]
fn noise_refuses_a_repeated_key_naming_it() {
    let err = run_err(reppo().args([
        "eval",
        "--policy",
        "reactive",
        "--episodes",
        "2",
        "--noise",
        "dropout=0.1,dropout=0.2",
    ]));
    assert!(err.contains("`dropout` is given twice"), "{err}");
    assert!(err.contains("dropout=0.1,dropout=0.2"), "{err}");
}

/// `--recipe strong --method ppo` trained PPO with the recurrent recipe's minibatching
/// (`seq_len = 32`) and the method's default network; now it trains under `strong-ppo`
/// and the printed config says so. A recipe file whose network cannot stand for the
/// method is refused naming both.
#[test]
fn recipe_with_a_method_of_another_kind_is_resolved_and_said_or_refused() {
    let (out, _) = run_ok(reppo().args([
        "train",
        "--recipe",
        "strong",
        "--method",
        "ppo",
        "--print-config",
    ]));
    assert!(
        out.starts_with("# recipe `strong` with method ppo: trained under `strong-ppo`"),
        "{out}"
    );
    let (variant, _) = run_ok(reppo().args(["train", "--recipe", "strong-ppo", "--print-config"]));
    let body = |s: &str| {
        s.lines()
            .filter(|l| {
                !l.starts_with('#') && !l.starts_with("method") && !l.starts_with("obs_mode")
            })
            .collect::<Vec<_>>()
            .join("\n")
    };
    assert_eq!(body(&out), body(&variant));
    assert!(out.contains("seq_len = 1\n"), "{out}");
    let recipe = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../recipes/aids/strong-novelty.toml"
    );
    let err = run_err(reppo().args([
        "train",
        "--recipe",
        recipe,
        "--method",
        "ppo",
        "--print-config",
    ]));
    assert!(
        err.contains("--recipe") && err.contains("method ppo"),
        "{err}"
    );
}
