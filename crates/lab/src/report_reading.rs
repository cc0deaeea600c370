//! The reading of the reproduction report: each of the paper's claims with our two
//! estimates and a verdict (reproduced, same direction but not significant, tie,
//! reversed), from the tables' estimates; `results.json`'s `claims`.

use crate::report::{est_json, num, pct, Ctx, Sr, SPL};
use crate::stats::Estimate;
use reppo_ppo::Method;
use reppo_sim::ScenarioKind;
use serde_json::{json, Value};

fn verdict(a: &Estimate, b: &Estimate) -> &'static str {
    if a.clearly_above(b) {
        "reproduced (intervals separate)"
    } else if a.mean > b.mean {
        "same direction, not significant (intervals overlap)"
    } else if a.mean == b.mean {
        "tie"
    } else {
        "not reproduced (reversed)"
    }
}

/// Which way a claim's rate is better.
#[derive(Clone, Copy, PartialEq, Debug)]
enum Better {
    Higher,
    Lower,
}

/// One reading line, "claim: a vs b -> verdict", with the claimed-better side `a` always
/// printed first; for a lower-is-better rate (collisions) the verdict compares `b` to `a`.
fn claim_line(text: String, a: &Estimate, b: &Estimate, better: Better) -> (String, Value) {
    let v = match better {
        Better::Higher => verdict(a, b),
        Better::Lower => verdict(b, a),
    };
    let line = format!("- {text}: {} vs {} -> **{v}**", pct(a), pct(b));
    let json = json!({
        "claim": text, "a": est_json(a), "b": est_json(b),
        "better": if better == Better::Higher { "higher" } else { "lower" },
        "verdict": v,
    });
    (line, json)
}

/// The reading's lines and its claims as JSON.
pub(crate) fn reading(ctx: &Ctx<'_>, sr: &Sr, results: &Value) -> (Vec<String>, Value) {
    let mut lines = Vec::new();
    let mut claims = Vec::new();
    let mut claim = |text: String, a: &Estimate, b: &Estimate, better, lines: &mut Vec<String>| {
        let (line, json) = claim_line(text, a, b, better);
        lines.push(line);
        claims.push(json);
    };
    for s in [ScenarioKind::A, ScenarioKind::B] {
        let g = |m: Method, k| sr[&(s, m.name().to_string(), k)];
        lines.push(format!(
            "\n**{}, success rate (Table {}):**\n",
            s.title(),
            if s == ScenarioKind::A { 6 } else { 7 }
        ));
        for (a, b) in [
            (Method::RE_PPO, Method::OMI_PPO),
            (Method::RE_PPO, Method::DRPAR_PPO),
            (Method::OMI_PPO, Method::PPO),
            (Method::DRPAR_PPO, Method::PPO),
        ] {
            claim(
                format!("{} > {} in {}", a.label(), b.label(), s.title()),
                &g(a, 0),
                &g(b, 0),
                Better::Higher,
                &mut lines,
            );
        }
        lines.push(format!("\n**{}, collision rate:**\n", s.title()));
        for b in [Method::OMI_PPO, Method::DRPAR_PPO, Method::PPO] {
            claim(
                format!("RE-PPO collides less than {} in {}", b.label(), s.title()),
                &g(Method::RE_PPO, 2),
                &g(b, 2),
                Better::Lower,
                &mut lines,
            );
        }
    }
    for (s, key) in [(ScenarioKind::A, "table4"), (ScenarioKind::B, "table5")] {
        lines.push(format!(
            "\n**{}, reward combinations at the final budget (Table {}):**\n",
            s.title(),
            if s == ScenarioKind::A { 4 } else { 5 }
        ));
        let last = results[key]
            .as_array()
            .and_then(|v| v.last())
            .cloned()
            .unwrap_or(Value::Null);
        let get = |n: &str| -> Estimate {
            let v = &last[n];
            Estimate {
                mean: v["mean"].as_f64().unwrap_or(f64::NAN),
                lo: v["lo"].as_f64().unwrap_or(f64::NAN),
                hi: v["hi"].as_f64().unwrap_or(f64::NAN),
                seeds: v["seeds"].as_u64().unwrap_or(0) as usize,
            }
        };
        for (a, b) in [("ASN", "AS"), ("AS", "AN"), ("AN", "SN")] {
            claim(
                format!("{a} > {b} in {}", s.title()),
                &get(a),
                &get(b),
                Better::Higher,
                &mut lines,
            );
        }
    }
    let a = sr[&(ScenarioKind::A, "re-ppo".to_string(), 0)];
    let b = sr[&(ScenarioKind::B, "re-ppo".to_string(), 0)];
    lines.push(String::new());
    lines.push(format!(
        "Absolute level: RE-PPO reaches {} in A (paper 82%) and {} in B (paper 79%) after {} and {} steps. Intervals with only {} seeds are wide; a claim marked 'not significant' needs more seeds (`--seeds`) to decide.",
        pct(&a),
        pct(&b),
        ctx.cfg.budget(ScenarioKind::A),
        ctx.cfg.budget(ScenarioKind::B),
        ctx.cfg.seeds
    ));
    let row = |m: Method, s: ScenarioKind| {
        let k = m.name().to_string();
        format!(
            "{} {} (mean action {})",
            m.label(),
            pct(&sr[&(s, k.clone(), 3)]),
            pct(&sr[&(s, k, 0)])
        )
    };
    lines.push(String::new());
    lines.push(format!(
        "With sampled actions the success rates in B are: {}. Where sampling is far ahead, \
         the mean-action policy loops until the step limit (its timeouts), so part of the \
         gap between methods and seeds is the evaluation protocol rather than learning.",
        Method::ALL
            .iter()
            .map(|m| row(*m, ScenarioKind::B))
            .collect::<Vec<_>>()
            .join("; ")
    ));
    // Beyond the paper: what attention and the progressive reward change, and where the
    // ceiling and floor lie.
    lines.push("\n**Beyond the paper (success rate and SPL, mean action):**\n".into());
    for s in [ScenarioKind::A, ScenarioKind::B, ScenarioKind::City] {
        let get = |k: &str, i: usize| sr.get(&(s, k.to_string(), i)).copied();
        if let (Some(a), Some(b)) = (get("re-ppo-attn", 0), get("re-ppo", 0)) {
            claim(
                format!("RE-PPO-Attn > RE-PPO in {}", s.title()),
                &a,
                &b,
                Better::Higher,
                &mut lines,
            );
        }
        if let (Some(a), Some(b)) = (get("re-ppo-ASNP", 0), get("re-ppo", 0)) {
            claim(
                format!("RE-PPO with ASNP > with ASN in {}", s.title()),
                &a,
                &b,
                Better::Higher,
                &mut lines,
            );
        }
        if let (Some(a), Some(b)) = (get("re-ppo-ASNP", SPL), get("re-ppo", SPL)) {
            claim(
                format!(
                    "RE-PPO with ASNP flies shorter paths (SPL) than with ASN in {}",
                    s.title()
                ),
                &a,
                &b,
                Better::Higher,
                &mut lines,
            );
        }
        if let (Some(o), Some(r), Some(m)) = (
            get("astar-oracle", SPL),
            get("reactive", 0),
            get("re-ppo", 0),
        ) {
            lines.push(format!(
                "- {}: the oracle's SPL is {} (its ceiling); the reactive rule succeeds in {} and RE-PPO in {}.",
                s.title(),
                num(&o),
                pct(&r),
                pct(&m)
            ));
        }
    }
    (lines, Value::Array(claims))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn est(mean: f64, lo: f64, hi: f64) -> Estimate {
        Estimate {
            mean,
            lo,
            hi,
            seeds: 3,
        }
    }

    #[test]
    fn collision_claims_print_re_ppo_first_regression() {
        // The first full report printed "RE-PPO collides less than PPO: <PPO's rate> vs
        // <RE-PPO's rate>", the two sides swapped.
        let re_ppo = est(0.01, 0.0, 0.03);
        let ppo = est(0.0, 0.0, 0.0);
        let (line, json) = claim_line("RE-PPO collides less".into(), &re_ppo, &ppo, Better::Lower);
        assert_eq!(
            line,
            "- RE-PPO collides less: 1% [0, 3] vs 0% [0, 0] -> **not reproduced (reversed)**"
        );
        assert_eq!(json["a"]["mean"], 0.01);
        let (line, _) = claim_line("x".into(), &ppo, &re_ppo, Better::Lower);
        assert!(line.ends_with("**same direction, not significant (intervals overlap)**"));
        let (line, _) = claim_line(
            "x".into(),
            &est(0.0, 0.0, 0.01),
            &est(0.2, 0.1, 0.3),
            Better::Lower,
        );
        assert!(
            line.ends_with("**reproduced (intervals separate)**"),
            "{line}"
        );
    }

    #[test]
    fn success_claims_compare_higher_is_better() {
        let (line, _) = claim_line(
            "x".into(),
            &est(0.9, 0.8, 0.95),
            &est(0.5, 0.4, 0.6),
            Better::Higher,
        );
        assert!(
            line.ends_with("**reproduced (intervals separate)**"),
            "{line}"
        );
        let (line, _) = claim_line(
            "x".into(),
            &est(0.5, 0.4, 0.6),
            &est(0.9, 0.8, 0.95),
            Better::Higher,
        );
        assert!(line.ends_with("**not reproduced (reversed)**"), "{line}");
    }
}
