//! Free altitude from the command line: train, evaluate, render (with side views) and
//! export a `b3d` run; pilots are refused in a space world.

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

#[test]
fn a_b3d_run_trains_evaluates_renders_and_exports() {
    let dir = tempfile::tempdir().unwrap();
    let run = dir.path().join("b3d");
    run_ok(
        reppo()
            .args(["train", "--quiet", "--scenario", "b3d", "--steps", "1024"])
            .args(["--eval-episodes", "3", "--threads", "1", "--out"])
            .arg(&run),
    );
    let cfg = std::fs::read_to_string(run.join("config.toml")).unwrap();
    assert!(
        cfg.contains("scenario = \"b3d\"") && cfg.contains("[sim.space]"),
        "{cfg}"
    );
    let (so, _) = run_ok(reppo().args(["eval", "--episodes", "3", "--run"]).arg(&run));
    assert!(
        // SPL against the 3D planner's L*.
        so.contains("scenario b3d") && so.contains("SPL 0.") && !so.contains("n/a"),
        "{so}"
    );
    let pics = dir.path().join("pics");
    run_ok(
        reppo()
            .args(["render", "--episodes", "1", "--run"])
            .arg(&run)
            .arg("--out")
            .arg(&pics),
    );
    for f in [
        "episode_0.png",
        "episode_0.gif",
        "side_0.png",
        "trace_0.json",
    ] {
        assert!(pics.join(f).exists(), "{f}");
    }
    let trace: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(pics.join("trace_0.json")).unwrap()).unwrap();
    assert!(trace["scene"]["space"]["solids"]
        .as_array()
        .is_some_and(|s| !s.is_empty()));
    assert!(trace["steps"][0]["altitude"].is_array());
    assert_eq!(trace["scene"]["sensor"]["rays"], 45);
    run_ok(
        reppo()
            .args(["export", "--run"])
            .arg(&run)
            .arg("--onnx")
            .arg(dir.path().join("p.onnx")),
    );
    let scene = dir.path().join("scene.png");
    run_ok(
        reppo()
            .args(["env", "render", "--scenario", "city3d", "--out"])
            .arg(&scene),
    );
    assert!(scene.exists() && dir.path().join("scene-side.png").exists());
    // The oracle flies free altitude (the 3D planner) and its evaluation reports SPL, so
    // does the frontier explorer (a layered map); the reactive rule flies the plane only.
    // A hand-written pilot's evaluation in b3d: its eval.json.
    let pilot_eval = |policy: &str| -> serde_json::Value {
        let path = dir.path().join(format!("{policy}.json"));
        let out = reppo()
            .args([
                "eval",
                "--policy",
                policy,
                "--scenario",
                "b3d",
                "--episodes",
                "3",
                "--out",
            ])
            .arg(&path)
            .current_dir(dir.path())
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap()
    };
    let e = pilot_eval("astar-oracle");
    assert_eq!(e["success_rate"].as_f64(), Some(1.0));
    assert!(e["spl"].as_f64().unwrap() > 0.9, "{e}");
    let f = pilot_eval("frontier");
    assert!(f["spl"].as_f64().is_some(), "{f}");
    let out = reppo()
        .args([
            "eval",
            "--policy",
            "reactive",
            "--scenario",
            "b3d",
            "--episodes",
            "2",
        ])
        .current_dir(dir.path())
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("plane only"));
}
