//! `docs/LIMITS.md` is checked against the code: for every row of its config tables
//! whose range is numeric, a value just outside the range is refused with an error
//! naming that field.

use reppo_ppo::TrainConfig;
use serde_json::Value;

/// `(field, lo, lo_open, hi)` of each numeric row.
fn rows() -> Vec<(String, f64, bool, f64)> {
    let text = include_str!("../../../docs/LIMITS.md");
    let mut out = Vec::new();
    for line in text.lines().filter(|l| l.starts_with("| `")) {
        let cols: Vec<&str> = line.split('|').map(str::trim).collect();
        let field = cols[1].trim_matches('`').to_string();
        let range = cols[2].split_whitespace().collect::<Vec<_>>().join(" ");
        let parse = |s: &str| s.trim().trim_end_matches(',').parse::<f64>().ok();
        if let Some((lo, rest)) = range.split_once("..=") {
            let hi = rest.split([' ', ',']).next().unwrap_or("");
            if let (Some(lo), Some(hi)) = (parse(lo), parse(hi)) {
                out.push((field, lo, false, hi));
            }
        } else if range.starts_with('[') || range.starts_with('(') {
            let open = range.starts_with('(');
            let inner = &range[1..range.find(']').unwrap_or(1)];
            if let Some((lo, hi)) = inner.split_once(',') {
                if let (Some(lo), Some(hi)) = (parse(lo), parse(hi)) {
                    out.push((field, lo, open, hi));
                }
            }
        }
    }
    out
}

fn refused_naming(field: &str, value: f64) -> bool {
    let mut v = serde_json::to_value(TrainConfig::default()).unwrap();
    let mut at = &mut v;
    let parts: Vec<&str> = field.split('.').collect();
    for p in &parts[..parts.len() - 1] {
        at = &mut at[*p];
    }
    let is_int = at[parts[parts.len() - 1]].is_u64() || field == "threads";
    at[parts[parts.len() - 1]] = if is_int {
        if value < 0.0 {
            return true; // a negative count cannot even be written in the config's type
        }
        Value::from(value as u64)
    } else {
        serde_json::Number::from_f64(value).map_or(Value::Null, Value::Number)
    };
    match serde_json::from_value::<TrainConfig>(v) {
        Err(_) => true, // not even the field's type
        Ok(cfg) => cfg.validate().is_err_and(|e| e.field == field),
    }
}

#[test]
fn every_documented_range_is_the_code_s() {
    let rows = rows();
    assert!(
        rows.len() > 40,
        "the tables were not found ({} rows)",
        rows.len()
    );
    for (field, lo, open, hi) in rows {
        let above = if hi.fract() == 0.0 && hi >= 1.0 {
            hi + 1.0
        } else {
            hi * 1.5 + 0.5
        };
        assert!(
            refused_naming(&field, above),
            "{field} = {above} (above {hi}) was not refused"
        );
        let below = if open {
            lo
        } else {
            lo - (lo.abs() * 0.5).max(1e-3)
        };
        assert!(
            refused_naming(&field, below),
            "{field} = {below} (below {lo}) was not refused"
        );
    }
}
