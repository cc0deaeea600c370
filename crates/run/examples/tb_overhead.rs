//! What the TensorBoard event writer costs per PPO update: appends `UPDATES` events of
//! as many scalars as `metrics.csv` has columns (each event written and flushed, as a run
//! does) and prints the mean time per event. Compare it with the time of one update
//! (`reppo bench train` gives steps per second; one update is num_envs * num_steps steps).
//!
//! `cargo run --release -p reppo-run --example tb_overhead`

use reppo_run::tensorboard::EventWriter;
use std::time::Instant;

const UPDATES: usize = 2000;
const SCALARS: usize = 24;

fn main() {
    let dir = tempfile::tempdir().expect("temp dir");
    let mut w = EventWriter::open(dir.path(), None).expect("open");
    let tags: Vec<String> = (0..SCALARS)
        .map(|k| format!("charts/metric_{k:02}"))
        .collect();
    let t0 = Instant::now();
    for u in 0..UPDATES {
        let scalars: Vec<(&str, f64)> = tags
            .iter()
            .enumerate()
            .map(|(k, t)| (t.as_str(), (u * SCALARS + k) as f64 * 1e-3))
            .collect();
        w.scalars((u as u64 + 1) * 4096, &scalars).expect("write");
    }
    let per = t0.elapsed().as_secs_f64() / UPDATES as f64;
    println!(
        "{UPDATES} events of {SCALARS} scalars: {:.1} us per event",
        per * 1e6
    );
}
