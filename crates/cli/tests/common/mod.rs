//! Helpers shared by the CLI tests.
#![allow(dead_code)]

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;

/// Parses `bytes` as strict JSON: `serde_json` refuses `NaN`, `Infinity` and every
/// other token RFC 8259 does not define (Python's `json` would accept them).
pub fn strict_json(what: &Path, bytes: &[u8]) -> Value {
    serde_json::from_slice(bytes)
        .unwrap_or_else(|e| panic!("{} is not strict JSON: {e}", what.display()))
}

/// Every `.json` file under `dir` (recursively), each parsed strictly.
pub fn strict_json_files(dir: &Path) -> Vec<(PathBuf, Value)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "json") {
                let v = strict_json(&p, &std::fs::read(&p).unwrap());
                out.push((p, v));
            }
        }
    }
    out.sort_by(|a, b| a.0.cmp(&b.0));
    out
}

/// The keys (last path component, array indices dropped) that hold `null` in `v`.
pub fn null_keys(v: &Value) -> Vec<String> {
    fn walk(v: &Value, key: &str, out: &mut Vec<String>) {
        match v {
            Value::Null => out.push(key.to_string()),
            Value::Array(a) => a.iter().for_each(|x| walk(x, key, out)),
            Value::Object(o) => o.iter().for_each(|(k, x)| walk(x, k, out)),
            _ => {}
        }
    }
    let mut out = Vec::new();
    walk(v, "", &mut out);
    out.sort();
    out.dedup();
    out
}

/// The `null` keys docs/OUTPUTS.md explains (the first column of its null table).
pub fn documented_nulls() -> Vec<String> {
    let doc = include_str!("../../../../docs/OUTPUTS.md");
    let table = doc
        .split_once("## What a null means")
        .expect("docs/OUTPUTS.md has the null table")
        .1;
    table
        .lines()
        .filter(|l| l.starts_with("| `"))
        .map(|l| l[3..].split('`').next().unwrap().to_string())
        .collect()
}

/// Checks `nulls` are all explained in docs/OUTPUTS.md.
pub fn assert_documented(what: &Path, nulls: &[String]) {
    let doc = documented_nulls();
    let missing: Vec<&String> = nulls.iter().filter(|k| !doc.contains(k)).collect();
    assert!(
        missing.is_empty(),
        "{}: {missing:?} can be null, and docs/OUTPUTS.md does not say what that means",
        what.display()
    );
}

/// Every JSON file under `dir` parses strictly and has only documented nulls.
pub fn assert_strict_outputs(dir: &Path) {
    let files = strict_json_files(dir);
    assert!(!files.is_empty(), "no JSON under {}", dir.display());
    for (p, v) in &files {
        assert_documented(p, &null_keys(v));
    }
}

/// A tiny run of `method` in `sim` (512 env steps, 3 evaluation episodes) trained to the
/// end in `dir`: its `config.toml`, its checkpoint and `episodes` episodes flown from
/// evaluation seed 7 with the mean action. For the tests of worlds and sensors
/// registered outside the crates.
pub fn tiny_run(
    sim: &reppo_sim::SimConfig,
    method: reppo_ppo::Method,
    dir: &Path,
    episodes: usize,
) -> (String, reppo_ppo::Checkpoint, Vec<reppo_sim::Trace>) {
    let mut cfg = reppo_ppo::TrainConfig {
        total_steps: 4 * 4 * 32,
        seed: 2,
        threads: 1,
        eval_episodes: 3,
        sim: sim.clone(),
        method,
        ..reppo_ppo::TrainConfig::default()
    };
    (
        cfg.ppo.num_envs,
        cfg.ppo.num_steps,
        cfg.ppo.seqs_per_minibatch,
    ) = (4, 32, 4);
    cfg.ppo.update_epochs = 1;
    let mut run = reppo_run::Run::create(cfg, dir).unwrap();
    assert_eq!(run.train(|_| true).unwrap(), reppo_run::TrainEnd::Finished);
    assert_eq!(run.finish().unwrap().expect("evaluated").episodes, 3);
    let config = std::fs::read_to_string(dir.join("config.toml")).unwrap();
    let ck = reppo_ppo::checkpoint::load(&reppo_run::latest_checkpoint(dir)).unwrap();
    let mut pilot =
        reppo_ppo::NetPilot::mean(&ck.model, ck.method.name(), ck.config.net_spec().obs_mode);
    let traces = reppo_ppo::eval::fly(&mut pilot, sim, 7, episodes);
    (config, ck, traces)
}

/// A file's text, or a panic naming the file.
pub fn text(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// The tensors of a checkpoint (names, shapes, bytes), without its metadata (which
/// holds the config), sorted by name.
pub fn tensors(p: &Path) -> Vec<(String, Vec<usize>, Vec<u8>)> {
    let bytes = std::fs::read(p).unwrap();
    let st = safetensors::SafeTensors::deserialize(&bytes).unwrap();
    let mut v: Vec<_> = st
        .tensors()
        .into_iter()
        .map(|(n, t)| (n, t.shape().to_vec(), t.data().to_vec()))
        .collect();
    v.sort_by(|a, b| a.0.cmp(&b.0));
    v
}

/// `reppo train` of a small, fast RE-PPO run in `dir` (3 updates of 16 envs x 32 steps, 5
/// evaluation episodes), with `extra` flags.
pub fn small(dir: &Path, extra: &[&str]) -> Command {
    let cfg = dir.with_extension("toml");
    std::fs::write(
        &cfg,
        "method = \"re-ppo\"\ntotal_steps = 1536\nseed = 3\neval_episodes = 5\ncheckpoint_every = 1\nsnapshot_every_steps = 1024\n[ppo]\nnum_steps = 32\nupdate_epochs = 2\n[sim]\nscenario = \"b\"\n",
    )
    .unwrap();
    let mut c = Command::new(env!("CARGO_BIN_EXE_reppo"));
    c.args(["train", "--quiet", "--config"])
        .arg(&cfg)
        .arg("--out")
        .arg(dir)
        .args(extra);
    c
}
