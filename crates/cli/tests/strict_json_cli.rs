//! Regression (issue 20.10): every JSON the commands write is strict JSON (no `NaN`, no
//! `Infinity`, which browsers' and Rust's parsers refuse), and every `null` in it is one
//! that docs/OUTPUTS.md explains. `reproduce` and `study` are checked the same way by
//! their tiny-grid tests (reproduce_cli.rs, study_cli.rs), not run a second time here.

use std::path::Path;
use std::process::Command;

mod common;
use common::{assert_documented, null_keys, strict_json, strict_json_files};

fn reppo() -> Command {
    Command::new(env!("CARGO_BIN_EXE_reppo"))
}

fn run_ok(cmd: &mut Command) -> Vec<u8> {
    let out = cmd.output().expect("reppo runs");
    assert!(
        out.status.success(),
        "failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out.stdout
}

#[test]
fn every_json_a_command_writes_is_strict_and_its_nulls_documented() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    // A run whose evaluation fails every episode, so the "nothing succeeded" nulls occur.
    let cfg = d.join("c.toml");
    std::fs::write(
        &cfg,
        "method = \"ppo\"\ntotal_steps = 1024\nseed = 2\neval_episodes = 4\n[ppo]\nnum_steps = 32\nupdate_epochs = 1\n[sim]\nscenario = \"city\"\n",
    )
    .unwrap();
    let run = d.join("run");
    run_ok(
        reppo()
            .args(["train", "--quiet", "--config"])
            .arg(&cfg)
            .arg("--out")
            .arg(&run),
    );
    let eval = d.join("eval-b3d.json");
    // A space world with the climb held: no L*, so no episode has a shortest path.
    let cfg3d = d.join("c3d.toml");
    std::fs::write(
        &cfg3d,
        "method = \"ppo\"\ntotal_steps = 512\neval_episodes = 2\n[sim]\nscenario = \"b3d\"\n[sim.space]\nclimb_held = true\n",
    )
    .unwrap();
    let run3d = d.join("run3d");
    run_ok(
        reppo()
            .args(["train", "--quiet", "--config"])
            .arg(&cfg3d)
            .arg("--out")
            .arg(&run3d),
    );
    run_ok(
        reppo()
            .args(["eval", "--episodes", "3", "--run"])
            .arg(&run)
            .arg("--out")
            .arg(&eval),
    );
    for world in ["b", "b3d"] {
        run_ok(
            reppo()
                .args(["env", "trace", "--scenario", world, "--seed", "1", "--out"])
                .arg(d.join(format!("trace-{world}.json"))),
        );
    }
    let bench = run_ok(reppo().args([
        "env",
        "bench",
        "--scenario",
        "b",
        "--json",
        "--seconds",
        "0.05",
        "--envs",
        "4",
    ]));
    let page = d.join("page.html");
    run_ok(
        reppo()
            .args(["view", "--trace"])
            .arg(d.join("trace-b.json"))
            .arg("--out")
            .arg(&page),
    );

    let files = strict_json_files(d);
    for f in [
        "run/eval.json",
        "run3d/eval.json",
        "eval-b3d.json",
        "trace-b.json",
        "trace-b3d.json",
    ] {
        assert!(
            files.iter().any(|(p, _)| p.ends_with(f)),
            "{f} was not written"
        );
    }
    for (p, v) in &files {
        assert_documented(p, &null_keys(v));
    }
    let bench_path = Path::new("reppo env bench --json");
    assert_documented(bench_path, &null_keys(&strict_json(bench_path, &bench)));
    let html = std::fs::read_to_string(&page).unwrap();
    let tag = "<script id=\"reppo-data\" type=\"application/json\">";
    let start = html.find(tag).expect("a data block") + tag.len();
    let end = start + html[start..].find("</script>").unwrap();
    let data = strict_json(&page, &html.as_bytes()[start..end]);
    assert_documented(&page, &null_keys(&data));
    // The nulls this test is there to see do occur.
    let eval3d = &files
        .iter()
        .find(|(p, _)| p.ends_with("run3d/eval.json"))
        .unwrap()
        .1;
    assert!(
        eval3d["results"][0]["shortest"].is_null(),
        "no L* with the climb held: {eval3d}"
    );
}
