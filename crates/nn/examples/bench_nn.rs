//! Prints the W1/W2 timings as JSON: `cargo run --release -p reppo-nn --example bench_nn`.

fn main() {
    let r = reppo_nn::bench::bench_all(200, 5000);
    println!("{}", serde_json::to_string_pretty(&r).expect("serialise"));
}
