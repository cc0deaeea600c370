//! The training options every front end offers (`reppo train`'s flags, `reppo.train`'s
//! keywords) applied to a config: one rule, so a run made from Python and one made from
//! the command line with the same options have the same config, byte for byte.

use crate::world::resolve_world_kind;
use reppo_ppo::paper_budget;
use reppo_ppo::{Method, TrainConfig};
use reppo_sim::{ConfigError, RewardSet};

/// Config fields and the option names that set them (`--steps` on the command line,
/// `steps=` in Python): an error in one of these fields is told in terms of its option.
pub const TRAIN_OPTIONS: &[(&str, &str)] = &[
    ("total_steps", "steps"),
    ("seed", "seed"),
    ("eval_seed", "eval_seed"),
    ("threads", "threads"),
    ("eval_episodes", "eval_episodes"),
    ("method", "method"),
    ("scenario", "scenario"),
    ("scene.file", "scene"),
    ("reward.set", "rewards"),
    ("recipe", "recipe"),
    ("worlds", "worlds"),
    ("ppo.precision", "precision"),
    ("init_from", "init_from"),
];

/// The option that sets config field `field`, if one does.
pub fn option_of(field: &str) -> Option<&'static str> {
    TRAIN_OPTIONS
        .iter()
        .find(|(f, _)| *f == field)
        .map(|(_, o)| *o)
}

/// Options over a base config; `None` leaves the base's value.
#[derive(Clone, Debug, Default)]
pub struct TrainOptions {
    /// `a`, `b`, `city`, ... (any case). Without a base config it also sets the
    /// scenario's defaults and the paper's budget; with one, only the scenario. With
    /// neither a scenario nor a scene nor a base: [`crate::DEFAULT_SCENARIO`].
    pub scenario: Option<String>,
    /// A scene file (`docs/SCENES.md`): sets `scenario = "scene"` and copies the scene
    /// into the config (without a base config also the defaults and B's budget).
    pub scene: Option<std::path::PathBuf>,
    /// `re-ppo`, `omi-ppo`, `drpar-ppo`, `ppo`, ... (sets its network, dropping the
    /// base's `[net]`).
    pub method: Option<String>,
    /// `ASN`, `AS`, `AN`, `SN` or `ASNP`.
    pub rewards: Option<String>,
    /// A recipe ([`crate::recipe`]): a built-in name (`paper`, `sb3`) or a `.toml` file,
    /// laid over the base config (or the scenario's defaults) before the other options:
    /// its learner settings replace the base's, the base's world stays.
    pub recipe: Option<String>,
    /// Environment steps.
    pub steps: Option<u64>,
    /// Training seed.
    pub seed: Option<u64>,
    /// Seed of the final evaluation.
    pub eval_seed: Option<u64>,
    /// Threads (change no result).
    pub threads: Option<usize>,
    /// Evaluation episodes at the end.
    pub eval_episodes: Option<usize>,
    /// A mixture file ([`crate::mixture_file`]): the run trains in its worlds, each
    /// episode in one drawn by weight. Not with `scenario` or `scene`.
    pub worlds: Option<std::path::PathBuf>,
    /// `f32` or `bf16`: the arithmetic of the learner's products
    /// (`reppo_ppo::PpoConfig::precision`).
    pub precision: Option<String>,
    /// A run folder or checkpoint file whose network the run starts from
    /// (`TrainConfig::init_from`).
    pub init_from: Option<String>,
}

impl TrainOptions {
    /// The option among these that set config field `field`, or `None` when the field's
    /// value came from the base config or the defaults. An error is told in terms of the
    /// option only when the user gave that option (regression: `total_steps = 0` in a
    /// config file was reported as "invalid --steps 0").
    pub fn given_option(&self, field: &str) -> Option<&'static str> {
        let option = option_of(field)?;
        let given = match option {
            "steps" => self.steps.is_some(),
            "seed" => self.seed.is_some(),
            "eval_seed" => self.eval_seed.is_some(),
            "threads" => self.threads.is_some(),
            "eval_episodes" => self.eval_episodes.is_some(),
            "method" => self.method.is_some(),
            "scenario" => self.scenario.is_some(),
            "scene" => self.scene.is_some(),
            "rewards" => self.rewards.is_some(),
            "recipe" => self.recipe.is_some(),
            "worlds" => self.worlds.is_some(),
            "precision" => self.precision.is_some(),
            "init_from" => self.init_from.is_some(),
            _ => false,
        };
        given.then_some(option)
    }

    /// What resolving a recipe together with a method did, in a sentence for the user
    /// (`None` unless both are given): which recipe the method trains under and that it
    /// keeps the recipe's network in its own observation mode.
    pub fn recipe_note(&self) -> Option<String> {
        let (name, m) = (self.recipe.as_deref()?, self.method.as_deref()?);
        let m = Method::parse(m).ok()?;
        let r = crate::recipe::Recipe::for_method(name, m).ok()?;
        let sets_net = r.table.contains_key("net");
        Some(if r.name != name {
            format!(
                "recipe `{name}` with method {}: trained under `{}`, the recipe's variant for memoryless methods{}",
                m.name(),
                r.name,
                if sets_net { ", with its network in the method's own observation mode" } else { "" }
            )
        } else if sets_net {
            format!(
                "recipe `{name}` with method {}: the recipe's network in the method's own observation mode",
                m.name()
            )
        } else {
            format!(
                "recipe `{name}` with method {}: the method's own network",
                m.name()
            )
        })
    }

    /// The config: `base` (or the defaults) with these options applied, validated.
    /// The error's field is the config field; [`option_of`] names the option.
    pub fn resolve(&self, base: Option<TrainConfig>) -> Result<TrainConfig, ConfigError> {
        let from_file = base.is_some();
        let mut cfg = base.unwrap_or_default();
        // The world by the one rule of every front end (`crate::world`); the scenario
        // and scene conflict is told before a scene file is read.
        let kind =
            crate::world::requested_scenario(self.scenario.as_deref(), self.scene.is_some())?;
        let scene = self
            .scene
            .as_deref()
            .map(reppo_sim::Scene::load)
            .transpose()?;
        if from_file {
            cfg.sim = resolve_world_kind(Some(cfg.sim), kind, scene);
        } else {
            // Without a base config: the world's defaults and the paper's budget for it.
            let set = cfg.sim.reward.set;
            cfg.sim = resolve_world_kind(None, kind, scene);
            cfg.sim.reward.set = set;
            cfg.total_steps = paper_budget(cfg.sim.scenario);
        }
        if let Some(path) = &self.worlds {
            if self.scenario.is_some() || self.scene.is_some() {
                return Err(ConfigError::new(
                    "worlds",
                    path.display(),
                    "a mixture names its own worlds; give it without a scenario or a scene",
                ));
            }
            let mix = crate::mixture_file::load_mixture_option(path)?;
            if !from_file {
                cfg.total_steps = paper_budget(mix.first().scenario);
            }
            cfg.set_worlds(mix);
        }
        let method = self.method.as_deref().map(Method::parse).transpose()?;
        match (&self.recipe, method) {
            // A recipe and a method: the one rule of the CLI, Python and the study
            // (`Recipe::for_method`), which `recipe_note` tells the user.
            (Some(name), Some(m)) => {
                cfg = crate::recipe::Recipe::for_method(name, m)?.apply_for_method(&cfg, m)?;
            }
            (Some(name), None) => cfg = crate::recipe::Recipe::load(name)?.apply(&cfg)?,
            (None, Some(m)) => {
                cfg.method = m;
                cfg.net = None;
            }
            (None, None) => {}
        }
        if let Some(p) = &self.precision {
            cfg.ppo.precision = reppo_ppo::Precision::parse(p)?;
        }
        if let Some(r) = &self.rewards {
            cfg.sim.reward.set = RewardSet::parse(r)?;
        }
        if let Some(s) = self.steps {
            cfg.total_steps = s;
        }
        if let Some(s) = self.seed {
            cfg.seed = s;
        }
        if let Some(s) = self.eval_seed {
            cfg.eval_seed = s;
        }
        if let Some(t) = self.threads {
            cfg.threads = t;
        }
        if let Some(e) = self.eval_episodes {
            cfg.eval_episodes = e;
        }
        if let Some(p) = &self.init_from {
            cfg.init_from = Some(p.clone());
        }
        if let (Some(mix), Some(_)) = (&mut cfg.worlds, &self.rewards) {
            // The reward set is the option's in every world of a mixture.
            let set = cfg.sim.reward.set;
            mix.entries.iter_mut().for_each(|e| e.sim.reward.set = set);
        }
        cfg.validate()?;
        // A config from the command line or Python is where a run is made: its world
        // must be able to place a start and a target.
        match &cfg.worlds {
            Some(mix) => mix.check_feasible()?,
            None => cfg.sim.check_feasible().map_err(|e| e.within("sim"))?,
        }
        Ok(cfg)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use reppo_sim::ScenarioKind;

    #[test]
    fn scenario_without_a_file_sets_its_defaults_and_budget() {
        let o = TrainOptions {
            scenario: Some("city".into()),
            rewards: Some("AS".into()),
            ..Default::default()
        };
        let cfg = o.resolve(None).unwrap();
        assert_eq!(cfg.sim.scenario, ScenarioKind::City);
        assert_eq!(cfg.total_steps, reppo_ppo::paper_budget(ScenarioKind::City));
        assert_eq!(cfg.sim.reward.set, RewardSet::parse("AS").unwrap());
    }

    #[test]
    fn no_scenario_no_scene_no_file_is_the_default_scenario_with_its_budget() {
        let cfg = TrainOptions::default().resolve(None).unwrap();
        assert_eq!(cfg.sim.scenario, crate::DEFAULT_SCENARIO);
        assert_eq!(cfg.total_steps, paper_budget(crate::DEFAULT_SCENARIO));
    }

    #[test]
    fn a_scene_with_another_scenario_is_refused_before_the_file_is_read() {
        let o = TrainOptions {
            scenario: Some("city".into()),
            scene: Some("no/such/scene.toml".into()),
            ..Default::default()
        };
        let e = o.resolve(None).unwrap_err();
        assert_eq!(
            (e.field.as_str(), e.reason.as_str()),
            ("scenario", crate::SCENE_CONFLICT)
        );
    }

    #[test]
    fn scenario_over_a_file_keeps_the_file_values() {
        let mut base = TrainConfig {
            total_steps: 4096,
            ..Default::default()
        };
        base.sim.sensor.rays = 9;
        let o = TrainOptions {
            scenario: Some("b".into()),
            ..Default::default()
        };
        let cfg = o.resolve(Some(base)).unwrap();
        assert_eq!((cfg.total_steps, cfg.sim.sensor.rays), (4096, 9));
        assert_eq!(cfg.sim.scenario, ScenarioKind::B);
    }

    #[test]
    fn a_bad_option_names_its_field() {
        let o = TrainOptions {
            steps: Some(0),
            ..Default::default()
        };
        let e = o.resolve(None).unwrap_err();
        assert_eq!(option_of(&e.field), Some("steps"));
        let o = TrainOptions {
            method: Some("nope".into()),
            ..Default::default()
        };
        assert_eq!(
            option_of(&o.resolve(None).unwrap_err().field),
            Some("method")
        );
    }

    #[test]
    fn a_recipe_goes_over_the_scenario_and_under_the_flags() {
        let o = TrainOptions {
            scenario: Some("b".into()),
            recipe: Some("sb3".into()),
            steps: Some(4096),
            ..Default::default()
        };
        let cfg = o.resolve(None).unwrap();
        assert_eq!(cfg.sim.scenario, ScenarioKind::B);
        assert_eq!((cfg.ppo.gamma, cfg.total_steps), (0.99, 4096));
        assert!(cfg.net.is_some());
        // A method of the recipe's kind keeps the recipe's network, in its own state.
        let o = TrainOptions {
            method: Some("ppo".into()),
            ..o
        };
        let cfg = o.resolve(None).unwrap();
        let net = cfg.net.clone().unwrap();
        assert_eq!(
            (cfg.method, net.obs_mode),
            (Method::PPO, Method::PPO.obs_mode())
        );
        assert_eq!(net.body.kind, "mlp");
        assert_eq!(cfg.ppo.gamma, 0.99);
        // Over a config file: the file's world, the recipe's learner settings.
        let mut base = TrainConfig::default();
        base.sim.spawn.min_distance = 25.0;
        base.ppo.gamma = 0.5;
        let cfg = o.resolve(Some(base)).unwrap();
        assert_eq!((cfg.sim.spawn.min_distance, cfg.ppo.gamma), (25.0, 0.99));
        let bad = TrainOptions {
            recipe: Some("nope".into()),
            ..Default::default()
        };
        let e = bad.resolve(None).unwrap_err();
        assert_eq!(bad.given_option(&e.field), Some("recipe"));
    }

    #[test]
    fn steps_zero_in_a_config_file_is_not_blamed_on_the_steps_option() {
        let base = TrainConfig {
            total_steps: 0,
            ..Default::default()
        };
        let e = TrainOptions::default()
            .resolve(Some(base.clone()))
            .unwrap_err();
        assert_eq!(e.field, "total_steps");
        assert_eq!(TrainOptions::default().given_option(&e.field), None);
        let o = TrainOptions {
            steps: Some(0),
            ..Default::default()
        };
        let e = o.resolve(Some(base)).unwrap_err();
        assert_eq!(o.given_option(&e.field), Some("steps"));
    }

    /// Issue 41: `--recipe strong --method ppo` trained PPO with the recurrent recipe's
    /// minibatching (`seq_len = 32`) and the method's default network. Now the memoryless
    /// method takes the recipe's `-ppo` variant, with its network, and says so.
    #[test]
    fn a_recurrent_recipe_with_a_memoryless_method_takes_its_ppo_variant() {
        let o = TrainOptions {
            scenario: Some("b".into()),
            recipe: Some("strong".into()),
            method: Some("ppo".into()),
            ..Default::default()
        };
        let cfg = o.resolve(None).unwrap();
        let variant = crate::recipe::Recipe::load("strong-ppo")
            .unwrap()
            .apply(
                &TrainOptions {
                    scenario: Some("b".into()),
                    ..Default::default()
                }
                .resolve(None)
                .unwrap(),
            )
            .unwrap();
        assert_eq!(cfg.method, Method::PPO);
        assert_eq!(cfg.ppo, variant.ppo);
        assert_eq!(cfg.ppo.seq_len, 1);
        assert_eq!(cfg.net, variant.net);
        let note = o.recipe_note().unwrap();
        assert!(note.contains("`strong-ppo`"), "{note}");
        // DRPAR-PPO: the same recipe, its own (relative) state.
        let o = TrainOptions {
            method: Some("drpar-ppo".into()),
            ..o
        };
        let cfg = o.resolve(None).unwrap();
        assert_eq!(cfg.net.unwrap().obs_mode, Method::DRPAR_PPO.obs_mode());
    }

    /// A recipe file whose network is of another kind than the method's is refused, and
    /// the error names both the recipe and the method.
    #[test]
    fn a_recipe_of_another_body_kind_than_the_method_is_refused_naming_both() {
        let o = TrainOptions {
            recipe: Some("sb3".into()),
            method: Some("re-ppo".into()),
            ..Default::default()
        };
        let e = o.resolve(None).unwrap_err();
        assert_eq!(e.field, "recipe");
        assert_eq!(o.given_option(&e.field), Some("recipe"));
        let text = e.to_string();
        assert!(text.contains("sb3") && text.contains("re-ppo"), "{text}");
        // A recipe without a network (`paper`) leaves the method its own.
        let o = TrainOptions {
            recipe: Some("paper".into()),
            method: Some("ppo".into()),
            ..Default::default()
        };
        let cfg = o.resolve(None).unwrap();
        assert!(cfg.net.is_none() && cfg.method == Method::PPO);
    }
}
