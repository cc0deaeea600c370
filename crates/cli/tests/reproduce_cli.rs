//! `reppo reproduce` on a tiny grid: every table and figure is produced, and a rerun
//! skips finished runs.

use std::process::Command;

mod common;

#[test]
fn tiny_grid_produces_every_table_and_figure_and_reruns_skip() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("repro");
    let args = [
        "reproduce",
        "--scale",
        "0.005",
        "--eval-episodes",
        "3",
        "--seeds",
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
    let report = std::fs::read_to_string(out.join("REPORT.md")).unwrap();
    for heading in [
        "Table 4",
        "Table 5",
        "Table 6",
        "Table 7",
        "The City",
        "Figure 7",
        "Figure 8",
        "Figure 9",
        "Figure 10",
        "Figure 12",
        "Reading",
    ] {
        assert!(report.contains(heading), "missing {heading}");
    }
    assert!(
        report.contains("reproduce --scale 0.005"),
        "the command is at the top"
    );
    for f in [
        "figure7.png",
        "figure8.png",
        "figure9.png",
        "figure10.png",
        "figure12.png",
        "results.json",
    ] {
        assert!(out.join(f).exists(), "missing {f}");
    }
    let v: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("results.json")).unwrap()).unwrap();
    assert_eq!(v["table4"].as_array().unwrap().len(), 4);
    assert_eq!(v["table5"].as_array().unwrap().len(), 6);
    for m in ["re-ppo", "omi-ppo", "drpar-ppo", "ppo"] {
        let sr = &v["table7"][m]["success_rate"];
        assert!(
            sr["lo"].as_f64().unwrap() <= sr["mean"].as_f64().unwrap()
                && sr["mean"].as_f64().unwrap() <= sr["hi"].as_f64().unwrap()
        );
        assert_eq!(sr["seeds"], 2);
        for k in ["sampled_success_rate", "sampled_timeout_rate"] {
            let e = &v["table6"][m][k];
            assert!(
                (0.0..=1.0).contains(&e["mean"].as_f64().unwrap()),
                "{m} {k}: {e}"
            );
        }
    }
    // The baselines and the methods beyond the paper, with SPL, in all three worlds.
    for t in ["table6", "table7", "city"] {
        for k in ["astar-oracle", "reactive", "re-ppo-attn", "re-ppo-ASNP"] {
            let spl = v[t][k]["spl"]["mean"].as_f64().unwrap_or(f64::NAN);
            assert!((0.0..=1.0).contains(&spl), "{t} {k}: {}", v[t][k]);
        }
    }
    assert_eq!(v["table7"]["astar-oracle"]["collision_rate"]["mean"], 0.0);
    assert!(v["city"]["re-ppo-zero-shot-from-b"]["success_rate"].is_object());
    let report = std::fs::read_to_string(out.join("REPORT.md")).unwrap();
    assert!(report.contains("| SR, sampled actions |") && report.contains("| SPL |"));
    assert!(report.contains("RE-PPO-Attn > RE-PPO in Scenario B"));
    assert!(report.contains("With sampled actions the success rates in B are"));
    assert!(v["claims"].as_array().unwrap().len() >= 20);
    // 64 runs = (4 methods + 3 reward sets + attention + ASNP) x 2 scenarios x 2 seeds
    // + (4 methods + attention + ASNP) x 2 City seeds + 4 methods x 2 space worlds x 2 seeds.
    assert_eq!(std::fs::read_dir(out.join("runs")).unwrap().count(), 64);
    for t in ["space_b3d", "space_city3d"] {
        for k in ["re-ppo", "omi-ppo", "drpar-ppo", "ppo"] {
            let sr = &v[t][k]["success_rate"]["mean"];
            assert!(
                sr.as_f64().is_some_and(|m| (0.0..=1.0).contains(&m)),
                "{t} {k}: {sr}"
            );
        }
    }
    assert!(out.join("figure_space_reward.png").exists());
    // Pilots x worlds x seeds, and pilots x example scenes x seeds.
    assert_eq!(
        std::fs::read_dir(out.join("baselines")).unwrap().count(),
        2 * 3 * 2 + 2 * 3 * 2
    );
    // The B models flown zero-shot in every example scene, beside the pilots.
    for scene in ["maze", "forest", "footprints"] {
        for k in [
            "re-ppo",
            "omi-ppo",
            "drpar-ppo",
            "ppo",
            "astar-oracle",
            "reactive",
        ] {
            let sr = &v["zero_shot_scenes"][scene][k]["success_rate"];
            assert!(
                sr["mean"]
                    .as_f64()
                    .is_some_and(|m| (0.0..=1.0).contains(&m)),
                "{scene} {k}: {sr}"
            );
        }
        assert!(out
            .join("runs/re-ppo-b-ASN-s1")
            .join(format!("eval_scene_{scene}.json"))
            .exists());
    }
    assert!(report.contains("## Zero-shot in user scenes"));
    let o = run();
    assert!(o.status.success());
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("64 of 64 runs already done"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    // Other settings in the same folder are refused.
    let o = Command::new(env!("CARGO_BIN_EXE_reppo"))
        .args(["reproduce", "--scale", "0.01", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("other settings"));
}
