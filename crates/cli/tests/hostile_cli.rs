//! Issue 9 from the command line: careless or hostile input gets a clear error naming
//! the flag or file, and nothing already written is lost.

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn reppo() -> Command {
    Command::new(env!("CARGO_BIN_EXE_reppo"))
}

fn ok(cmd: &mut Command) -> String {
    let out = cmd.output().expect("reppo runs");
    let so = String::from_utf8_lossy(&out.stdout).to_string();
    let se = String::from_utf8_lossy(&out.stderr).to_string();
    assert!(out.status.success(), "failed: {so}\n{se}");
    so + &se
}

fn err(cmd: &mut Command) -> String {
    let out = cmd.output().expect("reppo runs");
    assert!(
        !out.status.success(),
        "should have failed: {}",
        String::from_utf8_lossy(&out.stdout)
    );
    let e = String::from_utf8_lossy(&out.stderr).to_string();
    assert!(!e.contains("panicked"), "a panic instead of an error: {e}");
    e
}

/// A tiny run: 2 updates of 16 envs x 32 steps.
fn small(dir: &Path, steps: &str) -> Command {
    let cfg = dir.with_extension("toml");
    std::fs::write(
        &cfg,
        "total_steps = 1024\neval_episodes = 3\ncheckpoint_every = 1\n[ppo]\nnum_steps = 32\nupdate_epochs = 1\n",
    )
    .unwrap();
    let mut c = reppo();
    c.args(["train", "--quiet", "--steps", steps, "--config"])
        .arg(&cfg)
        .arg("--out")
        .arg(dir);
    c
}

#[test]
fn regression_outputs_never_replace_what_a_run_needs() {
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("run");
    ok(&mut small(&run, "1024"));
    let ck = run.join("checkpoints/latest.safetensors");
    let before = std::fs::read(&ck).unwrap();
    let own_eval = std::fs::read(run.join("eval.json")).unwrap();
    // --out onto the checkpoint, onto a log, onto a folder.
    for target in [
        "checkpoints/latest.safetensors",
        "metrics.csv",
        "checkpoints",
    ] {
        let e = err(reppo()
            .args(["eval", "--run"])
            .arg(&run)
            .arg("--out")
            .arg(run.join(target)));
        assert!(e.contains("refusing to write"), "{target}: {e}");
    }
    assert_eq!(std::fs::read(&ck).unwrap(), before);
    // The default output of an evaluation in another scenario is not the run's eval.json.
    let out = ok(reppo()
        .args(["eval", "--episodes", "2", "--scenario", "city", "--run"])
        .arg(&run));
    assert!(out.contains("eval/city-s1-n2.json"), "{out}");
    assert_eq!(std::fs::read(run.join("eval.json")).unwrap(), own_eval);
    // A second train into the folder is refused; so is --resume with config flags.
    assert!(err(&mut small(&run, "1024")).contains("already holds a run"));
    let e = err(reppo()
        .args(["train", "--resume"])
        .arg(&run)
        .args(["--eval-episodes", "5"]));
    assert!(e.contains("--eval-episodes"), "{e}");
    // --threads is an execution setting: allowed on resume (the run is finished: no-op).
    ok(reppo()
        .args(["train", "--quiet", "--threads", "1", "--resume"])
        .arg(&run));
}

#[test]
fn regression_flags_out_of_range_are_errors_naming_the_flag() {
    let tmp = tempfile::tempdir().unwrap();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec!["train", "--threads", "100000", "--print-config"],
            "--threads",
        ),
        (vec!["train", "--steps", "0", "--print-config"], "--steps"),
        (
            vec![
                "train",
                "--eval-episodes",
                "4611686018427387904",
                "--print-config",
            ],
            "--eval-episodes",
        ),
        (vec!["env", "bench", "--envs", "100000000"], "--envs"),
        (vec!["env", "bench", "--seconds", "1e300"], "--seconds"),
        (vec!["env", "bench", "--threads", "0"], "--threads"),
        (vec!["reproduce", "--scale", "1e-9", "--out"], "--scale"),
    ];
    for (args, flag) in cases {
        let mut c = reppo();
        c.args(&args);
        if args[0] == "reproduce" {
            c.arg(tmp.path().join("grid"));
        }
        let e = err(&mut c);
        assert!(e.contains(flag), "{args:?}: {e}");
    }
    assert!(
        !tmp.path().join("grid/runs").exists(),
        "a refused grid wrote runs"
    );
    let run = tmp.path().join("r");
    ok(&mut small(&run, "1024"));
    let e = err(reppo()
        .args(["render", "--episodes", "0", "--run"])
        .arg(&run)
        .arg("--out")
        .arg(tmp.path().join("p")));
    assert!(e.contains("--episodes"), "{e}");
}

#[test]
fn regression_the_report_states_the_steps_really_trained() {
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("one");
    ok(&mut small(&run, "1"));
    let report = std::fs::read_to_string(run.join("report.md")).unwrap();
    assert!(
        report.contains("Trained for 512 environment steps") && report.contains("1 requested"),
        "{report}"
    );
}

/// Issue 9, item 10: SIGTERM and Ctrl-C killed at once, losing up to 10 updates. Now the
/// run checkpoints after the current update and exits 130; resuming it ends identical.
#[cfg(unix)]
#[test]
fn regression_sigterm_checkpoints_then_exits_and_the_run_resumes_identically() {
    let tmp = tempfile::tempdir().unwrap();
    let cut = tmp.path().join("cut");
    let cfg = cut.with_extension("toml");
    std::fs::write(
        &cfg,
        "total_steps = 1024\neval_episodes = 3\ncheckpoint_every = 100\n[ppo]\nnum_steps = 32\nupdate_epochs = 1\n",
    )
    .unwrap();
    // checkpoint_every = 100: without the signal handler no checkpoint would follow step 0.
    let whole = tmp.path().join("whole");
    ok(reppo()
        .args(["train", "--quiet", "--steps", "8192", "--config"])
        .arg(&cfg)
        .arg("--out")
        .arg(&whole));
    let mut child = reppo()
        .args(["train", "--quiet", "--steps", "8192", "--config"])
        .arg(&cfg)
        .arg("--out")
        .arg(&cut)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let rows = |p: &Path| std::fs::read_to_string(p).map_or(0, |t| t.lines().count());
    let t0 = Instant::now();
    while rows(&cut.join("metrics.csv")) < 3 && t0.elapsed() < Duration::from_secs(60) {
        std::thread::sleep(Duration::from_millis(2));
    }
    Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap();
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(130), "exits 130 after the signal");
    let done = rows(&cut.join("metrics.csv")) - 1;
    assert!(done < 16, "stopped before the end ({done} updates)");
    ok(reppo().args(["train", "--quiet", "--resume"]).arg(&cut));
    for f in [
        "checkpoints/latest.safetensors",
        "episodes.csv",
        "eval.json",
    ] {
        assert!(
            std::fs::read(whole.join(f)).unwrap() == std::fs::read(cut.join(f)).unwrap(),
            "{f} differs after a SIGTERM and a resume"
        );
    }
}
