//! Recipes: named, partial training configs (`recipes/<name>.toml`) laid over a
//! scenario's defaults, so a set of learner settings found once (the paper's, the
//! Stable-Baselines3 parity settings, a searched recipe) is applied to any world with one
//! flag (`reppo train --recipe NAME`, `reppo.train(recipe=NAME)`).
//!
//! A recipe sets learner settings only: `method`, `net`, `ppo` and `total_steps`. It never
//! sets the world (`sim`), the seeds or the thread count, which are the run's own. The
//! order is: the config file (or the scenario's or scene's defaults), then the recipe,
//! whose settings replace the file's, then the flags. A method given with a recipe is
//! resolved by one rule ([`Recipe::for_method`], [`Recipe::apply_for_method`]): a
//! memoryless method takes the recipe's `-ppo` variant where one is built in, keeps the
//! recipe's network in its own observation mode, and a recipe whose network is of another
//! kind than the method's is refused (without a recipe, `--method` drops a config file's
//! `[net]` for the method's own).

use reppo_ppo::{Method, TrainConfig};
use reppo_sim::ConfigError;
use std::path::Path;

/// The recipes built into the binary, by name, with their TOML (the files of
/// `recipes/` in the repository).
pub const BUILTIN_RECIPES: &[(&str, &str)] = &[
    ("paper", include_str!("../../../recipes/paper.toml")),
    ("sb3", include_str!("../../../recipes/sb3.toml")),
    ("strong", include_str!("../../../recipes/strong.toml")),
    (
        "strong-ppo",
        include_str!("../../../recipes/strong-ppo.toml"),
    ),
    // `strong` plus the episodic novelty bonus: the learning aid its ablation kept
    // (docs/results/STRONG.md, "Learning aids"); the ablation arm's own file, so what
    // users get is exactly what was measured.
    (
        "strong-novelty",
        include_str!("../../../recipes/aids/strong-novelty.toml"),
    ),
    // `strong-ppo` plus the same bonus, which its own ablation kept for DRPAR-PPO and
    // PPO; named so that `reppo study --recipe strong-novelty` gives it to those methods.
    (
        "strong-novelty-ppo",
        include_str!("../../../recipes/aids/strong-ppo-novelty.toml"),
    ),
    // The fast-recipe search's selection (bench/fast, docs/results/fast/FAST.md): RE-PPO
    // with the novelty bonus, more success than `strong-novelty` within the same compute
    // and no less at equal steps on the rungs it was tested on. Its settings are the
    // search's `selection.toml` (a test holds them equal).
    ("fast", include_str!("../../../recipes/fast.toml")),
];

/// The top-level keys a recipe may set.
pub const RECIPE_KEYS: &[&str] = &["method", "net", "ppo", "total_steps"];

/// A parsed recipe.
#[derive(Clone, Debug, PartialEq)]
pub struct Recipe {
    /// Its name (a built-in name, or the file it was read from).
    pub name: String,
    /// Its settings.
    pub table: toml::Table,
}

impl Recipe {
    /// The built-in recipe `name`, or the recipe file at `name` when it ends in `.toml`.
    pub fn load(name: &str) -> Result<Recipe, ConfigError> {
        if name.ends_with(".toml") {
            let text = std::fs::read_to_string(Path::new(name))
                .map_err(|e| ConfigError::new("recipe", name, format!("cannot read it: {e}")))?;
            return Recipe::parse(name, &text);
        }
        let want = name.to_ascii_lowercase();
        match BUILTIN_RECIPES.iter().find(|(n, _)| *n == want) {
            Some((n, text)) => Recipe::parse(n, text),
            None => Err(ConfigError::new(
                "recipe",
                name,
                format!(
                    "expected one of {} or a recipe file (.toml)",
                    BUILTIN_RECIPES
                        .iter()
                        .map(|(n, _)| *n)
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            )),
        }
    }

    /// Parses recipe `text` (named `name` in errors), checking its keys.
    pub fn parse(name: &str, text: &str) -> Result<Recipe, ConfigError> {
        let table: toml::Table = toml::from_str(text).map_err(|e| {
            ConfigError::new(
                "recipe",
                name,
                format!("not TOML: {}", e.to_string().trim()),
            )
        })?;
        if let Some(k) = table.keys().find(|k| !RECIPE_KEYS.contains(&k.as_str())) {
            return Err(ConfigError::new(
                "recipe",
                name,
                format!(
                    "sets `{k}`; a recipe sets only {} (the world, seeds and threads are the run's own)",
                    RECIPE_KEYS.join(", ")
                ),
            ));
        }
        Ok(Recipe {
            name: name.to_string(),
            table,
        })
    }

    /// `cfg` with this recipe's settings laid over it (tables merged key by key), checked
    /// like a config file. The thread count is kept.
    pub fn apply(&self, cfg: &TrainConfig) -> Result<TrainConfig, ConfigError> {
        let bad = |reason: String| ConfigError::new("recipe", &self.name, reason);
        let toml::Value::Table(mut value) =
            toml::Value::try_from(cfg).map_err(|e| bad(e.to_string()))?
        else {
            return Err(bad("a config is a table".into()));
        };
        merge(&mut value, &self.table);
        let mut out: TrainConfig = toml::Value::Table(value)
            .try_into()
            .map_err(|e: toml::de::Error| bad(e.to_string().trim().to_string()))?;
        out.threads = cfg.threads;
        Ok(out)
    }
}

impl Recipe {
    /// Recipe `name` as it applies to method `m`: the one rule of `reppo train --recipe R
    /// --method M`, `reppo.train(recipe=, method=)` and `reppo study --recipe R`. A method
    /// with a memoryless (`mlp`) body takes the built-in recipe `<name>-ppo` where there is
    /// one (so `--recipe strong --method ppo` trains under `strong-ppo`), every other method
    /// `name` itself.
    pub fn for_method(name: &str, m: Method) -> Result<Recipe, ConfigError> {
        let memoryless_name = format!("{}-ppo", name.to_ascii_lowercase());
        let memoryless = m.body().kind == "mlp";
        if memoryless && BUILTIN_RECIPES.iter().any(|(n, _)| *n == memoryless_name) {
            Recipe::load(&memoryless_name)
        } else {
            Recipe::load(name)
        }
    }

    /// `cfg` with this recipe laid over it for method `m`: the recipe's learner settings
    /// and network, with the method and the method's own observation mode (what DRPAR
    /// means); a recipe without a network gives the method's default one. Refused, naming
    /// both, when the recipe's network body is not the method's kind: a recurrent recipe's
    /// minibatching (`seq_len = 32`) and network cannot stand for a memoryless method.
    pub fn apply_for_method(
        &self,
        cfg: &TrainConfig,
        m: Method,
    ) -> Result<TrainConfig, ConfigError> {
        let mut out = self.apply(cfg)?;
        let recipe_sets_net = self.table.contains_key("net");
        out.method = m;
        match (&mut out.net, recipe_sets_net) {
            (Some(net), true) => {
                if net.body.kind != m.body().kind {
                    return Err(ConfigError::new(
                        "recipe",
                        &self.name,
                        format!(
                            "its network body is `{}`, but method {} needs a `{}` body; give \
                             a recipe made for {} or leave the method to the recipe (`{}`)",
                            net.body.kind,
                            m.name(),
                            m.body().kind,
                            m.name(),
                            self.table
                                .get("method")
                                .and_then(|v| v.as_str())
                                .unwrap_or("its own"),
                        ),
                    ));
                }
                net.obs_mode = m.obs_mode();
            }
            // The recipe leaves the network to the method (`paper`): the method's own,
            // as `--method` gives without a recipe (a config file's [net] is dropped).
            _ => out.net = None,
        }
        Ok(out)
    }
}

/// Merges `over` into `base`: tables key by key, everything else replaced.
fn merge(base: &mut toml::Table, over: &toml::Table) {
    for (k, v) in over {
        match (base.get_mut(k), v) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) if k != "body" => merge(b, o),
            _ => {
                base.insert(k.clone(), v.clone());
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_builtin_recipe_applies_to_the_defaults() {
        for (name, _) in BUILTIN_RECIPES {
            let r = Recipe::load(name).unwrap();
            let cfg = r.apply(&TrainConfig::default()).unwrap();
            cfg.validate().unwrap();
        }
        let paper = Recipe::load("paper").unwrap();
        assert_eq!(
            paper.apply(&TrainConfig::default()).unwrap(),
            TrainConfig::default()
        );
    }

    /// `fast` is the search's selection as committed beside its results, setting for setting.
    #[test]
    fn the_fast_recipe_is_the_fast_searchs_selection() {
        let file = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../docs/results/fast/selection.toml"
        );
        let selection = Recipe::load(file).unwrap();
        let fast = Recipe::load("fast").unwrap();
        assert_eq!(fast.table, selection.table);
        let cfg = fast.apply(&TrainConfig::default()).unwrap();
        assert_eq!(cfg.method, Method::RE_PPO);
        assert_eq!(cfg.ppo.novelty_coef, 0.01);
    }

    /// A learning aid's ablation arm is its recipe plus the aid and nothing else, so the
    /// ablation measures the aid alone (and the file cannot drift from `strong`).
    #[test]
    fn the_novelty_aid_recipes_are_their_recipe_plus_the_bonus_only() {
        let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../recipes/aids/");
        for (file, base) in [
            ("strong-novelty.toml", "strong"),
            ("strong-ppo-novelty.toml", "strong-ppo"),
        ] {
            let aid = Recipe::load(&format!("{dir}{file}"))
                .unwrap()
                .apply(&TrainConfig::default())
                .unwrap();
            let mut plain = Recipe::load(base)
                .unwrap()
                .apply(&TrainConfig::default())
                .unwrap();
            assert_eq!(aid.ppo.novelty_coef, 0.01, "{file}");
            plain.ppo.novelty_coef = 0.01;
            assert_eq!(aid, plain, "{file}");
            // The schedule's arm is the aid's arm plus the schedule and nothing else.
            let anneal = format!("{dir}{}", file.replace(".toml", "-anneal.toml"));
            let annealed = Recipe::load(&anneal)
                .unwrap()
                .apply(&TrainConfig::default())
                .unwrap();
            assert_eq!(annealed.ppo.novelty_coef_final, Some(0.0), "{anneal}");
            plain.ppo.novelty_coef_final = Some(0.0);
            assert_eq!(annealed, plain, "{anneal}");
        }
    }

    #[test]
    fn the_sb3_recipe_is_sb3s_settings_and_network() {
        let cfg = Recipe::load("sb3")
            .unwrap()
            .apply(&TrainConfig::default())
            .unwrap();
        let p = &cfg.ppo;
        assert_eq!((p.num_envs, p.num_steps, p.seq_len), (8, 256, 1));
        assert_eq!(p.seq_len * p.seqs_per_minibatch, 512);
        assert_eq!((p.gamma, p.gae_lambda, p.learning_rate), (0.99, 0.95, 3e-4));
        assert_eq!((p.adam_eps, p.vf_coef), (1e-5, 1.0));
        let net = cfg.net.as_ref().unwrap();
        assert_eq!(
            (net.actor.clone(), net.critic.clone()),
            (vec![64, 64], vec![64, 64])
        );
        assert_eq!(net.body.kind, "mlp");
        assert_eq!(cfg.total_steps, 1_500_000);
    }

    #[test]
    fn a_recipe_may_not_set_the_world_or_the_seeds() {
        for key in ["sim", "seed", "eval_seed", "threads"] {
            let text = format!("{key} = 1\n");
            let e = Recipe::parse("mine.toml", &text).unwrap_err();
            assert_eq!(e.field, "recipe");
            assert!(e.reason.contains(key), "{e}");
        }
        let e = Recipe::load("strongest").unwrap_err();
        assert!(
            e.reason.contains("paper") && e.reason.contains("sb3"),
            "{e}"
        );
        let e = Recipe::parse("x", "[ppo]\nlearning_rate = 3e-4\nbogus = 1\n")
            .unwrap()
            .apply(&TrainConfig::default())
            .unwrap_err();
        assert!(e.to_string().contains("bogus"), "{e}");
    }
}
