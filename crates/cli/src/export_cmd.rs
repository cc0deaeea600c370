//! `reppo export`: a trained policy as an ONNX model.

use anyhow::{bail, Result};
use clap::Args;
use reppo_run::check_output_path;
use std::path::PathBuf;

/// Options of `reppo export`.
#[derive(Args)]
pub struct ExportArgs {
    /// Run folder.
    #[arg(long)]
    run: PathBuf,
    /// Checkpoint (default: the run's checkpoints/latest.safetensors).
    #[arg(long)]
    checkpoint: Option<PathBuf>,
    /// The ONNX file to write (inputs obs [N, obs_dim] and, with memory, h [N, hidden];
    /// outputs mean, log_std and h_out; opset 17).
    #[arg(long)]
    onnx: PathBuf,
}

/// Runs `reppo export`.
pub fn run(a: ExportArgs) -> Result<()> {
    if !a.run.is_dir() {
        bail!("run folder {} does not exist", a.run.display());
    }
    let path = a
        .checkpoint
        .unwrap_or_else(|| reppo_run::latest_checkpoint(&a.run));
    let ck = reppo_ppo::checkpoint::load(&path)?;
    check_output_path(&a.onnx)?;
    reppo_export::export_onnx(&ck, &a.onnx)?;
    eprintln!(
        "wrote {} ({} actor of {}, opset {})",
        a.onnx.display(),
        ck.method,
        path.display(),
        reppo_export::OPSET
    );
    Ok(())
}
