//! Integration tests of `reppo train`, `eval` and `render`: run folders, resume after
//! `kill -9`, determinism, bad input.

mod common;

use common::{small, tensors, text};
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn reppo() -> Command {
    Command::new(env!("CARGO_BIN_EXE_reppo"))
}

fn run_ok(cmd: &mut Command) -> String {
    let out = cmd.output().expect("reppo runs");
    let so = String::from_utf8_lossy(&out.stdout).to_string();
    assert!(
        out.status.success(),
        "failed: {so}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    so
}

fn run_err(cmd: &mut Command) -> String {
    let out = cmd.output().expect("reppo runs");
    assert!(
        !out.status.success(),
        "should have failed: {}",
        String::from_utf8_lossy(&out.stdout)
    );
    String::from_utf8_lossy(&out.stderr).to_string()
}

/// Columns of metrics.csv without the wall-clock one (charts/SPS).
fn metrics_without_sps(dir: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(dir.join("metrics.csv")).unwrap();
    let sps = text
        .lines()
        .next()
        .unwrap()
        .split(',')
        .position(|c| c == "charts/SPS")
        .unwrap();
    text.lines()
        .map(|l| {
            l.split(',')
                .enumerate()
                .filter(|(i, _)| *i != sps)
                .map(|(_, c)| c)
                .collect::<Vec<_>>()
                .join(",")
        })
        .collect()
}

#[test]
fn train_writes_a_complete_run_folder_and_eval_and_render_use_it() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run");
    let out = run_ok(&mut small(&dir, &[]));
    assert!(out.contains("success"), "{out}");
    for f in [
        "config.toml",
        "metrics.csv",
        "episodes.csv",
        "curves.png",
        "eval.json",
        "report.md",
        "checkpoints/latest.safetensors",
        "checkpoints/step_000001024.safetensors",
    ] {
        assert!(dir.join(f).exists(), "missing {f}");
    }
    let header = std::fs::read_to_string(dir.join("metrics.csv")).unwrap();
    for col in [
        "losses/policy_loss",
        "losses/value_loss",
        "losses/entropy",
        "losses/approx_kl",
        "losses/clipfrac",
        "losses/explained_variance",
        "charts/SPS",
        "charts/success_rate",
    ] {
        assert!(header.lines().next().unwrap().contains(col), "{col}");
    }
    assert_eq!(header.lines().count(), 4, "header + 3 updates");
    let cfg = std::fs::read_to_string(dir.join("config.toml")).unwrap();
    assert!(
        cfg.contains("total_steps = 1536") && cfg.contains("[sim.sensor]"),
        "the resolved config is saved"
    );

    let evalp = tmp.path().join("e.json");
    run_ok(
        reppo()
            .args(["eval", "--run"])
            .arg(&dir)
            .args([
                "--episodes",
                "7",
                "--seed",
                "9",
                "--scenario",
                "city",
                "--out",
            ])
            .arg(&evalp),
    );
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&evalp).unwrap()).unwrap();
    assert_eq!(v["episodes"], 7);
    assert_eq!(v["scenario"], "city");
    let total: f64 = ["success_rate", "timeout_rate", "collision_rate"]
        .iter()
        .map(|k| v[k].as_f64().unwrap())
        .sum();
    assert!((total - 1.0).abs() < 1e-9);
    for k in ["mean_return", "mean_length"] {
        assert!(v[k].is_number());
    }

    let pics = tmp.path().join("pics");
    run_ok(
        reppo()
            .args(["render", "--run"])
            .arg(&dir)
            .args(["--episodes", "2", "--out"])
            .arg(&pics),
    );
    for f in [
        "episode_0.png",
        "episode_1.gif",
        "figure.png",
        "trace_0.json",
    ] {
        assert!(pics.join(f).exists(), "missing {f}");
    }
}

#[test]
fn same_seed_gives_identical_metrics_and_weights_for_any_thread_count() {
    let tmp = tempfile::tempdir().unwrap();
    let a = tmp.path().join("a");
    let b = tmp.path().join("b");
    run_ok(&mut small(&a, &["--threads", "1", "--eval-episodes", "0"]));
    run_ok(&mut small(&b, &["--threads", "2", "--eval-episodes", "0"]));
    assert_eq!(metrics_without_sps(&a), metrics_without_sps(&b));
    assert!(
        text(&a.join("episodes.csv")) == text(&b.join("episodes.csv")),
        "episodes.csv differs"
    );
    let (ta, tb) = (
        tensors(&a.join("checkpoints/latest.safetensors")),
        tensors(&b.join("checkpoints/latest.safetensors")),
    );
    assert!(
        ta.len() > 30 && ta == tb,
        "weights or optimiser state differ"
    );
}

/// Issue 8: checkpoints of identical runs differed in bytes (metadata in hash order),
/// so `sha256sum` could not confirm a rerun. Same seed, same thread count: same files.
#[test]
fn regression_identical_runs_write_byte_identical_files() {
    let tmp = tempfile::tempdir().unwrap();
    let a = tmp.path().join("a");
    let b = tmp.path().join("b");
    run_ok(&mut small(&a, &["--threads", "2"]));
    run_ok(&mut small(&b, &["--threads", "1"]));
    for f in [
        "checkpoints/latest.safetensors",
        "checkpoints/step_000001024.safetensors",
        "episodes.csv",
        "eval.json",
        "report.md",
    ] {
        assert!(
            std::fs::read(a.join(f)).unwrap() == std::fs::read(b.join(f)).unwrap(),
            "{f} differs between two runs of one config"
        );
    }
}

#[test]
fn killed_and_resumed_run_ends_identical_to_uninterrupted() {
    let tmp = tempfile::tempdir().unwrap();
    let whole = tmp.path().join("whole");
    let args = ["--eval-episodes", "0", "--steps", "4096"]; // 8 updates
    run_ok(&mut small(&whole, &args));

    let cut = tmp.path().join("cut");
    let mut child = small(&cut, &args)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // Kill -9 as soon as the first update is logged (mid-run).
    let t0 = Instant::now();
    let rows = |p: &Path| std::fs::read_to_string(p).map_or(0, |t| t.lines().count());
    while rows(&cut.join("metrics.csv")) < 2 && t0.elapsed() < Duration::from_secs(60) {
        std::thread::sleep(Duration::from_millis(2));
    }
    let _ = child.kill(); // SIGKILL
    let _ = child.wait();
    let rows_at_kill = text(&cut.join("metrics.csv")).lines().count();
    assert!(
        rows_at_kill < 9,
        "the run must be killed before it finished ({rows_at_kill} rows)"
    );
    run_ok(reppo().args(["train", "--quiet", "--resume"]).arg(&cut));
    assert_eq!(metrics_without_sps(&whole), metrics_without_sps(&cut));
    assert!(
        text(&whole.join("episodes.csv")) == text(&cut.join("episodes.csv")),
        "episodes.csv differs"
    );
    assert!(
        std::fs::read(whole.join("checkpoints/latest.safetensors")).unwrap()
            == std::fs::read(cut.join("checkpoints/latest.safetensors")).unwrap(),
        "the checkpoint differs after resume"
    );
}

#[test]
fn bad_input_is_a_clear_error_and_overwrites_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run");
    run_ok(&mut small(&dir, &["--eval-episodes", "0"]));
    let before = std::fs::read(dir.join("metrics.csv")).unwrap();
    // A second run into the same folder is refused.
    let err = run_err(&mut small(&dir, &[]));
    assert!(err.contains("already holds a run"), "{err}");
    assert_eq!(std::fs::read(dir.join("metrics.csv")).unwrap(), before);
    // Unknown and invalid fields.
    let cfg = tmp.path().join("bad.toml");
    std::fs::write(&cfg, "[ppo]\nlearning_rat = 1.0\n").unwrap();
    let err = run_err(reppo().args(["train", "--config"]).arg(&cfg));
    assert!(
        err.contains("learning_rat") && err.contains("bad.toml"),
        "{err}"
    );
    std::fs::write(&cfg, "[ppo]\ngamma = 2.0\n").unwrap();
    let err = run_err(reppo().args(["train", "--config"]).arg(&cfg));
    assert!(err.contains("ppo.gamma"), "{err}");
    let err = run_err(reppo().args(["train", "--method", "sac"]));
    assert!(err.contains("sac"), "{err}");
    // Missing run folder, missing / truncated / foreign checkpoints.
    let err = run_err(reppo().args(["eval", "--run", "/nonexistent/run"]));
    assert!(err.contains("/nonexistent/run"), "{err}");
    let ck = dir.join("checkpoints/latest.safetensors");
    let bytes = std::fs::read(&ck).unwrap();
    let broken = tmp.path().join("broken.safetensors");
    std::fs::write(&broken, &bytes[..bytes.len() / 3]).unwrap();
    let err = run_err(
        reppo()
            .args(["eval", "--run"])
            .arg(&dir)
            .arg("--checkpoint")
            .arg(&broken),
    );
    assert!(
        err.contains("broken.safetensors") && err.contains("corrupt"),
        "{err}"
    );
    let err = run_err(
        reppo()
            .args(["eval", "--run"])
            .arg(&dir)
            .args(["--checkpoint", "/nonexistent/c.safetensors"]),
    );
    assert!(err.contains("/nonexistent/c.safetensors"), "{err}");
    std::fs::write(&broken, b"not a checkpoint at all").unwrap();
    let err = run_err(
        reppo()
            .args(["render", "--run"])
            .arg(&dir)
            .arg("--checkpoint")
            .arg(&broken)
            .args(["--out"])
            .arg(tmp.path().join("p")),
    );
    assert!(err.contains("broken.safetensors"), "{err}");
    let err = run_err(reppo().args(["train", "--resume", "/nonexistent/run"]));
    assert!(err.contains("/nonexistent/run"), "{err}");
    assert_eq!(
        std::fs::read(&ck).unwrap(),
        bytes,
        "nothing was overwritten"
    );
}

#[test]
fn default_budget_is_the_papers_for_the_scenario() {
    let budget = |args: &[&str]| -> String {
        let out = run_ok(reppo().args(["train", "--print-config"]).args(args));
        out.lines()
            .find(|l| l.starts_with("total_steps"))
            .unwrap_or_else(|| panic!("no total_steps in:\n{out}"))
            .to_string()
    };
    // No scenario: the one default of every front end, Scenario B (`reppo_run::world`).
    assert_eq!(budget(&[]), "total_steps = 300000");
    assert_eq!(budget(&["--scenario", "a"]), "total_steps = 200000");
    assert_eq!(budget(&["--scenario", "b"]), "total_steps = 300000");
    assert_eq!(budget(&["--scenario", "city"]), "total_steps = 300000");
    assert_eq!(
        budget(&["--scenario", "b", "--steps", "4096"]),
        "total_steps = 4096"
    );
}

/// Regression (issue 20.2): a config file's `total_steps = 0` (or an `eval_episodes` out of
/// range) was refused as "invalid --steps 0", naming a flag the user never wrote. A value
/// from the file names the key and the file; the same value from a flag names the flag.
#[test]
fn config_file_values_were_blamed_on_flags_the_user_never_wrote() {
    let dir = tempfile::tempdir().unwrap();
    let toml = run_ok(reppo().args(["train", "--scenario", "a", "--print-config"]));
    for (key, bad) in [("total_steps", "0"), ("eval_episodes", "1000000")] {
        let edited: String = toml
            .lines()
            .map(|l| {
                if l.starts_with(&format!("{key} = ")) {
                    format!("{key} = {bad}")
                } else {
                    l.to_string()
                }
            })
            .collect::<Vec<_>>()
            .join("\n");
        assert_ne!(edited, toml.trim_end(), "{key} is in the printed config");
        let p = dir.path().join(format!("{key}.toml"));
        std::fs::write(&p, edited).unwrap();
        let err = run_err(
            reppo()
                .args(["train", "--config"])
                .arg(&p)
                .arg("--out")
                .arg(dir.path().join("r")),
        );
        assert!(err.contains(&format!("`{key}`")), "{key}: {err}");
        assert!(err.contains(&p.display().to_string()), "{key}: {err}");
        assert!(!err.contains("--"), "{key}: a flag named in {err}");
    }
    let err = run_err(reppo().args(["train", "--scenario", "a", "--steps", "0"]));
    assert!(err.contains("invalid --steps 0"), "{err}");
}

/// Every file under `dir` with its bytes and modification time.
fn snapshot_files(dir: &Path) -> Vec<(std::path::PathBuf, Vec<u8>, std::time::SystemTime)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let e = e.unwrap();
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else {
                let modified = e.metadata().unwrap().modified().unwrap();
                out.push((p.clone(), std::fs::read(&p).unwrap(), modified));
            }
        }
    }
    out.sort_by(|a, b| a.0.cmp(&b.0));
    out
}

/// Regression (issue 20.3): after `kill -9` during a checkpoint write, `--resume`
/// finished correctly but left `checkpoints/.latest.safetensors.*.tmp` behind; and
/// `--resume` of a finished run rewrote `tb/events...`. The run's own stale temporaries
/// are removed (nothing else), and a finished run is left byte for byte alone.
#[test]
fn resume_left_stale_temp_files_and_rewrote_a_finished_run() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run");
    let mut child = small(&dir, &["--steps", "4096"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    let rows = |p: &Path| std::fs::read_to_string(p).map_or(0, |t| t.lines().count());
    while rows(&dir.join("metrics.csv")) < 2 && t0.elapsed() < Duration::from_secs(60) {
        std::thread::sleep(Duration::from_millis(2));
    }
    let _ = child.kill();
    let _ = child.wait();
    // What a kill during write_atomic leaves: the temporary of a run file, beside a
    // user's file that only looks like one.
    let stale = [
        dir.join("checkpoints/.latest.safetensors.Ab3xYz.tmp"),
        dir.join("checkpoints/.step_000001024.safetensors.Qq1Ww2.tmp"),
        dir.join(".metrics.csv.k9Lm0p.tmp"),
        dir.join("tb/.events.out.tfevents.0.reppo.zZ9aA1.tmp"),
    ];
    for p in &stale {
        std::fs::write(p, b"half a file").unwrap();
    }
    let users = dir.join(".my-notes.txt.abc.tmp");
    std::fs::write(&users, b"mine").unwrap();
    run_ok(reppo().args(["train", "--quiet", "--resume"]).arg(&dir));
    for p in &stale {
        assert!(!p.exists(), "{} was left behind", p.display());
    }
    assert!(users.exists(), "a file that is not the run's was removed");
    assert!(dir.join("report.md").exists());

    let before = snapshot_files(&dir);
    std::thread::sleep(Duration::from_millis(20));
    let out = reppo()
        .args(["train", "--quiet", "--resume"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("already finished"), "{err}");
    let after = snapshot_files(&dir);
    assert_eq!(before.len(), after.len());
    for (b, a) in before.iter().zip(&after) {
        assert_eq!(b.0, a.0);
        assert!(b.1 == a.1, "{} changed", b.0.display());
        assert_eq!(b.2, a.2, "{} was rewritten", b.0.display());
    }
}

/// Issue 21: `reppo train --recipe NAME` writes a normal run folder whose config is the
/// recipe over the scenario's defaults, with the flags over both; `--print-config` shows
/// it whole; an unknown recipe names the flag and the recipes there are.
#[test]
fn a_recipe_run_writes_a_normal_run_folder() {
    let tmp = tempfile::tempdir().unwrap();
    let printed = run_ok(reppo().args([
        "train",
        "--recipe",
        "sb3",
        "--scenario",
        "b",
        "--steps",
        "4096",
        "--print-config",
    ]));
    for line in [
        "gamma = 0.99",
        "seq_len = 1",
        "hidden = []",
        "adam_eps = 0.00001",
        "total_steps = 4096",
    ] {
        assert!(printed.contains(line), "{line} in\n{printed}");
    }
    let dir = tmp.path().join("run");
    run_ok(
        reppo()
            .args([
                "train",
                "--quiet",
                "--recipe",
                "sb3",
                "--scenario",
                "b",
                "--steps",
                "4096",
                "--eval-episodes",
                "3",
                "--out",
            ])
            .arg(&dir),
    );
    assert_run_folder(&dir, "sb3");
    assert_eq!(
        text(&dir.join("config.toml")),
        printed.replace("eval_episodes = 100", "eval_episodes = 3")
    );
    let err = run_err(reppo().args(["train", "--recipe", "strongest", "--print-config"]));
    assert!(err.contains("--recipe") && err.contains("sb3"), "{err}");
}

#[test]
fn every_builtin_recipe_trains_a_tiny_run() {
    // The searched recipes (docs/results/SEARCH.md) and the others, each as a new user
    // would run it: a normal run folder with the recipe's method and settings.
    let tmp = tempfile::tempdir().unwrap();
    for (name, body) in reppo_run::BUILTIN_RECIPES {
        let dir = tmp.path().join(name);
        run_ok(
            reppo()
                .args(["train", "--quiet", "--recipe", name, "--scenario", "b"])
                .args(["--steps", "4096", "--eval-episodes", "2", "--out"])
                .arg(&dir),
        );
        assert_run_folder(&dir, name);
        let cfg = text(&dir.join("config.toml"));
        if let Some(line) = body.lines().find(|l| l.starts_with("method = ")) {
            assert!(cfg.contains(line), "{name}: {line} not in\n{cfg}");
        }
        assert!(cfg.contains("total_steps = 4096"), "{name}: the flag wins");
    }
}

/// The files every finished run folder holds.
fn assert_run_folder(dir: &Path, what: &str) {
    for f in [
        "config.toml",
        "metrics.csv",
        "eval.json",
        "checkpoints/latest.safetensors",
    ] {
        assert!(dir.join(f).exists(), "{what}: missing {f}");
    }
}

#[test]
fn init_from_fine_tunes_a_run_in_another_world_and_a_wrong_one_is_refused() {
    // A pilot trained in B, then trained on in the City from its weights (the same
    // sensor, so the same widths): a normal run folder whose config says where the
    // weights came from.
    let tmp = tempfile::tempdir().unwrap();
    let src = tmp.path().join("b");
    let tiny = [
        "--quiet",
        "--method",
        "ppo",
        "--steps",
        "2048",
        "--eval-episodes",
        "2",
    ];
    run_ok(
        reppo()
            .args(["train", "--scenario", "b"])
            .args(tiny)
            .arg("--out")
            .arg(&src),
    );
    let dst = tmp.path().join("city");
    run_ok(
        reppo()
            .args(["train", "--scenario", "city"])
            .args(tiny)
            .arg("--init-from")
            .arg(&src)
            .arg("--out")
            .arg(&dst),
    );
    assert_run_folder(&dst, "init-from");
    let cfg = text(&dst.join("config.toml"));
    assert!(
        cfg.contains(&format!("init_from = {:?}", src.display().to_string())),
        "{cfg}"
    );
    // Another method's network: refused, naming the option, nothing written.
    let bad = tmp.path().join("bad");
    let err = run_err(
        reppo()
            .args(["train", "--scenario", "b", "--method", "re-ppo"])
            .args(&tiny[3..])
            .arg("--init-from")
            .arg(&src)
            .arg("--out")
            .arg(&bad),
    );
    assert!(err.contains("init_from") && err.contains("method"), "{err}");
    assert!(!bad.exists());
    let err = run_err(
        reppo()
            .arg("train")
            .arg("--resume")
            .arg(&dst)
            .arg("--init-from")
            .arg(&src),
    );
    assert!(err.contains("--init-from"), "{err}");
}
