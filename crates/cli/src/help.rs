//! Help texts that list what exists, generated from the registries (issue 41: the flags'
//! help had listed 5 of the 10 worlds, two of six recipes and none of the newer reward
//! sets or methods, because the lists were written by hand).

use reppo_sim::RewardSet;

/// `a, b or c` from names.
fn either(names: &[String]) -> String {
    match names.split_last() {
        None => String::new(),
        Some((last, [])) => last.clone(),
        Some((last, rest)) => format!("{} or {last}", rest.join(", ")),
    }
}

/// Every world a config's `scenario` can name, in registry order.
pub fn scenario_names() -> Vec<String> {
    reppo_sim::world::registered_worlds()
        .iter()
        .map(|w| w.name().to_string())
        .collect()
}

/// The learner's methods.
pub fn method_names() -> Vec<String> {
    reppo_ppo::config::METHODS
        .iter()
        .map(|m| m.name.to_string())
        .collect()
}

/// The built-in recipes.
pub fn recipe_names() -> Vec<String> {
    reppo_run::recipe::BUILTIN_RECIPES
        .iter()
        .map(|(n, _)| n.to_string())
        .collect()
}

/// The hand-written pilots.
pub fn pilot_names() -> Vec<String> {
    reppo_pilots::PILOTS.iter().map(|p| p.to_string()).collect()
}

/// `--scenario`'s list: "a, b, city, ... or blocks, any case".
pub fn scenarios() -> String {
    format!("{}, any case", either(&scenario_names()))
}

/// `--scenario` of `reppo train`.
pub fn train_scenario() -> String {
    format!(
        "Scenario: {} (sets its defaults and the paper's budget; default b, or `scene` when \
         --scene is given; `reppo env worlds` describes each)",
        scenarios()
    )
}

/// `--scenario` of the `reppo env` subcommands.
pub fn env_scenario(default: &str) -> String {
    format!("{} ({default})", scenarios())
}

/// `--method`.
pub fn method() -> String {
    format!(
        "Method: {} (sets its network, dropping a [net] table of --config)",
        either(&method_names())
    )
}

/// `--rewards`: the letters and the paper's four combinations.
pub fn rewards() -> String {
    let letters: Vec<String> = RewardSet::LETTERS
        .iter()
        .map(|(c, term)| format!("{c} ({term})"))
        .collect();
    format!(
        "Reward combination: letters of {}, any order and case; the paper's ASN, AS, AN \
         and SN, and ASNP with the progress term",
        either(&letters)
    )
}

/// `--recipe` of `reppo train`.
pub fn recipe() -> String {
    format!(
        "A recipe of learner settings laid over --config or the scenario's defaults (its \
         settings replace the file's; flags override it): {} (built in; `paper` is the \
         defaults, `sb3` Stable-Baselines3's common settings, docs/LEARNER.md the rest), or a \
         recipe file (.toml; `recipes/` in the repository)",
        either(&recipe_names())
    )
}

/// `--recipe` of `reppo bench train` and `reppo study`.
pub fn recipe_short(what: &str) -> String {
    format!(
        "{what}: a built-in recipe ({}) or a recipe file (.toml)",
        either(&recipe_names())
    )
}

/// `--policy`.
pub fn policy() -> String {
    format!(
        "A hand-written pilot instead of a run: {} (`reppo models` describes each)",
        either(&pilot_names())
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn either_joins_with_or() {
        let s = |v: &[&str]| v.iter().map(|x| x.to_string()).collect::<Vec<_>>();
        assert_eq!(either(&s(&[])), "");
        assert_eq!(either(&s(&["a"])), "a");
        assert_eq!(either(&s(&["a", "b", "c"])), "a, b or c");
    }
}
