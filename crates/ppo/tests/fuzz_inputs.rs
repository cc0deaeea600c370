//! Issue 9: a property-based fuzz of what users and files feed the program. Config text
//! with random fields set to hostile values, and checkpoints with random bytes or
//! metadata values replaced, must never panic and never allocate more than a bound.

use proptest::prelude::*;
use reppo_ppo::checkpoint;
use reppo_ppo::{Learner, TrainConfig};
use std::path::Path;

mod common;
use common::peak_of;

/// Values that broke promises before: zero, negative, huge, not finite, wrong type.
const NASTY: &[&str] = &[
    "0",
    "-1",
    "1",
    "2",
    "1e-30",
    "1e308",
    "-1e308",
    "3e38",
    "nan",
    "inf",
    "-inf",
    "4611686018427387904",
    "18446744073709551615",
    "-9223372036854775808",
    "100000",
    "\"x\"",
    "true",
    "[]",
    "{}",
    "0.5",
    "1e9",
];

/// What a valid input may allocate at most (the biggest accepted config's learner is
/// bounded by the documented limits; these tests build nothing that large).
const BOUND: usize = 256 << 20;

fn valid_checkpoint() -> Vec<u8> {
    let mut cfg = TrainConfig::default();
    cfg.ppo.num_envs = 2;
    let l = Learner::new(cfg.clone()).unwrap();
    let s = l.state();
    checkpoint::to_bytes(&cfg, l.model(), Some(l.adam()), Some((&s, l.hidden())))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, .. ProptestConfig::default() })]

    #[test]
    fn config_text_never_panics(picks in prop::collection::vec((0usize..400, 0usize..NASTY.len()), 1..4)) {
        let base = TrainConfig::default().to_toml();
        let mut lines: Vec<String> = base.lines().map(String::from).collect();
        let fields: Vec<usize> = (0..lines.len()).filter(|&i| lines[i].contains(" = ")).collect();
        for (f, v) in &picks {
            let i = fields[f % fields.len()];
            let key = lines[i].split(" = ").next().unwrap().to_string();
            lines[i] = format!("{key} = {}", NASTY[*v]);
        }
        let text = lines.join("\n");
        let ((), peak) = peak_of(|| {
            if let Ok(cfg) = TrainConfig::from_toml(&text) {
                // An accepted config builds its world and network without panicking.
                let _ = reppo_nn::param_count(&cfg.net_config()).unwrap();
                let _ = reppo_sim::UavEnv::new(&cfg.sim, 7);
            }
        });
        prop_assert!(peak < BOUND, "{peak} bytes for\n{text}");
    }

    #[test]
    fn checkpoint_bytes_never_panic(edits in prop::collection::vec((any::<u32>(), any::<u8>()), 1..8)) {
        let mut bytes = valid_checkpoint();
        let n = u64::from_le_bytes(bytes[..8].try_into().unwrap()) as usize;
        for (pos, b) in &edits {
            // Mostly the header (where lengths, shapes and offsets live).
            let i = if pos % 4 == 0 { *pos as usize % bytes.len() } else { *pos as usize % (8 + n) };
            bytes[i] = *b;
        }
        let ((), peak) = peak_of(|| {
            let _ = checkpoint::from_bytes(&bytes, Path::new("fuzz.safetensors"));
        });
        prop_assert!(peak < BOUND, "{peak} bytes");
    }

    #[test]
    fn checkpoint_metadata_values_never_panic(key in 0usize..5, value in 0usize..NASTY.len(), at in 0usize..2000) {
        let bytes = valid_checkpoint();
        let n = u64::from_le_bytes(bytes[..8].try_into().unwrap()) as usize;
        let mut header: serde_json::Value = serde_json::from_slice(&bytes[8..8 + n]).unwrap();
        let keys = ["train_config", "net_config", "trainer", "adam", "method"];
        let k = keys[key];
        let old = header["__metadata__"][k].as_str().unwrap().to_string();
        // Replace one number-looking token of the value with a nasty one.
        let starts: Vec<usize> = old.char_indices()
            .filter(|(i, c)| c.is_ascii_digit() && (*i == 0 || !old.as_bytes()[i - 1].is_ascii_alphanumeric()))
            .map(|(i, _)| i).collect();
        let new = if starts.is_empty() { NASTY[value].to_string() } else {
            let s = starts[at % starts.len()];
            let e = old[s..].find(|c: char| !(c.is_ascii_digit() || c == '.' || c == 'e')).map_or(old.len(), |e| s + e);
            format!("{}{}{}", &old[..s], NASTY[value], &old[e..])
        };
        header["__metadata__"][k] = serde_json::Value::String(new);
        let mut text = serde_json::to_string(&header).unwrap();
        while !text.len().is_multiple_of(8) { text.push(' '); }
        let mut out = (text.len() as u64).to_le_bytes().to_vec();
        out.extend_from_slice(text.as_bytes());
        out.extend_from_slice(&bytes[8 + n..]);
        let ((), peak) = peak_of(|| {
            if let Ok(ck) = checkpoint::from_bytes(&out, Path::new("fuzz.safetensors")) {
                if let (Some(adam), Some(state)) = (ck.adam, ck.learner) {
                    let _ = Learner::restore(ck.config, ck.model, adam, state, ck.hidden);
                }
            }
        });
        prop_assert!(peak < BOUND, "{peak} bytes");
    }
}
