//! `reppo models`: the pretrained models there are, each with its card's summary and the
//! score of the world it is for.

use anyhow::{Context, Result};
use reppo_run::models::{available_models, model_dir, ModelCard, CARD_FILE};

/// Runs `reppo models`: the pretrained models, then the hand-written pilots.
pub fn run() -> Result<()> {
    pretrained()?;
    println!("\nhand-written pilots (--policy NAME; no training, no files):");
    for name in reppo_pilots::PILOTS {
        println!(
            "{name:<12} {}",
            reppo_pilots::pilot_summary(name).unwrap_or_default()
        );
    }
    Ok(())
}

/// The pretrained models found, each with its card's summary and first score.
fn pretrained() -> Result<()> {
    let names = available_models();
    if names.is_empty() {
        println!(
            "no pretrained models found (looked in {})",
            reppo_run::models::model_roots()
                .iter()
                .map(|p| p.display().to_string())
                .collect::<Vec<_>>()
                .join(", ")
        );
        return Ok(());
    }
    for name in names {
        let dir = model_dir(&name)?;
        let path = dir.join(CARD_FILE);
        let card: ModelCard = serde_json::from_str(
            &std::fs::read_to_string(&path)
                .with_context(|| format!("cannot read {}", path.display()))?,
        )
        .with_context(|| format!("{} is not a model card", path.display()))?;
        println!("{name:<12} {}", card.summary);
        if let Some(e) = card.evaluations.first() {
            println!(
                "{:<12} {}: success {:.2} [{:.2}, {:.2}], SPL {:.2} ({} episodes; {}/card.md)",
                "",
                e.world,
                e.success_rate,
                e.success_wilson95[0],
                e.success_wilson95[1],
                e.spl,
                e.episodes,
                dir.display()
            );
        }
    }
    Ok(())
}
