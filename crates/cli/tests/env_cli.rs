//! Integration tests of `reppo env ...`: each subcommand as a user runs it.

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

/// Issue 24's one default reached `reppo env config` too late: without `--scenario` it
/// printed Scenario A while every other front end defaults to B.
#[test]
fn regression_env_config_defaults_to_scenario_b_and_env_worlds_lists_every_world() {
    let (toml, _) = run_ok(reppo().args(["env", "config"]));
    assert!(toml.contains("scenario = \"b\""), "{toml}");
    let (list, _) = run_ok(reppo().args(["env", "worlds"]));
    let names: Vec<&str> = list
        .lines()
        .filter_map(|l| l.split_whitespace().next())
        .collect();
    assert_eq!(
        names,
        ["a", "b", "city", "scene", "b3d", "city3d", "maze", "forest", "clutter", "blocks"],
        "{list}"
    );
}

#[test]
fn env_config_prints_a_complete_config_that_loads_back() {
    let dir = tempfile::tempdir().unwrap();
    let (toml, _) = run_ok(reppo().args(["env", "config", "--scenario", "b"]));
    assert!(
        toml.contains("scenario = \"b\"")
            && toml.contains("[sensor]")
            && toml.contains("rays = 15")
    );
    let p = dir.path().join("b.toml");
    std::fs::write(&p, &toml).unwrap();
    let out = dir.path().join("s.png");
    run_ok(
        reppo()
            .args(["env", "render", "--config"])
            .arg(&p)
            .arg("--out")
            .arg(&out),
    );
    assert!(std::fs::metadata(&out).unwrap().len() > 1000);
}

#[test]
fn env_render_writes_a_png_for_each_scenario() {
    let dir = tempfile::tempdir().unwrap();
    for s in ["a", "b", "city"] {
        let out = dir.path().join(format!("{s}.png"));
        run_ok(
            reppo()
                .args(["env", "render", "--scenario", s, "--seed", "3", "--out"])
                .arg(&out),
        );
        let bytes = std::fs::read(&out).unwrap();
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    }
}

#[test]
fn env_trace_writes_the_documented_schema() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("t.json");
    run_ok(
        reppo()
            .args([
                "env",
                "trace",
                "--scenario",
                "b",
                "--seed",
                "5",
                "--policy",
                "random",
                "--out",
            ])
            .arg(&out),
    );
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&out).unwrap()).unwrap();
    assert_eq!(v["schema"], "reppo-trace/1");
    let scene = &v["scene"];
    assert!(scene["obstacles"].as_array().unwrap().len() >= 4);
    assert_eq!(scene["obstacles"][0]["kind"], "box");
    assert!(scene["obstacles"][0]["yaw"].is_number());
    assert_eq!(scene["sensor"]["rays"], 15);
    assert_eq!(scene["uav_radius"], 0.3);
    let steps = v["steps"].as_array().unwrap();
    assert!(!steps.is_empty());
    for s in steps {
        assert_eq!(s["rays"].as_array().unwrap().len(), 60);
        assert!(s["components"]["avoidance"].is_number());
        assert!(s["pose"]["pos"]["x"].is_number());
    }
    let last = steps.last().unwrap();
    assert_ne!(last["outcome"], "running");
    assert_eq!(
        v["summary"]["length"].as_u64().unwrap() as usize,
        steps.len()
    );
    // Same seed, same trace.
    let out2 = dir.path().join("t2.json");
    run_ok(
        reppo()
            .args(["env", "trace", "--scenario", "b", "--seed", "5", "--out"])
            .arg(&out2),
    );
    assert_eq!(std::fs::read(&out).unwrap(), std::fs::read(&out2).unwrap());
}

#[test]
fn env_bench_json_has_the_documented_keys() {
    let (so, _) = run_ok(reppo().args([
        "env",
        "bench",
        "--scenario",
        "b",
        "--envs",
        "8",
        "--threads",
        "2",
        "--seconds",
        "0.2",
        "--json",
    ]));
    let v: serde_json::Value = serde_json::from_str(so.trim()).unwrap();
    assert!(v["steps_per_second"].as_f64().unwrap() > 0.0);
    assert_eq!(v["envs"], 8);
    assert_eq!(v["threads"], 2);
    assert_eq!(v["scenario"], "b");
}

/// `env bench --config`: a config's world is measured (here the maze generator with the
/// map observation), and a bad `[map]` is refused naming its field and file.
#[test]
fn env_bench_measures_a_config_s_world_and_names_its_bad_fields() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("map.toml");
    std::fs::write(&p, "scenario = \"maze\"\n[map]\nwindow = 7\n").unwrap();
    let (so, _) = run_ok(
        reppo()
            .args([
                "env",
                "bench",
                "--seconds",
                "0.1",
                "--envs",
                "4",
                "--json",
                "--config",
            ])
            .arg(&p),
    );
    let v: serde_json::Value = serde_json::from_str(so.trim()).unwrap();
    assert_eq!(v["scenario"], "maze");
    assert!(v["steps_per_second"].as_f64().unwrap() > 0.0);
    // Without a config or a scenario it is still Scenario B.
    let (so, _) =
        run_ok(reppo().args(["env", "bench", "--seconds", "0.05", "--envs", "2", "--json"]));
    let v: serde_json::Value = serde_json::from_str(so.trim()).unwrap();
    assert_eq!(v["scenario"], "b");
    std::fs::write(&p, "scenario = \"maze\"\n[map]\nwindow = 8\n").unwrap();
    let err = run_err(reppo().args(["env", "bench", "--config"]).arg(&p));
    assert!(
        err.contains("map.window") && err.contains("map.toml"),
        "{err}"
    );
}

#[test]
fn bad_input_is_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let err = run_err(reppo().args(["env", "render", "--scenario", "q"]));
    assert!(err.contains("scenario") && err.contains("q"), "{err}");
    let p = dir.path().join("bad.toml");
    std::fs::write(&p, "[sensor]\nrays = 0\n").unwrap();
    let err = run_err(reppo().args(["env", "render", "--config"]).arg(&p));
    assert!(
        err.contains("sensor.rays") && err.contains("bad.toml"),
        "{err}"
    );
    std::fs::write(&p, "[sensor]\nrayz = 3\n").unwrap();
    let err = run_err(reppo().args(["env", "render", "--config"]).arg(&p));
    assert!(err.contains("rayz"), "{err}");
    let err = run_err(reppo().args(["env", "render", "--config", "/nonexistent/x.toml"]));
    assert!(err.contains("/nonexistent/x.toml"), "{err}");
    let err = run_err(reppo().args(["env", "render", "--out", "/nonexistent/dir/x.png"]));
    assert!(err.contains("/nonexistent/dir"), "{err}");
    let err = run_err(reppo().args(["env", "bench", "--envs", "0"]));
    assert!(err.contains("--envs"), "{err}");
}

/// Regression (issue 20.1): `reppo env trace --scenario b3d` panicked, because the random
/// policy drew two action components and the space step asserts three. Every `env`
/// subcommand now runs in every world, the scene worlds included.
#[test]
fn env_trace_b3d_panicked_every_env_subcommand_works_in_every_world() {
    let dir = tempfile::tempdir().unwrap();
    let scene = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/scenes/maze.toml"
    );
    let worlds: Vec<(&str, Vec<&str>)> = vec![
        ("a", vec!["--scenario", "a"]),
        ("b", vec!["--scenario", "b"]),
        ("city", vec!["--scenario", "city"]),
        ("b3d", vec!["--scenario", "b3d"]),
        ("city3d", vec!["--scenario", "city3d"]),
        ("maze", vec!["--scenario", "maze"]),
        ("forest", vec!["--scenario", "forest"]),
        ("clutter", vec!["--scenario", "clutter"]),
        ("blocks", vec!["--scenario", "blocks"]),
        ("scene", vec!["--scene", scene]),
    ];
    for (name, world) in &worlds {
        if world[0] == "--scenario" {
            let (toml, _) = run_ok(reppo().args(["env", "config"]).args(world));
            assert!(
                toml.contains(&format!("scenario = \"{name}\"")),
                "{name}: {toml}"
            );
        }
        let png = dir.path().join(format!("{name}.png"));
        run_ok(
            reppo()
                .args(["env", "render"])
                .args(world)
                .arg("--out")
                .arg(&png),
        );
        assert_eq!(&std::fs::read(&png).unwrap()[..4], b"\x89PNG", "{name}");
        let trace = dir.path().join(format!("{name}.json"));
        run_ok(
            reppo()
                .args(["env", "trace", "--seed", "2"])
                .args(world)
                .arg("--out")
                .arg(&trace),
        );
        let t: serde_json::Value = serde_json::from_slice(&std::fs::read(&trace).unwrap()).unwrap();
        assert!(
            !t["steps"].as_array().unwrap().is_empty(),
            "{name}: a trace with no steps"
        );
        let (json, _) = run_ok(
            reppo()
                .args(["env", "bench", "--json", "--seconds", "0.05", "--envs", "4"])
                .args(world),
        );
        let v: serde_json::Value = serde_json::from_str(json.trim()).unwrap();
        assert!(
            v["steps_per_second"].as_f64().unwrap() > 0.0,
            "{name}: {json}"
        );
    }
}

/// Issue 25: `reppo eval --noise` flies the same held-out episodes under noise and wind,
/// records them in the report and names a bad key; without it the report has no `noise`.
#[test]
fn eval_under_noise_records_it_and_names_a_bad_key() {
    let dir = tempfile::tempdir().unwrap();
    let plain = dir.path().join("plain.json");
    run_ok(
        reppo()
            .args([
                "eval",
                "--policy",
                "reactive",
                "--scenario",
                "b",
                "--episodes",
                "5",
            ])
            .arg("--out")
            .arg(&plain),
    );
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&plain).unwrap()).unwrap();
    assert!(v.get("noise").is_none(), "{v}");
    let noisy = dir.path().join("noisy.json");
    run_ok(
        reppo()
            .args([
                "eval",
                "--policy",
                "reactive",
                "--scenario",
                "b",
                "--episodes",
                "5",
            ])
            .args(["--noise", "dropout=1,wind=0.5"])
            .arg("--out")
            .arg(&noisy),
    );
    let w: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&noisy).unwrap()).unwrap();
    assert_eq!(w["noise"]["dropout"], 1.0);
    assert_eq!(w["noise"]["wind"], 0.5);
    assert_ne!(
        v["results"], w["results"],
        "a blind rule flies other episodes"
    );
    for (flag, says) in [
        ("gust=1", "noise.gust"),
        ("dropout=2", "noise.dropout"),
        ("dropout", "KEY=VALUE"),
        ("wind=fast", "takes a number"),
    ] {
        let err = run_err(
            reppo()
                .args([
                    "eval",
                    "--policy",
                    "reactive",
                    "--episodes",
                    "2",
                    "--noise",
                    flag,
                ])
                .current_dir(dir.path()),
        );
        assert!(err.contains(says), "{flag}: {err}");
    }
}
