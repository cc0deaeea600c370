//! `reppo view`: a self-contained HTML replay of traced or freshly flown episodes.

use crate::util::check_range;
use anyhow::{bail, Context, Result};
use clap::Args;
use reppo_ppo::io::write_atomic;
use reppo_run::check_output_path;
use reppo_sim::Trace;
use std::path::PathBuf;

/// Options of `reppo view`.
#[derive(Args)]
pub struct ViewArgs {
    /// Trace files to replay (`reppo env trace` or `reppo render` wrote them); repeatable.
    #[arg(long, conflicts_with_all = ["run", "model", "policy"])]
    trace: Vec<PathBuf>,
    /// Or a run (--run), a pretrained model (--model) or a hand-written pilot (--policy)
    /// flies fresh episodes.
    #[command(flatten)]
    fly: crate::render_cmd::FlyArgs,
    /// Episodes to fly with --run, --model or --policy (1 to 100).
    #[arg(long, default_value_t = 4)]
    episodes: usize,
    /// The HTML file to write.
    #[arg(long, default_value = "viewer.html")]
    out: PathBuf,
}

/// Reads one trace file, naming it in any error.
fn read_trace(path: &PathBuf) -> Result<Trace> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read trace {}", path.display()))?;
    let t: Trace = serde_json::from_str(&text)
        .with_context(|| format!("{} is not a reppo trace", path.display()))?;
    if t.schema != reppo_sim::trace::TRACE_SCHEMA {
        bail!(
            "{}: schema {:?}, expected {:?}",
            path.display(),
            t.schema,
            reppo_sim::trace::TRACE_SCHEMA
        );
    }
    Ok(t)
}

/// Runs `reppo view`.
pub fn run(a: ViewArgs) -> Result<()> {
    check_output_path(&a.out)?;
    let traces = if !a.trace.is_empty() {
        check_range("--trace", a.trace.len(), 1, reppo_viz::MAX_VIEWER_EPISODES)?;
        a.trace.iter().map(read_trace).collect::<Result<Vec<_>>>()?
    } else {
        check_range("--episodes", a.episodes, 1, reppo_viz::MAX_VIEWER_EPISODES)?;
        if !a.fly.given() {
            bail!("give --trace FILE, --run DIR or --policy NAME");
        }
        crate::render_cmd::fly_traces(&a.fly, a.episodes)?
    };
    let html = reppo_viz::viewer_html(&traces)?;
    write_atomic(&a.out, html.as_bytes())?;
    eprintln!(
        "wrote {} ({} episodes, {} kB); open it in a browser",
        a.out.display(),
        traces.len(),
        html.len() / 1024
    );
    Ok(())
}
