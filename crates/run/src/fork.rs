//! A run continued under other PPO hyperparameters: what population-based training
//! (PBT) does when a trial takes over another's weights with mutated settings.

use crate::{
    logs, Run, RunError, CHECKPOINTS_DIR, CONFIG_FILE, EPISODES_FILE, LATEST_FILE, METRICS_FILE,
};
use reppo_ppo::checkpoint;
use reppo_ppo::io::write_atomic;
use reppo_ppo::TrainConfig;
use serde_json::Value;
use std::path::Path;

/// The settings a fork may change: they shape the optimisation from the next update on,
/// not the network, the environments, the rollout's size or the learner's saved state.
pub const FORKABLE: &[&str] = &[
    "learning_rate",
    "anneal_lr",
    "gamma",
    "gae_lambda",
    "clip_coef",
    "vf_coef",
    "ent_coef",
    "ent_coef_final",
    "max_grad_norm",
    "update_epochs",
    "seq_len",
    "seqs_per_minibatch",
    "norm_adv",
];

/// The first field (dotted path) in which `new` differs from `old` outside
/// `ppo.<FORKABLE>`, if any.
pub fn fixed_field_changed(old: &TrainConfig, new: &TrainConfig) -> Option<String> {
    let mut a = serde_json::to_value(old).expect("config serialises");
    let mut b = serde_json::to_value(new).expect("config serialises");
    for v in [&mut a, &mut b] {
        if let Some(ppo) = v.get_mut("ppo").and_then(Value::as_object_mut) {
            for f in FORKABLE {
                ppo.remove(*f);
            }
        }
        // `net` is derived from the method unless given: compare the resolved network.
        v["net"] = Value::Null;
    }
    if old.net_spec() != new.net_spec() {
        return Some("net".into());
    }
    first_difference(&a, &b, String::new())
}

fn first_difference(a: &Value, b: &Value, path: String) -> Option<String> {
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            let mut keys: Vec<&String> = x.keys().chain(y.keys()).collect();
            keys.sort();
            keys.dedup();
            keys.into_iter().find_map(|k| {
                let p = if path.is_empty() {
                    k.clone()
                } else {
                    format!("{path}.{k}")
                };
                match (x.get(k), y.get(k)) {
                    (Some(u), Some(v)) => first_difference(u, v, p),
                    _ => Some(p),
                }
            })
        }
        _ => (a != b).then_some(path),
    }
}

impl Run {
    /// Continues the run in `src` (its latest checkpoint and logs) in the new folder
    /// `dst` under `cfg`, which may differ from the run's config only in the PPO
    /// settings of [`FORKABLE`]; the learner's whole state (weights, optimiser, envs,
    /// generators, GRU states, step) carries over. `src` is only read.
    pub fn fork(src: &Path, cfg: TrainConfig, dst: &Path) -> Result<Run, RunError> {
        let cfg_path = src.join(CONFIG_FILE);
        let ck_path = crate::latest_checkpoint(src);
        for p in [&cfg_path, &ck_path] {
            if !p.exists() {
                return Err(RunError::NotARun {
                    dir: src.to_path_buf(),
                    missing: p.clone(),
                });
            }
        }
        cfg.validate().map_err(|source| RunError::Config {
            path: dst.join(CONFIG_FILE),
            source,
        })?;
        let ck = checkpoint::load(&ck_path)?;
        let mismatch = |reason: String| RunError::Mismatch {
            checkpoint: ck_path.clone(),
            config: cfg_path.clone(),
            reason,
        };
        if let Some(field) = fixed_field_changed(&ck.config, &cfg) {
            return Err(mismatch(format!(
                "a fork may change only ppo.{{{}}}, not `{field}`",
                FORKABLE.join(", ")
            )));
        }
        let state = ck
            .learner
            .ok_or_else(|| mismatch("it has no learner state (a weights-only snapshot?)".into()))?;
        let adam = ck
            .adam
            .ok_or_else(|| mismatch("it has no optimiser state".into()))?;
        if dst.exists()
            && std::fs::read_dir(dst)
                .map_err(RunError::io("cannot read", dst))?
                .next()
                .is_some()
        {
            return Err(RunError::NotEmpty {
                dir: dst.to_path_buf(),
                files: vec!["(not empty)".into()],
            });
        }
        let ckdir = dst.join(CHECKPOINTS_DIR);
        std::fs::create_dir_all(&ckdir).map_err(RunError::io("cannot create", &ckdir))?;
        for f in [
            METRICS_FILE,
            EPISODES_FILE,
            "tb/events.out.tfevents.0.reppo",
        ] {
            let from = src.join(f);
            if from.exists() {
                let to = dst.join(f);
                if let Some(parent) = to.parent() {
                    std::fs::create_dir_all(parent)
                        .map_err(RunError::io("cannot create", parent))?;
                }
                let bytes = std::fs::read(&from).map_err(RunError::io("cannot read", &from))?;
                write_atomic(&to, &bytes)?;
            }
        }
        for (f, header) in [
            (METRICS_FILE, reppo_ppo::UpdateMetrics::csv_header()),
            (
                EPISODES_FILE,
                reppo_ppo::EpisodeRecord::CSV_HEADER.to_string(),
            ),
        ] {
            if !dst.join(f).exists() {
                let mut file = logs::create_csv(&dst.join(f), &header)?;
                std::io::Write::flush(&mut file)
                    .map_err(RunError::io("cannot write", dst.join(f)))?;
            }
        }
        checkpoint::save(
            &ckdir.join(LATEST_FILE),
            &cfg,
            &ck.model,
            Some(&adam),
            Some((&state, &ck.hidden)),
        )?;
        write_atomic(&dst.join(CONFIG_FILE), cfg.to_toml().as_bytes())?;
        Run::resume_with_threads(dst, Some(cfg.threads))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_ppo_hyperparameters_may_change() {
        let old = TrainConfig::default();
        let mut new = old.clone();
        new.ppo.learning_rate *= 3.0;
        new.ppo.ent_coef = 0.01;
        assert_eq!(fixed_field_changed(&old, &new), None);
        new.seed += 1;
        assert_eq!(fixed_field_changed(&old, &new).as_deref(), Some("seed"));
        let mut new = old.clone();
        new.ppo.num_envs = 8;
        assert_eq!(
            fixed_field_changed(&old, &new).as_deref(),
            Some("ppo.num_envs")
        );
        let mut new = old.clone();
        new.sim.sensor.rays = 9;
        assert_eq!(
            fixed_field_changed(&old, &new).as_deref(),
            Some("sim.sensor.rays")
        );
    }

    #[test]
    fn a_fork_continues_the_run_under_the_new_learning_rate() {
        let tmp = tempfile::tempdir().unwrap();
        let mut cfg = TrainConfig {
            total_steps: 4 * 16 * 16,
            eval_episodes: 0,
            ..TrainConfig::default()
        };
        cfg.ppo.num_steps = 16;
        let mut a = Run::create(cfg.clone(), &tmp.path().join("a")).unwrap();
        a.step().unwrap();
        a.step().unwrap();
        a.save_checkpoint().unwrap();
        let mut faster = cfg.clone();
        faster.ppo.learning_rate = 1e-3;
        let mut b = Run::fork(&tmp.path().join("a"), faster, &tmp.path().join("b")).unwrap();
        assert_eq!(b.global_step(), a.global_step());
        let p = b.step().unwrap();
        assert_eq!(p.metrics.update, 3);
        assert_eq!(p.metrics.learning_rate, 1e-3);
        assert_eq!(
            logs::read_metrics(b.dir()).unwrap().1.len(),
            3,
            "the logs came along"
        );
        // Same hyperparameters: the fork is the run itself, continued.
        let same = Run::fork(&tmp.path().join("a"), cfg.clone(), &tmp.path().join("c"));
        let mut c = same.unwrap();
        c.train(|_| true).unwrap();
        a.train(|_| true).unwrap();
        assert_eq!(
            std::fs::read(c.dir().join("checkpoints/latest.safetensors")).unwrap(),
            std::fs::read(a.dir().join("checkpoints/latest.safetensors")).unwrap()
        );
        let mut other = cfg;
        other.seed = 99;
        let e = Run::fork(&tmp.path().join("a"), other, &tmp.path().join("d"))
            .err()
            .unwrap();
        assert!(e.to_string().contains("`seed`"), "{e}");
    }
}
