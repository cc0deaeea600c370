//! `reppo study` on a tiny ladder: the report, its figures and statistics are produced
//! and a rerun skips finished runs.

use std::process::Command;

mod common;

#[test]
fn tiny_study_produces_the_report_and_reruns_skip() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("study");
    let args = [
        "study",
        "--quick",
        "--scale",
        "0.005",
        "--eval-episodes",
        "3",
        "--paper-seeds",
        "2",
        "--seeds",
        "2",
        "--long-factor",
        "2",
        "--jobs",
        "2",
        "--num-steps",
        "32",
        "--out",
    ];
    let run = || {
        Command::new(env!("CARGO_BIN_EXE_reppo"))
            .args(args)
            .arg(&out)
            .output()
            .unwrap()
    };
    let o = run();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // Issue 20.10: strict JSON everywhere, every null documented (docs/OUTPUTS.md).
    common::assert_strict_outputs(&out);
    let report = std::fs::read_to_string(out.join("STUDY.md")).unwrap();
    for heading in [
        "## The ladder",
        "## Success along the ladder",
        "## Probability of improvement",
        "## Reward combinations",
        "## Performance profiles",
        "## Sample efficiency",
        "## Learning curves",
        "## Verdict",
    ] {
        assert!(report.contains(heading), "missing {heading}");
    }
    for f in [
        "study_success.png",
        "study_profiles.png",
        "study_curves.png",
        "study.json",
        "study_fly_a_ppo.png",
    ] {
        assert!(out.join(f).exists(), "missing {f}");
    }
    let v: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("study.json")).unwrap()).unwrap();
    let p = &v["probability_of_improvement"]["b"]["RE-PPO > PPO"];
    let (lo, pt, hi) = (
        p["lo"].as_f64().unwrap(),
        p["point"].as_f64().unwrap(),
        p["hi"].as_f64().unwrap(),
    );
    assert!((0.0..=1.0).contains(&pt) && lo <= pt && pt <= hi, "{p}");
    assert_eq!(v["long_rungs"][0], "b");
    assert!(v["verdict"]["RE-PPO > OMI-PPO"].is_object());
    // Issue 21.6: every run's own scores, so anyone can recompute the statistics; they
    // agree with the run folders' evaluations.
    let runs = v["runs"].as_array().expect("per-run scores");
    let b_re_ppo: Vec<&serde_json::Value> = runs
        .iter()
        .filter(|r| r["cell"] == "b" && r["method"] == "RE-PPO" && r["rewards"] == "ASN")
        .collect();
    assert_eq!(b_re_ppo.len(), 2, "{runs:?}");
    for r in runs {
        let dir = out.join("runs").join(r["run"].as_str().unwrap());
        let ev: serde_json::Value =
            serde_json::from_slice(&std::fs::read(dir.join("eval.json")).unwrap()).unwrap();
        assert_eq!(r["mean_action"]["success_rate"], ev["success_rate"], "{r}");
        assert!(r["sampled"]["success_rate"].is_number(), "{r}");
    }
    assert!(
        runs.iter().any(|r| r["cell"] == "b-long"),
        "the long column too"
    );
    // Rerun: nothing is trained again.
    let o = run();
    assert!(o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("runs already done, skipped"), "{err}");
    // Regression: a rerun that only rewrites the report used to put its own 0 s in the
    // header as the study's wall time; the header sums the invocations (wall.json).
    let report = std::fs::read_to_string(out.join("STUDY.md")).unwrap();
    assert!(
        report.contains("summed over the 2 invocations that wrote this report"),
        "{}",
        report.lines().nth(3).unwrap_or("")
    );
    // Other settings in the same folder are refused, naming the pinned file.
    let mut other: Vec<&str> = args.to_vec();
    other[7] = "3"; // --paper-seeds
    let o = Command::new(env!("CARGO_BIN_EXE_reppo"))
        .args(&other)
        .arg(&out)
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("other settings") && err.contains("study.toml"),
        "{err}"
    );
}

/// Issue 21.4: the study under a recipe. The paper's four methods with the recipe's
/// settings (RE-PPO and OMI-PPO `strong`, DRPAR-PPO and PPO `strong-ppo`), each in its own
/// observation mode, the recipe's budget, no rung `a`, no reward study or long column,
/// the rule and SPL beside them; run in chunks of rungs into one folder.
#[test]
fn tiny_recipe_study_runs_in_chunks_with_each_methods_recipe() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("strong");
    let run = |rungs: &str| {
        Command::new(env!("CARGO_BIN_EXE_reppo"))
            .args([
                "study",
                "--recipe",
                "strong",
                "--scale",
                "0.001",
                "--eval-episodes",
                "2",
                "--seeds",
                "1",
                "--jobs",
                "2",
                "--rungs",
                rungs,
                "--out",
            ])
            .arg(&out)
            .output()
            .unwrap()
    };
    let o = run("b-sensor-5");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = run("b-sensor-5,city,b-far");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    common::assert_strict_outputs(&out);
    let report = std::fs::read_to_string(out.join("STUDY.md")).unwrap();
    for heading in [
        "Under the recipe `strong`",
        "## The recipe (`strong`)",
        "## Against the hand-written rule",
        "## Path efficiency (SPL)",
        "## Verdict",
    ] {
        assert!(report.contains(heading), "missing {heading}");
    }
    assert!(!report.contains("## Reward combinations"), "{report}");
    let v: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("study.json")).unwrap()).unwrap();
    let runs = v["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 12, "4 methods x 3 rungs x 1 seed: {runs:?}");
    assert!(runs
        .iter()
        .all(|r| r["rewards"] == "ASN" && r["steps"] == 1500));
    assert!(v["p_beats_reactive"]["city"]["re-ppo"]["point"].is_number());
    assert!(v["spl"]["b-sensor-5"]["ppo"]["point"].is_number());
    let config = |name: &str| -> toml::Table {
        let dir = out.join("runs").join(name);
        toml::from_str(&std::fs::read_to_string(dir.join("config.toml")).unwrap()).unwrap()
    };
    let re = config("city/re-ppo-city-ASN-s1");
    assert_eq!(re["net"]["obs_mode"].as_str(), Some("relative"));
    assert_eq!(re["net"]["body"]["kind"].as_str(), Some("omi"));
    assert_eq!(re["ppo"]["clip_coef"].as_float(), Some(0.1));
    let omi = config("city/omi-ppo-city-ASN-s1");
    assert_eq!(omi["net"]["obs_mode"].as_str(), Some("absolute"));
    assert_eq!(omi["ppo"]["seq_len"].as_integer(), Some(32));
    let drpar = config("b-sensor-5/drpar-ppo-b-ASN-s1");
    assert_eq!(drpar["net"]["obs_mode"].as_str(), Some("relative"));
    assert_eq!(drpar["net"]["body"]["kind"].as_str(), Some("mlp"));
    assert_eq!(drpar["ppo"]["seq_len"].as_integer(), Some(1));
    // A learning aid's ablation arm: one method under the aid's recipe file.
    let aid = tmp.path().join("aid");
    let recipe = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../recipes/aids/strong-novelty.toml"
    );
    let o = Command::new(env!("CARGO_BIN_EXE_reppo"))
        .args([
            "study",
            "--recipe",
            recipe,
            "--methods",
            "re-ppo",
            "--rungs",
            "b-far",
        ])
        .args([
            "--scale",
            "0.001",
            "--eval-episodes",
            "2",
            "--seeds",
            "1",
            "--out",
        ])
        .arg(&aid)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value =
        serde_json::from_slice(&std::fs::read(aid.join("study.json")).unwrap()).unwrap();
    assert_eq!(v["runs"].as_array().unwrap().len(), 1);
    let cfg = std::fs::read_to_string(aid.join("runs/b-far/re-ppo-b-ASN-s1/config.toml")).unwrap();
    assert!(cfg.contains("novelty_coef = 0.01"), "{cfg}");
    // Held against the recipe study's own cell.
    let o = Command::new(env!("CARGO_BIN_EXE_reppo"))
        .args([
            "study",
            "--recipe",
            recipe,
            "--methods",
            "re-ppo",
            "--rungs",
            "b-far",
        ])
        .args([
            "--scale",
            "0.001",
            "--eval-episodes",
            "2",
            "--seeds",
            "1",
            "--out",
        ])
        .arg(&aid)
        .arg("--control")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("already done"), "{err}");
    let v: serde_json::Value =
        serde_json::from_slice(&std::fs::read(aid.join("study.json")).unwrap()).unwrap();
    assert!(
        v["control"]["cells"]["b-far"]["re-ppo"]["p_better"]["point"].is_number(),
        "{v}"
    );
    assert!(std::fs::read_to_string(aid.join("STUDY.md"))
        .unwrap()
        .contains("## Against the control study"));
    // The aid's recipe has a GRU body: it cannot stand for PPO.
    let o = Command::new(env!("CARGO_BIN_EXE_reppo"))
        .args(["study", "--recipe", recipe, "--methods", "ppo", "--out"])
        .arg(tmp.path().join("other"))
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("needs a `mlp` body"));
    // Options that have no meaning under a recipe are refused by name.
    let o = Command::new(env!("CARGO_BIN_EXE_reppo"))
        .args(["study", "--recipe", "strong", "--long-factor", "2", "--out"])
        .arg(tmp.path().join("other"))
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("long-factor"));
    let o = Command::new(env!("CARGO_BIN_EXE_reppo"))
        .args(["study", "--recipe", "strong", "--rungs", "a", "--out"])
        .arg(tmp.path().join("other"))
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("rungs"));
}
