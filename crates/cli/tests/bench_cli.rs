//! Integration tests of `reppo bench ...`: what the accounting prints (BENCHMARKS.md).
//! Nothing here asserts on a time; only on what is reported and how.

use std::process::Command;

fn reppo() -> Command {
    Command::new(env!("CARGO_BIN_EXE_reppo"))
}

fn run_ok(cmd: &mut Command) -> String {
    let out = cmd.output().expect("reppo runs");
    let (so, se) = (
        String::from_utf8_lossy(&out.stdout).to_string(),
        String::from_utf8_lossy(&out.stderr).to_string(),
    );
    assert!(out.status.success(), "failed: {so}\n{se}");
    so
}

fn has_fma() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// `reppo bench nn --json` reports W1, W2 and the measured FMA peak they are compared
/// with (a number where the CPU has AVX2 and FMA, `null` elsewhere).
#[test]
fn bench_nn_reports_the_measured_peak() {
    let out = run_ok(reppo().args([
        "bench",
        "nn",
        "--w1-iters",
        "1",
        "--w2-iters",
        "1",
        "--json",
    ]));
    let j: serde_json::Value = serde_json::from_str(&out).expect("JSON");
    assert!(j["w1_ms"].as_f64().is_some_and(|x| x > 0.0), "{j}");
    assert!(j["w2_us"].as_f64().is_some_and(|x| x > 0.0), "{j}");
    match j["fma_peak_gflops"].as_f64() {
        Some(g) => assert!(has_fma() && g > 0.0, "{j}"),
        None => assert!(!has_fma() && j["fma_peak_gflops"].is_null(), "{j}"),
    }
    let text = run_ok(reppo().args(["bench", "nn", "--w1-iters", "1", "--w2-iters", "1"]));
    assert_eq!(text.contains("FMA peak (measured)"), has_fma(), "{text}");
}

/// `reppo bench train --phases` prints every phase of an update and, where the peak can
/// be measured, each product phase's share of it.
#[test]
fn bench_train_phases_prints_each_phase_and_the_share_of_the_peak() {
    let out = run_ok(reppo().args([
        "bench",
        "train",
        "--scenario",
        "a",
        "--method",
        "re-ppo",
        "--steps",
        "2048",
        "--threads",
        "1",
        "--phases",
    ]));
    for phase in [
        "rollout: inference",
        "rollout: env step",
        "learn: shards fwd+bwd",
        "learn: Adam",
        "total",
    ] {
        assert!(out.contains(phase), "no {phase:?} in:\n{out}");
    }
    assert_eq!(out.contains("% of the peak"), has_fma(), "{out}");
    assert_eq!(out.contains("peak: "), has_fma(), "{out}");
}

/// The products timed inside the inference and the shards (`reppo_nn::product_clock`)
/// add up to exactly the FLOPs the accounting computes from the network's shapes, for a
/// recurrent and a memoryless network (one update of 128 steps: no episode is truncated,
/// so no bootstrap step adds products), and the text names them under both phases.
#[test]
fn bench_train_phases_times_exactly_the_products_it_counts() {
    for method in ["re-ppo", "ppo"] {
        let args = [
            "bench",
            "train",
            "--scenario",
            "a",
            "--method",
            method,
            "--steps",
            "2048",
            "--threads",
            "2",
            "--phases",
        ];
        let line = run_ok(reppo().args(args).arg("--json"));
        let j: serde_json::Value = serde_json::from_str(line.trim()).expect("one JSON line");
        let counted = &j["products_per_update"];
        let computed = &j["flops_per_update"];
        assert_eq!(counted["inference"]["flops"], computed["inference"], "{j}");
        assert_eq!(counted["shards"]["flops"], computed["learn"], "{j}");
        for phase in ["inference", "shards"] {
            assert!(counted[phase]["thread_ms"].as_f64().unwrap() > 0.0, "{j}");
        }
        let text = run_ok(reppo().args(args));
        assert_eq!(text.matches("of which products").count(), 2, "{text}");
    }
}
