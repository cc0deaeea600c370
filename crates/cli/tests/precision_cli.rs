//! `reppo train --precision`: the opt-in bf16 path (issue 22) and its forced f32 fallback.

mod common;

use common::{small, tensors, text};
use std::path::Path;
use std::process::Command;

fn run(cmd: &mut Command) -> std::process::Output {
    cmd.output().expect("reppo runs")
}

fn ok(cmd: &mut Command) {
    let out = run(cmd);
    assert!(
        out.status.success(),
        "failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// [`small`] without the environment's `REPPO_FORCE_F32`, whatever the test runner has.
fn run_in(dir: &Path, extra: &[&str]) -> Command {
    let mut c = small(dir, extra);
    c.env_remove(reppo_nn::bf16::FORCE_F32_ENV);
    c
}

fn weights(dir: &Path) -> Vec<(String, Vec<usize>, Vec<u8>)> {
    tensors(&dir.join("checkpoints/latest.safetensors"))
}

#[test]
fn bf16_forced_off_trains_bit_for_bit_as_f32_and_says_so() {
    let tmp = tempfile::tempdir().unwrap();
    let (f32_run, forced) = (tmp.path().join("f32"), tmp.path().join("forced"));
    ok(&mut run_in(&f32_run, &[]));
    ok(run_in(&forced, &["--precision", "bf16"]).env(reppo_nn::bf16::FORCE_F32_ENV, "1"));
    assert_eq!(weights(&f32_run), weights(&forced));
    assert_eq!(
        text(&f32_run.join("episodes.csv")),
        text(&forced.join("episodes.csv"))
    );
    // The choice is recorded: asked for in the config, what ran in the report.
    assert!(text(&forced.join("config.toml")).contains("precision = \"bf16\""));
    assert!(!text(&f32_run.join("config.toml")).contains("precision"));
    let report = text(&forced.join("report.md"));
    assert!(report.contains("forced by REPPO_FORCE_F32"), "{report}");
    assert!(!text(&f32_run.join("report.md")).contains("Precision"));
}

#[test]
fn bf16_where_the_cpu_has_it_differs_from_f32_and_not_across_thread_counts() {
    if !reppo_nn::bf16::hardware_supported() {
        eprintln!("skipped: this CPU lacks avx512_bf16 (the forced-fallback test covers it)");
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let (f32_run, one, two) = (
        tmp.path().join("f32"),
        tmp.path().join("one"),
        tmp.path().join("two"),
    );
    ok(&mut run_in(&f32_run, &["--threads", "1"]));
    ok(&mut run_in(
        &one,
        &["--precision", "bf16", "--threads", "1"],
    ));
    ok(&mut run_in(
        &two,
        &["--precision", "bf16", "--threads", "2"],
    ));
    assert_eq!(
        weights(&one),
        weights(&two),
        "bf16 depends on the thread count"
    );
    assert_ne!(weights(&one), weights(&f32_run), "bf16 was not used");
    let report = text(&one.join("report.md"));
    assert!(report.contains("bf16 products with f32 sums"), "{report}");
    let eval: serde_json::Value = serde_json::from_str(&text(&one.join("eval.json"))).unwrap();
    assert_eq!(eval["episodes"], 5);
}

#[test]
fn an_unknown_precision_is_a_clear_error_naming_the_flag() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("bad");
    let out = run(&mut run_in(&dir, &["--precision", "f16"]));
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--precision") && err.contains("bf16"), "{err}");
    assert!(!dir.exists(), "a refused run wrote its folder");
}
