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

/// The inlined data block of a viewer page, as the page's `JSON.parse` reads it.
fn viewer_data(html: &str) -> serde_json::Value {
    let tag = "<script id=\"reppo-data\" type=\"application/json\">";
    let start = html.find(tag).expect("a data block") + tag.len();
    let end = start + html[start..].find("</script>").unwrap();
    serde_json::from_str(&html[start..end]).unwrap()
}

/// Regression (issue 20): the page showed `seed 13552094220808356000`, the u64 rounded to
/// a JavaScript double, so a seed copied from it replayed another episode. Seeds are
/// strings in traces and in the page now; 2^64 - 59 would read 18446744073709552000.
#[test]
fn viewer_and_trace_keep_seeds_above_2_pow_53_exact() {
    const SEED: &str = "18446744073709551557";
    let d = tempfile::tempdir().unwrap();
    let trace = d.path().join("t.json");
    let (ok, e) = run(reppo()
        .args(["env", "trace", "--scenario", "b", "--seed", SEED, "--out"])
        .arg(&trace));
    assert!(ok, "{e}");
    let first = std::fs::read(&trace).unwrap();
    let t: serde_json::Value = serde_json::from_slice(&first).unwrap();
    assert_eq!(
        t["episode_seed"],
        serde_json::json!(SEED),
        "a string, every digit"
    );
    let page = d.path().join("v.html");
    let (ok, e) = run(reppo()
        .arg("view")
        .arg("--trace")
        .arg(&trace)
        .arg("--out")
        .arg(&page));
    assert!(ok, "{e}");
    let html = std::fs::read_to_string(&page).unwrap();
    // What the page displays (`episode seed ${e.episode_seed}` in the info box and the
    // episode picker) is this string as it is.
    assert!(html.contains(&format!("\"episode_seed\":\"{SEED}\"")));
    assert!(html.contains("episode seed ${e.episode_seed}"));
    let shown = viewer_data(&html)["episodes"][0]["episode_seed"]
        .as_str()
        .expect("the page gets the seed as a string")
        .to_string();
    assert_eq!(shown, SEED);
    // The seed read from the page replays the same episode, byte for byte.
    let again = d.path().join("again.json");
    let (ok, e) = run(reppo()
        .args(["env", "trace", "--scenario", "b", "--seed", &shown, "--out"])
        .arg(&again));
    assert!(ok, "{e}");
    assert!(
        std::fs::read(&again).unwrap() == first,
        "re-traced episode differs"
    );
    // `reppo render` flies held-out episodes, whose seeds are all at or above 2^63.
    let out = d.path().join("render");
    let (ok, e) = run(reppo()
        .args([
            "render",
            "--policy",
            "reactive",
            "--scenario",
            "a",
            "--episodes",
            "1",
            "--out",
        ])
        .arg(&out));
    assert!(ok, "{e}");
    let t: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("trace_0.json")).unwrap()).unwrap();
    let seed = t["episode_seed"].as_str().expect("a string seed");
    assert!(seed.parse::<u64>().unwrap() >= 1 << 63, "{seed}");
    let html = std::fs::read_to_string(out.join("viewer.html")).unwrap();
    assert_eq!(viewer_data(&html)["episodes"][0]["episode_seed"], seed);
}

/// Regression: `reppo render --episodes 52` (the CLI allows 1 to 100) failed at the end,
/// "picture size 1760x26312", because the combined figure had a row per episode; the
/// figure now shows the first 16, and every episode keeps its own picture.
#[test]
fn regression_render_of_many_episodes_writes_every_picture() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("render");
    let (ok, e) = run(reppo()
        .args([
            "render",
            "--policy",
            "astar-oracle",
            "--scenario",
            "a",
            "--episodes",
            "40",
            "--out",
        ])
        .arg(&out));
    assert!(ok, "{e}");
    assert!(
        e.contains("figure.png shows the first 16 of 40 episodes"),
        "{e}"
    );
    for k in [0, 39] {
        assert!(out.join(format!("episode_{k}.png")).exists());
    }
    assert!(out.join("figure.png").exists() && out.join("viewer.html").exists());
}
