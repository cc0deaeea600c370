//! `--scene` end to end: train in a scene (the run folder is self-contained), evaluate a
//! B-trained run zero-shot on a scene, render and trace it, import footprints, and refuse
//! bad scenes with a message that names the item, writing nothing.

use std::path::{Path, PathBuf};
use std::process::Command;

fn reppo() -> Command {
    Command::new(env!("CARGO_BIN_EXE_reppo"))
}

fn examples() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/scenes")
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

fn tiny_train(out: &Path) -> Command {
    let mut c = reppo();
    c.args([
        "train",
        "--quiet",
        "--steps",
        "1024",
        "--eval-episodes",
        "4",
        "--threads",
        "1",
    ])
    .arg("--out")
    .arg(out);
    c
}

#[test]
fn a_run_trained_in_a_scene_is_self_contained_and_evaluates_without_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("maze.toml");
    std::fs::copy(examples().join("maze.toml"), &scene).unwrap();
    let run = dir.path().join("run");
    run_ok(tiny_train(&run).arg("--scene").arg(&scene));
    let cfg = std::fs::read_to_string(run.join("config.toml")).unwrap();
    assert!(
        cfg.contains("scenario = \"scene\"") && cfg.contains("kind = \"polygon\""),
        "{cfg}"
    );
    assert!(run.join("eval.json").exists());
    // The file is gone; the run still evaluates and renders in its scene.
    std::fs::remove_file(&scene).unwrap();
    let (so, _) = run_ok(reppo().args(["eval", "--episodes", "3", "--run"]).arg(&run));
    assert!(so.contains("scenario scene"), "{so}");
    assert!(run.join("eval/scene-maze-s1-n3.json").exists());
    let pics = dir.path().join("pics");
    run_ok(
        reppo()
            .args(["render", "--episodes", "1", "--run"])
            .arg(&run)
            .arg("--out")
            .arg(&pics),
    );
    assert!(pics.join("episode_0.png").exists());
    // The same config and seed give the same checkpoint: a rerun from the written config.
    let again = dir.path().join("again");
    run_ok(
        reppo()
            .args(["train", "--quiet", "--config"])
            .arg(run.join("config.toml"))
            .arg("--out")
            .arg(&again),
    );
    assert_eq!(
        std::fs::read(run.join("checkpoints/latest.safetensors")).unwrap(),
        std::fs::read(again.join("checkpoints/latest.safetensors")).unwrap()
    );
}

#[test]
fn a_b_run_flies_zero_shot_in_every_example_scene() {
    let dir = tempfile::tempdir().unwrap();
    let run = dir.path().join("b");
    run_ok(tiny_train(&run).args(["--scenario", "b"]));
    for name in ["maze", "forest", "footprints"] {
        let out = dir.path().join(format!("{name}.json"));
        run_ok(
            reppo()
                .args(["eval", "--episodes", "3", "--run"])
                .arg(&run)
                .arg("--scene")
                .arg(examples().join(format!("{name}.toml")))
                .arg("--out")
                .arg(&out),
        );
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
        assert_eq!(v["episodes"], 3, "{v}");
    }
    // A trace in a scene carries its polygons.
    let trace = dir.path().join("t.json");
    run_ok(
        reppo()
            .args(["env", "trace", "--scene"])
            .arg(examples().join("maze.toml"))
            .arg("--out")
            .arg(&trace),
    );
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&trace).unwrap()).unwrap();
    assert_eq!(v["scene"]["polygons"].as_array().unwrap().len(), 2);
}

#[test]
fn bad_scenes_are_named_errors_that_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.toml");
    std::fs::write(
        &bad,
        "[arena]\nsize = [40.0, 40.0]\n[[obstacles]]\nkind = \"polygon\"\npoints = [[0.0, 0.0], [4.0, 4.0], [4.0, 0.0], [0.0, 4.0]]\n",
    )
    .unwrap();
    let run = dir.path().join("run");
    let e = run_err(tiny_train(&run).arg("--scene").arg(&bad));
    assert!(
        e.contains("scene.obstacles[0].points")
            && e.contains("self-intersecting")
            && e.contains("bad.toml"),
        "{e}"
    );
    assert!(!run.exists(), "nothing may be written");
    let e = run_err(
        tiny_train(&run)
            .arg("--scene")
            .arg(dir.path().join("missing.toml")),
    );
    assert!(e.contains("--scene") && e.contains("missing.toml"), "{e}");
    let e = run_err(
        tiny_train(&run)
            .args(["--scenario", "b"])
            .arg("--scene")
            .arg(examples().join("maze.toml")),
    );
    assert!(e.contains("scene"), "{e}");
    assert!(!run.exists());
    let png = dir.path().join("x.png");
    let e = run_err(
        reppo()
            .args(["env", "render", "--scene"])
            .arg(&bad)
            .arg("--out")
            .arg(&png),
    );
    assert!(e.contains("self-intersecting"), "{e}");
    assert!(!png.exists());
    let (so, _) = run_ok(
        reppo()
            .args(["scene", "check"])
            .arg(examples().join("maze.toml")),
    );
    assert!(
        so.contains("2 boxes, 2 circles, 2 polygons") || so.contains("polygons"),
        "{so}"
    );
}

#[test]
fn footprints_import_to_a_scene_and_never_overwrite() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("fp.toml");
    let (_, se) = run_ok(
        reppo()
            .args(["scene", "import", "--geojson"])
            .arg(examples().join("footprints.geojson"))
            .arg("--out")
            .arg(&out),
    );
    assert!(
        se.contains("6 footprints") && se.contains("projection error"),
        "{se}"
    );
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(
        text.starts_with("# Imported by `reppo scene import`"),
        "{text}"
    );
    // It is a valid scene under the default settings.
    run_ok(reppo().args(["scene", "check"]).arg(&out));
    let e = run_err(
        reppo()
            .args(["scene", "import", "--geojson"])
            .arg(examples().join("footprints.geojson"))
            .arg("--out")
            .arg(&out),
    );
    assert!(e.contains("exists"), "{e}");
    let e = run_err(
        reppo()
            .args(["scene", "import", "--origin", "91,8", "--geojson"])
            .arg(examples().join("footprints.geojson"))
            .arg("--out")
            .arg(dir.path().join("o.toml")),
    );
    assert!(e.contains("--origin"), "{e}");
}

/// Regression (issue 20): `reppo scene import` printed a refused footprint's reason twice
/// ("...meets edge 2 ...: ...meets edge 2 ..."), once from the message and once from the
/// error's source.
#[test]
fn scene_import_prints_a_refused_footprints_reason_once() {
    let dir = tempfile::tempdir().unwrap();
    let bowtie = dir.path().join("bowtie.geojson");
    std::fs::write(
        &bowtie,
        r#"{"type": "FeatureCollection", "features": [{"type": "Feature", "properties": {"name": "knot"},
          "geometry": {"type": "Polygon", "coordinates": [
            [[8.5, 47.0], [8.5003, 47.0002], [8.5003, 47.0], [8.5, 47.0002], [8.5, 47.0]]]}}]}"#,
    )
    .unwrap();
    let out = dir.path().join("s.toml");
    let e = run_err(
        reppo()
            .args(["scene", "import", "--geojson"])
            .arg(&bowtie)
            .arg("--out")
            .arg(&out),
    );
    assert!(e.contains("feature 0 (knot)"), "{e}");
    assert_eq!(e.matches("self-intersecting").count(), 1, "{e}");
    assert_eq!(e.matches("meets edge").count(), 1, "{e}");
    assert!(!out.exists(), "nothing written");
    // An open ring: refused, also said once.
    let open = dir.path().join("open.geojson");
    std::fs::write(
        &open,
        r#"{"type": "Polygon", "coordinates": [[[8.5, 47.0], [8.5003, 47.0], [8.5003, 47.0002], [8.5, 47.0002]]]}"#,
    )
    .unwrap();
    let e = run_err(
        reppo()
            .args(["scene", "import", "--geojson"])
            .arg(&open)
            .arg("--out")
            .arg(&out),
    );
    assert_eq!(e.matches("is not closed").count(), 1, "{e}");
    assert!(!out.exists(), "nothing written");
}
