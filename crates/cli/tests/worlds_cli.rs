//! `reppo train --worlds` and `reppo eval --worlds` as a user runs them (issue 25): the
//! committed example mixture trains and evaluates each world's share; a bad mixture is
//! refused naming the flag, the file and the field.

use std::process::Command;

fn reppo() -> Command {
    Command::new(env!("CARGO_BIN_EXE_reppo"))
}

fn output(cmd: &mut Command) -> (bool, String, String) {
    let out = cmd.output().expect("reppo runs");
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).to_string(),
        String::from_utf8_lossy(&out.stderr).to_string(),
    )
}

fn example() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/worlds/mix.toml")
}

#[test]
fn the_example_mixture_trains_and_evaluates_each_world() {
    let dir = tempfile::tempdir().unwrap();
    let run = dir.path().join("run");
    let (ok, so, se) = output(
        reppo()
            .args(["train", "--worlds"])
            .arg(example())
            .args([
                "--method",
                "ppo",
                "--steps",
                "2048",
                "--eval-episodes",
                "10",
                "--quiet",
            ])
            .arg("--out")
            .arg(&run),
    );
    assert!(ok, "{so}\n{se}");
    let eval: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("eval.json")).unwrap()).unwrap();
    assert_eq!(eval["scenario"], "mix");
    assert_eq!(eval["worlds"].as_array().unwrap().len(), 5);
    // `reppo eval` of a mixture run flies its mixture by default ...
    let (ok, so, se) = output(
        reppo()
            .args(["eval", "--run"])
            .arg(&run)
            .args(["--episodes", "6"]),
    );
    assert!(ok, "{so}\n{se}");
    let mixed = run.join("eval/mix-s1-n6.json");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&mixed).unwrap()).unwrap();
    assert_eq!(v["worlds"].as_array().unwrap().len(), 5);
    // ... and one world when asked.
    let (ok, so, se) = output(reppo().args(["eval", "--run"]).arg(&run).args([
        "--episodes",
        "6",
        "--scenario",
        "city",
    ]));
    assert!(ok, "{so}\n{se}");
    assert!(run.join("eval/city-s1-n6.json").exists());
    // A hand-written pilot over the mixture.
    let out = dir.path().join("reactive.json");
    let (ok, so, se) = output(
        reppo()
            .args([
                "eval",
                "--policy",
                "reactive",
                "--episodes",
                "10",
                "--worlds",
            ])
            .arg(example())
            .arg("--out")
            .arg(&out),
    );
    assert!(ok, "{so}\n{se}");
}

#[test]
fn a_bad_mixture_names_the_flag_the_file_and_the_field() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.toml");
    std::fs::write(
        &bad,
        "[[worlds]]\nscenario = \"b\"\n[[worlds]]\nscenario = \"a\"\nsensor = { rays = 9 }\n",
    )
    .unwrap();
    let (ok, _, se) = output(
        reppo()
            .args(["train", "--print-config", "--worlds"])
            .arg(&bad),
    );
    assert!(!ok);
    assert!(
        se.contains("--worlds") && se.contains("worlds.a.sensor") && se.contains("bad.toml"),
        "{se}"
    );
    let (ok, _, se) = output(
        reppo()
            .args(["train", "--scenario", "b", "--worlds"])
            .arg(&bad),
    );
    assert!(!ok && se.contains("--scenario"), "{se}");
}
