//! `reppo view` from the command line: a page from traces or from a pilot, clear errors
//! for missing sources and bad trace files. (The page in a real browser is tested by
//! crates/python/tests/test_viewer.py.)

use std::process::Command;

fn reppo() -> Command {
    Command::new(env!("CARGO_BIN_EXE_reppo"))
}

fn run(cmd: &mut Command) -> (bool, String) {
    let out = cmd.output().expect("reppo runs");
    let text = String::from_utf8_lossy(&out.stderr).to_string();
    assert!(
        !text.contains("panicked"),
        "a panic instead of an error: {text}"
    );
    (out.status.success(), text)
}

#[test]
fn view_writes_one_page_from_a_pilot_and_from_its_trace() {
    let d = tempfile::tempdir().unwrap();
    let trace = d.path().join("t.json");
    let (ok, e) = run(reppo()
        .args(["env", "trace", "--scenario", "b", "--seed", "4", "--out"])
        .arg(&trace));
    assert!(ok, "{e}");
    let page = d.path().join("from_trace.html");
    let (ok, e) = run(reppo()
        .arg("view")
        .arg("--trace")
        .arg(&trace)
        .arg("--trace")
        .arg(&trace)
        .arg("--out")
        .arg(&page));
    assert!(ok, "{e}");
    let html = std::fs::read_to_string(&page).unwrap();
    assert!(html.contains("\"schema\":\"reppo-viewer/1\""));
    assert_eq!(
        html.matches("\"episode_seed\":").count(),
        2,
        "two episodes inlined"
    );
    let page = d.path().join("from_pilot.html");
    let (ok, e) = run(reppo()
        .args([
            "view",
            "--policy",
            "reactive",
            "--scenario",
            "a",
            "--episodes",
            "3",
            "--out",
        ])
        .arg(&page));
    assert!(ok, "{e}");
    let html = std::fs::read_to_string(&page).unwrap();
    assert_eq!(html.matches("\"policy\":\"reactive\"").count(), 3);
}

#[test]
fn view_without_a_source_or_with_a_bad_trace_names_the_problem() {
    let d = tempfile::tempdir().unwrap();
    let page = d.path().join("v.html");
    let (ok, e) = run(reppo().arg("view").arg("--out").arg(&page));
    assert!(!ok && e.contains("--trace"), "{e}");
    let bad = d.path().join("bad.json");
    std::fs::write(&bad, b"{\"schema\": \"something-else\"}").unwrap();
    let (ok, e) = run(reppo()
        .arg("view")
        .arg("--trace")
        .arg(&bad)
        .arg("--out")
        .arg(&page));
    assert!(!ok && e.contains("bad.json"), "{e}");
    assert!(!page.exists(), "no page written on error");
    let (ok, e) = run(reppo()
        .args(["view", "--policy", "nobody", "--out"])
        .arg(&page));
    assert!(!ok && e.contains("nobody"), "{e}");
}
