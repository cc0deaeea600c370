fn main() {
    let args: Vec<String> = std::env::args().collect();
    let threads: usize = args[1].parse().unwrap();
    let cfg = reppo_sim::SimConfig::for_scenario(reppo_sim::ScenarioKind::B);
    let r = reppo_sim::bench::bench_env(&cfg, 64, threads, 3.0, 0).unwrap();
    println!("{} threads: {:.0} steps/s", r.threads, r.steps_per_second);
}
