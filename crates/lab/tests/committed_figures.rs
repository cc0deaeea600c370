//! Figures quoted by hand in the README and docs/SCENES.md are held against the committed
//! results (`docs/results/results.json`), and the study's Reading in STUDY.md against
//! its source `study_notes.md`, so a hand-copied number cannot drift from the data.
//!
//! Regression (issue 20.9): the README said DRPAR-PPO in B 68% [42, 87]; REPORT.md and
//! results.json say [42, 86]. Regression (issue 20.8): the Reading called the navigation
//! reward dense, which eq. 24 and the code contradict.

use serde_json::Value;

const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");

fn read(rel: &str) -> String {
    std::fs::read_to_string(format!("{ROOT}/{rel}")).unwrap_or_else(|e| panic!("{rel}: {e}"))
}

fn results() -> Value {
    serde_json::from_str(&read("docs/results/results.json")).unwrap()
}

/// `v` (an estimate: mean, lo, hi) at a JSON pointer.
fn est(r: &Value, pointer: &str) -> (f64, f64, f64) {
    let e = r
        .pointer(pointer)
        .unwrap_or_else(|| panic!("{pointer} is not in results.json"));
    let f = |k: &str| e[k].as_f64().unwrap_or_else(|| panic!("{pointer}/{k}"));
    (f("mean"), f("lo"), f("hi"))
}

/// `81% [56, 97]`, as the report writes an estimate (`reppo_lab::report::pct`).
fn pct_ci(e: (f64, f64, f64)) -> String {
    format!(
        "{:.0}% [{:.0}, {:.0}]",
        100.0 * e.0,
        100.0 * e.1,
        100.0 * e.2
    )
}

/// `81%`.
fn pct(e: (f64, f64, f64)) -> String {
    format!("{:.0}%", 100.0 * e.0)
}

fn assert_quotes(doc: &str, text: &str, expected: &[String]) {
    for q in expected {
        assert!(
            text.contains(q.as_str()),
            "{doc} should quote `{q}` (from docs/results/results.json)"
        );
    }
}

#[test]
fn readme_results_table_disagreed_with_results_json() {
    let r = results();
    let readme = read("README.md");
    let paper = [
        ("RE-PPO", "re-ppo", "82%", "79%"),
        ("OMI-PPO", "omi-ppo", "66%", "64%"),
        ("DRPAR-PPO", "drpar-ppo", "65%", "60%"),
        ("PPO", "ppo", "43%", "40%"),
    ];
    let mut expected: Vec<String> = paper
        .iter()
        .map(|(label, key, pa, pb)| {
            format!(
                "| {label} | {} ({pa}) | {} ({pb}) |",
                pct_ci(est(&r, &format!("/table6/{key}/success_rate"))),
                pct_ci(est(&r, &format!("/table7/{key}/success_rate")))
            )
        })
        .collect();
    // Sampled actions in B.
    expected.push(format!(
        "RE-PPO {}",
        pct_ci(est(&r, "/table7/re-ppo/sampled_success_rate"))
    ));
    for (label, key) in [
        ("OMI-PPO", "omi-ppo"),
        ("DRPAR-PPO", "drpar-ppo"),
        ("PPO", "ppo"),
    ] {
        expected.push(format!(
            "{label} {}",
            pct(est(&r, &format!("/table7/{key}/sampled_success_rate")))
        ));
    }
    // The reward combinations at the end of B's budget.
    let last = r["table5"].as_array().unwrap().len() - 1;
    let rewards: Vec<String> = [("ASN", "79%"), ("AS", "39%"), ("AN", "26%"), ("SN", "2%")]
        .iter()
        .map(|(set, paper)| {
            format!(
                "{} ({paper})",
                pct_ci(est(&r, &format!("/table5/{last}/{set}")))
            )
        })
        .collect();
    expected.push(format!("| success | {} |", rewards.join(" | ")));
    // Prose figures.
    expected.extend([
        format!(
            "(A {}, B {}, City {})",
            pct(est(&r, "/table6/reactive/success_rate")),
            pct(est(&r, "/table7/reactive/success_rate")),
            pct(est(&r, "/city/reactive/success_rate"))
        ),
        format!(
            "(best: DRPAR-PPO {})",
            pct_ci(est(&r, "/city/drpar-ppo/success_rate"))
        ),
        format!(
            "succeeds in {} of episodes",
            pct(est(&r, "/city/re-ppo/success_rate"))
        ),
        format!(
            "the B models zero-shot in {}",
            pct(est(&r, "/city/re-ppo-zero-shot-from-b/success_rate"))
        ),
        format!(
            "(B {} against {})",
            pct(est(&r, "/table7/re-ppo-attn/success_rate")),
            pct(est(&r, "/table7/re-ppo/success_rate"))
        ),
        format!("(B {})", pct(est(&r, "/table7/re-ppo-ASNP/success_rate"))),
    ]);
    // Prose wraps: compare with line breaks as spaces.
    let flat = readme.split_whitespace().collect::<Vec<_>>().join(" ");
    assert_quotes("README.md", &flat, &expected);
}

/// The lowest and highest mean success over the four learned methods in a scene, as
/// `0-11%`.
fn method_range(r: &Value, scene: &str) -> String {
    let means: Vec<f64> = ["re-ppo", "omi-ppo", "drpar-ppo", "ppo"]
        .iter()
        .map(|m| est(r, &format!("/zero_shot_scenes/{scene}/{m}/success_rate")).0)
        .collect();
    let lo = means.iter().cloned().fold(f64::INFINITY, f64::min);
    let hi = means.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    format!("{:.0}-{:.0}%", 100.0 * lo, 100.0 * hi)
}

#[test]
fn scenes_md_zero_shot_figures_disagreed_with_results_json() {
    let r = results();
    let scenes = read("docs/SCENES.md");
    let z = |s: &str, m: &str, what: &str| est(&r, &format!("/zero_shot_scenes/{s}/{m}/{what}"));
    let expected = vec![
        format!(
            "maze {} (RE-PPO {}, the reactive rule {})",
            method_range(&r, "maze"),
            pct_ci(z("maze", "re-ppo", "success_rate")),
            pct(z("maze", "reactive", "success_rate"))
        ),
        format!(
            "forest {} (reactive {})",
            method_range(&r, "forest"),
            pct(z("forest", "reactive", "success_rate"))
        ),
        format!(
            "footprints {} (OMI-PPO {}, RE-PPO {},",
            method_range(&r, "footprints"),
            pct_ci(z("footprints", "omi-ppo", "success_rate")),
            pct_ci(z("footprints", "re-ppo", "success_rate"))
        ),
        format!(
            "reactive {})",
            pct(z("footprints", "reactive", "success_rate"))
        ),
        format!(
            "(RE-PPO {}, OMI-PPO {} of episodes",
            pct(z("forest", "re-ppo", "collision_rate")),
            pct(z("forest", "omi-ppo", "collision_rate"))
        ),
    ];
    // SCENES.md wraps its prose: compare with line breaks as spaces.
    let flat = scenes.split_whitespace().collect::<Vec<_>>().join(" ");
    assert_quotes("docs/SCENES.md", &flat, &expected);
}

#[test]
fn study_reading_in_study_md_differed_from_study_notes() {
    let notes = read("docs/results/study_notes.md");
    let study = read("docs/results/STUDY.md");
    let reading = study
        .split_once("\n## Reading\n")
        .expect("STUDY.md has a Reading section")
        .1;
    // The Reading is the last section and is the notes, verbatim.
    assert_eq!(reading.trim(), notes.trim());
}

#[test]
fn study_reading_called_the_navigation_reward_dense() {
    let env = read("docs/ENVIRONMENT.md");
    assert!(
        env.contains("r_navigation = lambda3 if the step arrived, else 0"),
        "ENVIRONMENT.md's eq. 24 changed: update the study's Reading with it"
    );
    let notes = read("docs/results/study_notes.md").replace('\n', " ");
    let flat = notes.split_whitespace().collect::<Vec<_>>().join(" ");
    assert!(flat.contains("The navigation reward is sparse"), "{flat}");
    assert!(!flat.contains("The navigation reward is dense"));
}

/// Whitespace-collapsed text (quotes may wrap across lines).
fn flat(text: &str) -> String {
    text.split_whitespace().collect::<Vec<_>>().join(" ")
}

#[test]
fn readme_generalist_figures_disagree_with_generalist_md() {
    let readme = flat(&read("README.md"));
    let g = read("docs/results/generalist/GENERALIST.md");
    let quotes: &[(&str, &[&str])] = &[
        (
            "zero-shot success 0.00 in the maze, 0.02 in the forest, 0.46 in the footprints and 0.35 in the grove (the `reactive` rule: 0.09, 0.10, 0.57, 0.16)",
            &[
                "| maze | 0.00 [0.00, 0.00] | 0.00 [0.00, 0.00] | 0.09 [",
                "| forest | 0.02 [0.00, 0.06] | 0.02 [0.00, 0.05] | 0.10 [",
                "| footprints | 0.41 [0.34, 0.50] | 0.46 [0.30, 0.63] | 0.57 [",
                "| grove | 0.33 [0.17, 0.45] | 0.35 [0.26, 0.43] | 0.16 [",
            ],
        ),
        (
            "0.15-0.35 below the best specialist",
            &["| -0.15 |", "| -0.35 |", "| -0.22 |", "| -0.17 |", "| -0.25 |", "| -0.18 |", "| -0.34 |"],
        ),
        ("the gap between training and fresh layouts is +0.06", &["| 10 | 90 | 0.52 [0.41, 0.66] | 0.47 [0.36, 0.60] | +0.06 |"]),
        ("up to +0.34", &["| scene-footprints | 0.41 [0.34, 0.49] | 0.75 [0.66, 0.84] | +0.34 |", "| rung-b-dense | 0.39 [0.33, 0.45] | 0.73 [0.65, 0.81] | +0.34 |"]),
    ];
    for (said, rows) in quotes {
        assert!(readme.contains(said), "README.md should say `{said}`");
        for row in *rows {
            assert!(
                g.contains(row),
                "GENERALIST.md should hold `{row}` behind `{said}`"
            );
        }
    }
}

#[test]
fn readme_parity_and_search_figures_disagreed_with_their_reports() {
    let readme = flat(&read("README.md"));
    let parity = read("docs/results/PARITY.md");
    let search = read("docs/results/SEARCH.md");
    let strong = read("docs/results/strong-study/STUDY.md");
    let aids = read("docs/results/STRONG.md");
    let novelty = read("docs/results/novelty-study/STUDY.md");
    // (what the README says, the generated report, the rows of the report behind it)
    let quotes: &[(&str, &str, &[&str])] = &[
        (
            "0.97 against 0.98",
            &parity,
            &["| b | reppo | 5 | 0.97 ", "| b | sb3 | 5 | 0.98 "],
        ),
        (
            "0.95 against 0.71",
            &parity,
            &["| b-far | reppo | 5 | 0.95 ", "| b-far | sb3 | 5 | 0.71 "],
        ),
        (
            "trunk (-0.79)",
            &parity,
            &["| shared-trunk | 5 |", "| -0.79 ["],
        ),
        (
            "rate (-0.42)",
            &parity,
            &["| paper-settings | 5 |", "| -0.42 ["],
        ),
        (
            "lifts RE-PPO to 0.94 [0.90, 0.98] in `b-arena-80`, 0.80 [0.74, 0.85] in `b-dense` and 0.92 [0.87, 0.96] in the City (from 0.71, 0.42 and 0.52;",
            &aids,
            &[
                "| `b-arena-80` | RE-PPO | 0.94 [0.90, 0.98] | 0.71 [0.53, 0.82] | 1.00 [1.00, 1.00] (holds) |",
                "| `b-dense` | RE-PPO | 0.80 [0.74, 0.85] | 0.42 [0.39, 0.46] | 1.00 [1.00, 1.00] (holds) |",
                "| `city` | RE-PPO | 0.92 [0.87, 0.96] | 0.52 [0.22, 0.69] | 1.00 [1.00, 1.00] (holds) |",
            ],
        ),
        (
            "(its own ablation, 18 runs: PPO 0.97, 0.71 and 0.98 on those rungs,",
            &aids,
            &[
                "| `b-arena-80` | PPO | 0.97 [0.96, 0.99] | 0.83 [0.71, 0.95] | 1.00 [1.00, 1.00] (holds) |",
                "| `b-dense` | PPO | 0.71 [0.64, 0.75] | 0.37 [0.28, 0.46] | 1.00 [1.00, 1.00] (holds) |",
                "| `city` | PPO | 0.98 [0.97, 0.99] | 0.68 [0.50, 0.83] | 1.00 [1.00, 1.00] (holds) |",
                "DRPAR-PPO: **kept**; PPO: **kept**",
                "| `city` | 0.92 [0.87, 0.96] | 0.95 [0.94, 0.96] | 0.98 [0.97, 0.99] | 0.22 [0.00, 0.67] | 0.00 [0.00, 0.00] (reversed) |",
            ],
        ),
        (
            "in `b-far` PPO's 0.95 [0.94, 0.98] is above SB3's 0.84 at equal budget (`P(ours > SB3)` 0.73 [0.20, 1.00], not decisive). SPL in `b` is 0.55 at best.",
            &aids,
            &[
                "| PPO | 0.95 [0.94, 0.98] | 0.73 [0.20, 1.00] |",
                "(1.5M steps; 5 seeds, success IQM 0.84 [0.28, 0.96])",
                "| SPL >= 0.75 in `b` | PPO 0.55 [0.54, 0.58] | no |",
            ],
        ),
        (
            "every method reaches 0.94-0.99 on `b`, `b-sensor-8`, `b-sensor-5`, `b-far` and `b-arena-80`, PPO 0.98 [0.97, 0.99] in the City, so the IQM goal is met on six of the seven rungs (not `b-dense`: 0.81 at best, OMI-PPO)",
            &aids,
            &[
                "| `b-arena-80` | 0.94 [0.90, 0.98] | 0.94 [0.91, 0.97] | 0.96 [0.93, 0.98] | 0.97 [0.96, 0.99] |",
                "| `b` | 0.97 [0.95, 0.99] | 0.97 [0.96, 0.99] | 0.98 [0.96, 0.99] | 0.97 [0.96, 0.99] |",
                "| `b-sensor-8` | 0.99 [0.99, 1.00] | 0.98 [0.97, 1.00] | 0.97 [0.96, 0.99] | 0.98 [0.96, 1.00] |",
                "| `b-sensor-5` | 0.99 [0.98, 1.00] | 0.98 [0.96, 0.99] | 0.98 [0.97, 0.98] | 0.97 [0.96, 1.00] |",
                "| `b-far` | 0.95 [0.91, 0.98] | 0.95 [0.91, 0.97] | 0.95 [0.92, 0.97] | 0.95 [0.94, 0.98] |",
                "| `city`: best learned IQM >= 0.8 | PPO 0.98 [0.97, 0.99] | yes |",
                "| `b-dense`: best learned IQM >= 0.9 | OMI-PPO 0.81 [0.78, 0.87] | no |",
                "| `b-far`: the best learned method beats `reactive` (P above 0.5) |",
            ],
        ),
        (
            "\"RE-PPO > DRPAR-PPO\" holds on two rungs (8 m and 5 m rays) and is undecided on five; \"RE-PPO > OMI-PPO\" is undecided on all seven; \"RE-PPO > PPO\" is reversed in the City and undecided on six; memory alone (\"OMI-PPO > PPO\") pays in `b-dense` (0.81 against 0.71) and costs in the City (0.89 against 0.98)",
            &aids,
            &[
                "| RE-PPO > DRPAR-PPO | `b-sensor-8`, `b-sensor-5` | - | `b`, `b-far`, `b-dense`, `b-arena-80`, `city` |",
                "| RE-PPO > OMI-PPO | - | - | `b`, `b-sensor-8`, `b-far`, `b-dense`, `b-sensor-5`, `b-arena-80`, `city` |",
                "| RE-PPO > PPO | - | `city` | `b`, `b-sensor-8`, `b-far`, `b-dense`, `b-sensor-5`, `b-arena-80` |",
                "| `b-dense` | 0.80 [0.74, 0.85] | 0.81 [0.78, 0.87] | 0.77 [0.67, 0.83] | 0.71 [0.64, 0.75] |",
                "| `city` | 0.92 [0.87, 0.96] | 0.89 [0.84, 0.92] | 0.95 [0.94, 0.96] | 0.98 [0.97, 0.99] |",
            ],
        ),
        (
            "memory alone (\"OMI-PPO > PPO\") pays in `b-dense`",
            &novelty,
            &["| OMI-PPO > PPO | `b-dense` | `city` |"],
        ),
        (
            "(short of the goals in dense clutter, 0.81, in path length, SPL 0.55, and at free altitude, 0.12)",
            &aids,
            &[
                "| `b-dense`: best learned IQM >= 0.9 | OMI-PPO 0.81 [0.78, 0.87] | no |",
                "| SPL >= 0.75 in `b` | PPO 0.55 [0.54, 0.58] | no |",
                "| `b3d` >= 0.7 | re-ppo-asnp 0.12 [0.05, 0.24] | no |",
            ],
        ),
        (
            "(`strong-ppo`) in 0.92 [0.85, 0.97]",
            &search,
            &["mean action 0.92 [0.85, 0.97]"],
        ),
        (
            "succeeds in 0.92 [0.86, 0.96]",
            &search,
            &["mean action 0.92 [0.86, 0.96]"],
        ),
        (
            "RE-PPO 0.96 [0.92, 0.99], memoryless PPO 0.98 [0.94, 1.00], `reactive` 0.26",
            &strong,
            &["| `b-sensor-5` | 0.96 [0.92, 0.99] | 0.97 [0.96, 0.98] | 0.96 [0.93, 0.99] | 0.98 [0.94, 1.00] | 1.00 [1.00, 1.00] | 0.26 [0.25, 0.28] |"],
        ),
        (
            "with 8 m rays all four 0.96-0.99 against 0.51",
            &strong,
            &["| `b-sensor-8` | 0.96 [0.95, 0.98] | 0.99 [0.97, 1.00] | 0.97 [0.96, 0.98] | 0.98 [0.96, 0.99] | 1.00 [1.00, 1.00] | 0.51 [0.49, 0.53] |"],
        ),
        (
            "five B rungs",
            &strong,
            &[
                "| `b-sensor-8` | **1.00 [1.00, 1.00]** | **1.00 [1.00, 1.00]** | **1.00 [1.00, 1.00]** | **1.00 [1.00, 1.00]** |",
                "| `b-arena-80` | **1.00 [1.00, 1.00]** | **0.94 [0.78, 1.00]** | **1.00 [1.00, 1.00]** | **1.00 [1.00, 1.00]** |",
            ],
        ),
        (
            "(DRPAR-PPO 0.81 [0.72, 0.92], `reactive` 0.45)",
            &strong,
            &["| `city` | 0.52 [0.22, 0.69] | 0.54 [0.43, 0.64] | 0.81 [0.72, 0.92] | 0.68 [0.50, 0.83] | 1.00 [1.00, 1.00] | 0.45 [0.43, 0.47] |"],
        ),
        (
            "(0.71 [0.53, 0.82] against 0.89 [0.86, 0.92])",
            &strong,
            &[
                "| `b-arena-80` | 0.71 [0.53, 0.82] | 0.52 [0.48, 0.58] | 0.89 [0.86, 0.92] |",
                "| RE-PPO > DRPAR-PPO | `b-dense` | `b-arena-80`, `city` |",
                "| RE-PPO > OMI-PPO | `b-arena-80` | `b-sensor-8`, `b-dense` |",
                "| RE-PPO > PPO | - | - |",
            ],
        ),
        (
            "0.29-0.48 against the rule's 0.36, and only OMI-PPO beats the rule decisively",
            &strong,
            &[
                "| `b-dense` | 0.42 [0.39, 0.46] | 0.48 [0.44, 0.54] | 0.29 [0.24, 0.35] | 0.37 [0.28, 0.46] | 1.00 [1.00, 1.00] | 0.36 [0.30, 0.41] |",
                "| `b-dense` | 0.83 [0.44, 1.00] | **1.00 [1.00, 1.00]** | **0.11 [0.00, 0.44]** | 0.44 [0.00, 1.00] | OMI-PPO (beats it) |",
            ],
        ),
        (
            "(RE-PPO 0.42 [0.39, 0.46] against DRPAR-PPO's 0.29 [0.24, 0.35], OMI-PPO > PPO holds)",
            &strong,
            &["| OMI-PPO > PPO | `b-dense` | `b-arena-80` |"],
        ),
        (
            "SPL 0.17-0.57, so",
            &strong,
            &[
                "| `b` | 0.53 [0.51, 0.57] | 0.50 [0.50, 0.50] | 0.55 [0.51, 0.58] | 0.57 [0.54, 0.58] |",
                "| `b-sensor-5` | 0.29 [0.22, 0.33] | 0.31 [0.26, 0.35] | 0.34 [0.32, 0.35] | 0.32 [0.29, 0.38] |",
                "| `b-arena-80` | 0.22 [0.19, 0.24] | 0.17 [0.14, 0.21] |",
                "| `b-far` | 0.44 [0.41, 0.48] | 0.42 [0.38, 0.50] | 0.49 [0.47, 0.52] | 0.51 [0.48, 0.57] |",
            ],
        ),
    ];
    for (said, report, rows) in quotes {
        assert!(readme.contains(said), "README.md should say `{said}`");
        for row in *rows {
            assert!(
                report.contains(row),
                "the report should hold `{row}` behind `{said}`"
            );
        }
    }
    // Each report's Reading is its notes file, verbatim.
    for (report, notes) in [
        (&parity, "docs/results/parity_notes.md"),
        (&search, "docs/results/search_notes.md"),
    ] {
        assert!(
            report.contains(read(notes).trim()),
            "{notes} is not the report's Reading"
        );
    }
}

#[test]
fn readme_finetune_figures_disagree_with_finetune_md() {
    let readme = flat(&read("README.md"));
    let f = read("docs/results/finetune/FINETUNE.md");
    let quotes: &[(&str, &[&str])] = &[
        (
            "flies the footprints at 0.95 and the grove at 0.38 zero-shot (the rule: 0.57, 0.16)",
            &[
                "| footprints | 300k | 0.95 [",
                "| grove | 300k | 0.38 [",
                "| 0.57 [0.54, 0.60] |",
                "| 0.16 [0.14, 0.17] |",
            ],
        ),
        (
            "decisively in the forest and the grove (grove 0.38 against 0.25)",
            &[
                "| forest | 300k | 0.06 [0.05, 0.06] | 0.00 [0.00, 0.01] | 0.06 [0.06, 0.06] | 1.00 [1.00, 1.00] | helps |",
                "| grove | 300k | 0.38 [0.32, 0.42] | 0.25 [0.16, 0.31] | 0.38 [0.28, 0.47] | 0.89 [0.56, 1.00] | helps |",
            ],
        ),
        (
            "scratch catches up (grove 0.63 against 0.52, undecided)",
            &["| grove | 1500k | 0.38 [0.32, 0.42] | 0.63 [0.53, 0.69] | 0.52 [0.36, 0.60] | 0.22 [0.00, 0.67] | undecided |"],
        ),
    ];
    for (said, rows) in quotes {
        assert!(readme.contains(said), "README.md should say `{said}`");
        for row in *rows {
            assert!(
                f.contains(row),
                "FINETUNE.md should hold `{row}` behind `{said}`"
            );
        }
    }
}

#[test]
fn readme_frontier_figures_disagree_with_frontier_md() {
    let readme = flat(&read("README.md"));
    let f = read("docs/results/frontier/FRONTIER.md");
    let quotes: &[(&str, &[&str])] = &[
        (
            "it succeeds in all 17 planar worlds at 0.98-1.00, with no collision anywhere",
            &["met in 17 of 17 worlds flown."],
        ),
        (
            "the maze generator 1.00 (`reactive` 0.22), the example maze 1.00 (`reactive` 0.10), the dense example forest 1.00 (`reactive` 0.07), the grove 0.98, the City 1.00",
            &[
                "| scenario-maze | 1.00 [1.00, 1.00] | 0.52 | 0.22 [",
                "| scene-maze | 1.00 [1.00, 1.00] | 0.48 | 0.10 [",
                "| scene-forest | 1.00 [1.00, 1.00] | 0.30 | 0.07 [",
                "| scene-grove | 0.98 [",
                "| rung-city | 1.00 [",
            ],
        ),
    ];
    for (said, rows) in quotes {
        assert!(readme.contains(said), "README.md should say `{said}`");
        for row in *rows {
            assert!(
                f.contains(row),
                "FRONTIER.md should hold `{row}` behind `{said}`"
            );
        }
    }
    // No collision anywhere, and the SPL range quoted.
    assert_eq!(f.matches("0.00 collisions").count(), 17);
    // The check on seed 2.
    let check = read("docs/results/frontier/seed-2/CHECK.md");
    assert!(readme.contains("both stay at or above 0.96 everywhere"));
    assert!(readme.contains(
        "version 2 at or above 0.99 everywhere, 0.99 in the dense forest with 1 collision in 100"
    ));
    assert!(check.contains("| 0.99 [0.97, 1.00] | 0.31 | 0.01 collisions, 0.00 timeouts |"));
    let lowest = check
        .lines()
        .filter(|l| l.starts_with("| rung") || l.starts_with("| scen") || l.starts_with("| mix"))
        .map(|l| {
            l.split('|')
                .skip(2)
                .step_by(3)
                .take(2)
                .map(|c| c.trim().split(' ').next().unwrap().parse::<f64>().unwrap())
                .collect::<Vec<_>>()
        })
        .fold([f64::INFINITY; 2], |m, v| [m[0].min(v[0]), m[1].min(v[1])]);
    assert_eq!(
        lowest,
        [0.96, 0.99],
        "the lowest success on seed 2 (v1, v2)"
    );
    assert!(readme.contains("Its SPL (0.25-0.61)"));
    for spl in ["| 0.25 |", "| 0.61 |"] {
        assert!(f.contains(spl), "FRONTIER.md should hold SPL `{spl}`");
    }
}

#[test]
fn readme_generalist_v3_figures_disagree_with_generalist_3_md_and_the_card() {
    let readme = flat(&read("README.md"));
    let g = read("docs/results/generalist-v3/GENERALIST-3.md");
    let final_rows = &g[g.find("## The picked weighting over seeds 1-3").unwrap()..];
    assert!(readme.contains("it flies the example maze 0.42, the forest 0.21, the footprints 0.99 and the grove 0.53 zero-shot (version 2 on seed 1's episodes: 0.00, 0.04, 0.74, 0.45)"));
    for row in [
        "| scene-maze | 0.42 [",
        "| scene-forest | 0.21 [",
        "| scene-footprints | 0.99 [",
        "| scene-grove | 0.53 [",
    ] {
        assert!(
            final_rows.contains(row),
            "GENERALIST-3.md should hold `{row}`"
        );
    }
    let stage_a = &g[..g.find("## The picked weighting").unwrap()];
    for (place, v2) in [
        ("scene-maze", "0.00"),
        ("scene-forest", "0.04"),
        ("scene-footprints", "0.74"),
        ("scene-grove", "0.45"),
    ] {
        let line = stage_a
            .lines()
            .find(|l| l.starts_with(&format!("| {place} |")))
            .unwrap();
        let cells: Vec<&str> = line.split('|').map(str::trim).collect();
        let last = cells[cells.len() - 2];
        assert!(
            last.starts_with(&format!("{v2} [")),
            "the last column of {line}"
        );
    }
    assert!(readme.contains("the trained rungs at 0.86-0.99"));
    assert!(readme.contains("each generator family left out of training at 0.57 (maze), 0.89 (forest), 0.92 (clutter) and 0.95 (blocks)"));
    for row in [
        "| maze | 0.57 [",
        "| forest | 0.89 [",
        "| clutter | 0.92 [",
        "| blocks | 0.95 [",
    ] {
        assert!(g.contains(row), "GENERALIST-3.md should hold `{row}`");
    }
    assert!(readme.contains("the example maze 0.04 against 0.48 with fixed weights"));
    assert!(stage_a.contains("| scene-maze | 0.48 [") && stage_a.contains("| 0.04 [0.01, 0.08]"));
    assert!(g.contains("By stage a's rule the picked weighting is **fixed**."));
    assert!(g.contains("The final arm ships as models/generalist: seed 2"));
    let card = read("models/generalist/card.md");
    assert!(card.contains("bench.generalist.v3's shipping rule: seed 2"));
    assert!(readme
        .contains("the example maze 0.51, the forest 0.19, the footprints 1.00, the grove 0.52"));
    for (scene, v) in [
        ("maze", "0.51"),
        ("forest", "0.19"),
        ("footprints", "1.00"),
        ("grove", "0.52"),
    ] {
        let line = card
            .lines()
            .find(|l| l.starts_with(&format!("| the {scene} scene (held out)")))
            .unwrap();
        assert!(line.contains(&format!("| {v} [")), "{line}");
    }
}

#[test]
fn readme_round_three_figures_disagree_with_memory_3_md() {
    let readme = flat(&read("README.md"));
    let m = read("docs/results/memory/MEMORY-3.md");
    assert!(readme.contains("No memory scores 0.677, the GRU 0.689, the map 0.526, both 0.558, the map MLP beside the GRU 0.553"));
    for line in [
        "- `none`: score 0.677",
        "- `gru`: score 0.689",
        "- `map`: score 0.526",
        "- `gru+map`: score 0.558",
        "- `gru+mapnet`: score 0.553",
        "- the winner, the generalist's memory: `none`",
    ] {
        assert!(m.contains(line), "MEMORY-3.md should hold `{line}`");
    }
    assert!(readme.contains("the GRU helps only in the dense example forest (0.17 against 0.08)"));
    assert!(m.contains("| forest | scene-forest | 0.08 ["));
    assert!(m.contains("| 0.17 [0.08, 0.22]"));
    let helps: Vec<&str> = m.lines().filter(|l| l.contains(" helps")).collect();
    assert_eq!(helps.len(), 1, "{helps:?}");
    assert!(helps[0].starts_with("| gru |") && helps[0].ends_with("helps |"));
    let map = m.lines().find(|l| l.starts_with("| map |")).unwrap();
    assert_eq!(map.matches("hurts").count(), 3);
    assert!(readme.contains("the map window hurts the memoryless pilot on three of four places"));
}

#[test]
fn readme_memory_figures_disagree_with_memory_md() {
    let readme = flat(&read("README.md"));
    let m = read("docs/results/memory/MEMORY.md");
    // (what the README says, rows of MEMORY.md behind it)
    let quotes: &[(&str, &[&str])] = &[
        (
            "no memory 0.98 and 0.94 on fresh mazes and forests, the map 0.95 and 0.85, the GRU 0.95 and 0.93, both 0.84 and 0.90",
            &[
                "| maze | maze-fresh | 0.98 [0.95, 1.00] (c 0.00, t 0.02; SPL 0.36) | 0.95 [0.91, 0.99] (c 0.01, t 0.04; SPL 0.38) | 0.95 [0.91, 0.99] (c 0.01, t 0.04; SPL 0.34) | 0.84 [",
                "| forest | forest-fresh | 0.94 [0.89, 0.98] (c 0.01, t 0.05; SPL 0.39) | 0.85 [0.78, 0.92] (c 0.10, t 0.05; SPL 0.44) | 0.93 [0.88, 0.97] (c 0.05, t 0.02; SPL 0.43) | 0.90 [",
            ],
        ),
        (
            "`reactive` 0.16-0.48), still below `frontier` (1.00)",
            &["| 1.00 [1.00, 1.00] (c 0.00, t 0.00; SPL 0.52) | 0.16 [", "| 1.00 [1.00, 1.00] (c 0.00, t 0.00; SPL 0.59) | 0.48 ["],
        ),
        (
            "zero-shot in the example maze the GRU flies 0.86 and the map drops its pilots to 0.37 and 0.56",
            &["| maze | scene-maze | 0.68 [0.59, 0.77] (c 0.32, t 0.00; SPL 0.18) | 0.37 [0.28, 0.47] (c 0.41, t 0.22; SPL 0.12) | 0.86 [0.79, 0.92] (c 0.14, t 0.00; SPL 0.34) | 0.56 ["],
        ),
        (
            "(at most 0.11, against `frontier`'s 0.95)",
            &["| forest | scene-forest | 0.11 [0.05, 0.17] (c 0.00, t 0.89; SPL 0.06) | 0.03 [", "| 0.95 [0.91, 0.99] (c 0.01, t 0.04; SPL 0.32) |"],
        ),
    ];
    for (said, rows) in quotes {
        assert!(readme.contains(said), "README.md should say `{said}`");
        for row in *rows {
            assert!(
                m.contains(row),
                "MEMORY.md should hold `{row}` behind `{said}`"
            );
        }
    }
}

#[test]
fn readme_time_figures_disagree_with_time_md() {
    let readme = flat(&read("README.md"));
    let t = read("docs/results/time/TIME.md");
    let quotes: &[(&str, &[&str])] = &[
        (
            "RE-PPO under `strong-novelty` reaches 0.9 success in 16-28 s (seeds 1-3;",
            &[
                "| reppo-strong-novelty | 1 | 24 (200k steps) | 24 (200k steps) |",
                "| reppo-strong-novelty | 2 | 16 (100k steps) | 16 (100k steps) |",
                "| reppo-strong-novelty | 3 | 14 (100k steps) | 28 (200k steps) |",
            ],
        ),
        (
            "the recipe `fast`, found by a search for success within a fixed compute budget ([FAST.md](docs/results/fast/FAST.md)), reaches 0.9 in 4-13 s",
            &[
                "| reppo-fast-selection | 1 | 4 (100k steps) | 4 (100k steps) |",
                "| reppo-fast-selection | 2 | 8 (200k steps) | 8 (200k steps) |",
                "| reppo-fast-selection | 3 | 4 (100k steps) | 13 (300k steps) |",
            ],
        ),
        (
            "reaches 0.9 in 4-13 s and finishes 1.5M steps in 63-69 s",
            &[
                "| reppo-fast-selection | 1 | 4 (100k steps) | 4 (100k steps) | 0.97 | 0.99 | 0.99 | 0.99 | 1500k | 69 |",
                "| reppo-fast-selection | 2 | 8 (200k steps) | 8 (200k steps) | 0.99 | 0.98 | 0.98 | 1.00 | 1500k | 66 |",
                "| reppo-fast-selection | 3 | 4 (100k steps) | 13 (300k steps) | 0.96 | 0.95 | 0.95 | 0.96 | 1500k | 63 |",
            ],
        ),
        (
            "finishes 1.5M steps in 215-245 s",
            &[
                "| reppo-strong-novelty | 1 | 24 (200k steps) | 24 (200k steps) | 0.96 | 0.96 | 0.96 | 0.98 | 1500k | 215 |",
                "| reppo-strong-novelty | 2 | 16 (100k steps) | 16 (100k steps) | 0.94 | 0.98 | 0.98 | 0.99 | 1500k | 245 |",
                "| reppo-strong-novelty | 3 | 14 (100k steps) | 28 (200k steps) | 0.93 | 0.91 | 0.91 | 0.97 | 1500k | 220 |",
            ],
        ),
        (
            "memoryless PPO under `strong-novelty-ppo` reaches 0.9 in 1-3 s",
            &[
                "| reppo-strong-novelty-ppo | 1 | 1 (100k steps) | 1 (100k steps) |",
                "| reppo-strong-novelty-ppo | 2 | 3 (200k steps) | 3 (200k steps) |",
                "| reppo-strong-novelty-ppo | 3 | 3 (200k steps) | 3 (200k steps) |",
            ],
        ),
        (
            "1.5M steps at 0.89, 0.82 and 0.98",
            &[
                "| sb3-ppo | 1 | 82 (600k steps) | not reached | 0.68 | 0.89 | 0.89 |",
                "| sb3-ppo | 2 | 66 (600k steps) | not reached | 0.71 | 0.82 | 0.82 |",
                "| sb3-ppo | 3 | 28 (300k steps) | 38 (400k steps) | 0.88 | 0.98 | 0.98 |",
            ],
        ),
        (
            "in seed 3 SB3's 0.98 is above every snapshot ours flew (best 0.96)",
            &["| reppo-strong-novelty-ppo | 3 | 3 (200k steps) | 3 (200k steps) | 0.94 | 0.94 | 0.94 | 0.96 | 1500k |"],
        ),
        (
            "its three seeds reached 200k-400k steps and 0.35, 0.04 and 0.00 (best snapshots 0.35, 0.16, 0.10)",
            &[
                "| sb3-recurrent-ppo | 1 | not reached | not reached | - | - | 0.35 | 0.35 | 200k |",
                "| sb3-recurrent-ppo | 2 | not reached | not reached | - | - | 0.04 | 0.16 | 300k |",
                "| sb3-recurrent-ppo | 3 | not reached | not reached | - | 0.10 | 0.00 | 0.10 | 400k |",
            ],
        ),
    ];
    for (said, rows) in quotes {
        assert!(readme.contains(said), "README.md should say `{said}`");
        for row in *rows {
            assert!(
                t.contains(row),
                "TIME.md should hold `{row}` behind `{said}`"
            );
        }
    }
}

/// The README's reading of the refreshed specialists (issue 42, item 4) against their cards
/// (which `model_cards.rs` holds against the models).
#[test]
fn readme_specialist_figures_disagree_with_their_cards() {
    let readme = flat(&read("README.md"));
    let said = "on their cards B flies 0.96 and the City 1.00, and zero-shot the footprints scene 1.00 and 0.99, the grove 0.73 and 0.41, the maze and the forest at most 0.38";
    assert!(readme.contains(said), "README.md should say `{said}`");
    let card = |name: &str| -> Value {
        serde_json::from_str(&read(&format!("models/{name}/card.json"))).unwrap()
    };
    let rate = |c: &Value, world: &str| -> String {
        let row = c["evaluations"]
            .as_array()
            .unwrap()
            .iter()
            .find(|e| e["world"].as_str().unwrap().starts_with(world))
            .unwrap_or_else(|| panic!("a card row `{world}`"));
        format!("{:.2}", row["success_rate"].as_f64().unwrap())
    };
    let (b, city) = (card("b"), card("city"));
    assert_eq!(
        [
            rate(&b, "Scenario B"),
            rate(&city, "the City"),
            rate(&b, "the footprints"),
            rate(&city, "the footprints"),
            rate(&b, "the grove"),
            rate(&city, "the grove"),
        ],
        ["0.96", "1.00", "1.00", "0.99", "0.73", "0.41"].map(String::from)
    );
    let worst = ["the maze", "the forest"]
        .iter()
        .flat_map(|w| [rate(&b, w), rate(&city, w)])
        .map(|r| r.parse::<f64>().unwrap())
        .fold(0.0, f64::max);
    assert_eq!(format!("{worst:.2}"), "0.38");
}

/// The README's reading of the free-altitude envelope study against ENVELOPE.md.
#[test]
fn readme_envelope_figures_disagree_with_envelope_md() {
    let readme = flat(&read("README.md"));
    let m = read("docs/results/space-envelope/ENVELOPE.md");
    let quotes: &[(&str, &[&str])] = &[
        (
            "PPO under `strong-novelty-ppo` goes from 0.01 to 0.97 in `b3d`",
            &[
                "| `default` | ASN | 0.01 [0.00, 0.05] |",
                "| `ceiling` | ASN | 0.97 [0.92, 0.99] |",
            ],
        ),
        (
            "PPO succeeds in 0.98 [0.96, 1.00] of held-out `b3d` episodes and 0.81 [0.78, 0.84] in `city3d`, RE-PPO in 0.97 [0.96, 0.98] in `b3d`",
            &[
                "| ppo | `low` | ASN | b3d | 3 | 0.98 [0.96, 1.00] |",
                "| ppo | `low` | ASN | city3d | 3 | 0.81 [0.78, 0.84] |",
                "| re-ppo | `low` | ASN | b3d | 3 | 0.97 [0.96, 0.98] |",
            ],
        ),
        (
            "now the default of `b3d` and `city3d` by the study's rule",
            &["By the rule `low` becomes the default envelope of b3d and city3d."],
        ),
    ];
    for (quote, rows) in quotes {
        assert!(readme.contains(quote), "README lost: {quote}");
        for row in *rows {
            assert!(
                m.contains(row),
                "ENVELOPE.md does not say {row:?} (README: {quote})"
            );
        }
    }
}

/// The README's reading of the memory ablation's round two against MEMORY-2.md.
#[test]
fn readme_memory_round_two_figures_disagree_with_memory_2_md() {
    let readme = flat(&read("README.md"));
    let m = read("docs/results/memory/MEMORY-2.md");
    let quotes: &[(&str, &[&str])] = &[
        (
            "fresh mazes 0.97 (the GRU 0.95), but fresh forests 0.60 with 39% timeouts (the GRU 0.93) and the example maze 0.56 (the GRU 0.86)",
            &[
                "| maze | maze-fresh | 0.95 [0.91, 0.99] (c 0.01, t 0.04; SPL 0.34) | 0.84 [0.76, 0.91] (c 0.12, t 0.04; SPL 0.27) | 0.97 [",
                "| forest | forest-fresh | 0.93 [0.88, 0.97] (c 0.05, t 0.02; SPL 0.43) | 0.90 [0.84, 0.95] (c 0.09, t 0.01; SPL 0.38) | 0.60 [0.50, 0.69] (c 0.01, t 0.39;",
                "| maze | scene-maze | 0.86 [0.79, 0.92] (c 0.14, t 0.00; SPL 0.34) | 0.56 [0.46, 0.66] (c 0.43, t 0.01; SPL 0.20) | 0.56 [",
            ],
        ),
        (
            "so by its written rule there is no evidence that the map MLP helps anywhere",
            &[
                "- the map MLP on maze-fresh: no evidence",
                "- the map MLP on scene-maze: no evidence",
                "- the map MLP on forest-fresh: no evidence",
                "- the map MLP on scene-forest: no evidence",
            ],
        ),
        (
            "scores IQM 0.71 [0.59, 0.82] against their 0.77 [0.67, 0.83]: the goal of 0.90 is not met",
            &[
                "success IQM 0.71 [0.59, 0.82] against the study's DRPAR-PPO 0.77 [0.67, 0.83]",
                "The issue's goal, b-dense >= 0.90 with the map memory: not met.",
            ],
        ),
    ];
    for (said, rows) in quotes {
        assert!(readme.contains(said), "README.md should say `{said}`");
        for row in *rows {
            assert!(
                m.contains(row),
                "MEMORY-2.md should hold `{row}` behind `{said}`"
            );
        }
    }
}

/// The cell `k` (0: the place) of the row of `place` in the first table of `doc` after
/// `heading`.
fn cell_of(doc: &str, heading: &str, place: &str, k: usize) -> String {
    let from = doc
        .find(heading)
        .unwrap_or_else(|| panic!("no `{heading}`"));
    let line = doc[from..]
        .lines()
        .find(|l| l.starts_with(&format!("| {place} |")))
        .unwrap_or_else(|| panic!("no row `{place}` after `{heading}`"));
    line.split('|')
        .map(str::trim)
        .nth(k + 1)
        .unwrap()
        .to_string()
}

#[test]
fn readme_guided_figures_disagree_with_guided_md() {
    let readme = flat(&read("README.md"));
    let g = read("docs/results/generalist-guided/GUIDED.md");
    let main = "## Seeds 1-3 on the full mixture";
    // Columns: guided mean 1, follow mean 3, residual mean 5 and sampled 6, bounded mean 7, version 3 mean 9.
    let starts = |place: &str, k: usize, v: &str| {
        let c = cell_of(&g, main, place, k);
        assert!(c.starts_with(&format!("{v} [")), "{place} column {k}: {c}");
    };
    assert!(readme.contains("the example maze 0.40 and forest 0.11 (version 3, at three times the steps: 0.42 and 0.21), the grove 0.80 (0.53) and the City 0.97 (0.88)"));
    for (place, guided, v3) in [
        ("scene-maze", "0.40", "0.42"),
        ("scene-forest", "0.11", "0.21"),
        ("scene-grove", "0.80", "0.53"),
        ("rung-city", "0.97", "0.88"),
    ] {
        starts(place, 1, guided);
        starts(place, 9, v3);
    }
    assert!(readme.contains("each generator family left out of training (seed 1) 0.41 (maze), 0.96 (forest), 0.90 (clutter) and 0.87 (blocks)"));
    for (family, v) in [
        ("maze", "0.41"),
        ("forest", "0.96"),
        ("clutter", "0.90"),
        ("blocks", "0.87"),
    ] {
        assert!(
            g.contains(&format!("| guided | {family} | {v} [")),
            "GUIDED.md: {family} left out"
        );
    }
    assert!(readme.contains("does worse (maze 0.04, forest 0.08)"));
    starts("scene-maze", 3, "0.04");
    starts("scene-forest", 3, "0.08");
    // Of the four arms only `bounded` ships (its own test below).
    for arm in ["guided", "follow", "residual"] {
        let line = g
            .lines()
            .find(|l| l.starts_with(&format!("- `{arm}`: The median seed")))
            .unwrap_or_else(|| panic!("no shipping line of `{arm}`"));
        assert!(line.ends_with("**It does not ship.**"), "{line}");
    }
    // The residual arm, and the follower on the same episodes.
    assert!(readme.contains("its first updates succeed in 92-95% of training episodes where the second arm's, with a spread of 1.0, succeeded in 20-23%"));
    for (arm, seed, v) in [
        ("residual", 1, "0.94"),
        ("residual", 2, "0.95"),
        ("residual", 3, "0.92"),
        ("follow", 1, "0.20"),
        ("follow", 3, "0.23"),
    ] {
        assert!(
            g.contains(&format!("| {arm} | {seed} | {v} |")),
            "GUIDED.md: {arm} seed {seed} starts at {v}"
        );
    }
    assert!(readme.contains("the example maze 0.87, forest 0.33, footprints 0.91, grove 0.66 (version 3: 0.42, 0.21, 0.99, 0.53), each family left out of training (seed 1) 0.90 (maze), 0.85 (forest), 0.99 (clutter), 0.97 (blocks), `b-dense` 0.92; with sampled actions 0.96, 0.50, 1.00, 0.74"));
    for (place, mean, sampled, v3) in [
        ("scene-maze", "0.87", "0.96", "0.42"),
        ("scene-forest", "0.33", "0.50", "0.21"),
        ("scene-footprints", "0.91", "1.00", "0.99"),
        ("scene-grove", "0.66", "0.74", "0.53"),
        ("rung-b-dense", "0.92", "0.96", "0.86"),
    ] {
        starts(place, 5, mean);
        starts(place, 6, sampled);
        starts(place, 9, v3);
    }
    for (family, v) in [
        ("maze", "0.90"),
        ("forest", "0.85"),
        ("clutter", "0.99"),
        ("blocks", "0.97"),
    ] {
        assert!(
            g.contains(&format!("| residual | {family} | {v} [")),
            "GUIDED.md: residual, {family} left out"
        );
    }
    assert!(readme.contains(
        "It does not ship by the rule (its median seed's footprints 0.11 below version 3's)"
    ));
    assert!(
        g.contains("- `residual`: The median seed")
            && g.contains("its worst scene against version 3's is -0.11. **It does not ship.**")
    );
    assert!(readme.contains(
        "scores 0.98, 0.94, 0.99 and 0.97 on the four scenes and 0.97-1.00 everywhere else"
    ));
    let same = "## The follower on the same episodes";
    for (place, v) in [
        ("scene-maze", "0.98"),
        ("scene-forest", "0.94"),
        ("scene-footprints", "0.99"),
        ("scene-grove", "0.97"),
        ("rung-b", "0.98"),
    ] {
        let c = cell_of(&g, same, place, 1);
        assert!(c.starts_with(&format!("{v} [")), "{place}: {c}");
    }
    assert!(readme.contains("SPL 0.59 against the follower's 0.51 in `b`, sampled"));
    assert!(cell_of(&g, same, "rung-b", 1).ends_with("SPL 0.51"));
    assert!(cell_of(&g, same, "rung-b", 3).ends_with("SPL 0.59"));
    // The follower alone.
    assert!(readme.contains("finds the target in 100, 96, 100 and 94 of 100 episodes of the example maze, forest, footprints and grove"));
    let follower = "## The guide's follower alone";
    for (scene, v) in [
        ("scene-maze", "1.00"),
        ("scene-forest", "0.96"),
        ("scene-footprints", "1.00"),
        ("scene-grove", "0.94"),
    ] {
        assert_eq!(cell_of(&g, follower, scene, 1), v, "{scene}");
    }
    // The density diagnosis.
    assert!(readme.contains("the learned pilots fly 0.97-0.99 at the trained density (1.5 trunks per 100 m^2), 0.78-0.80 at 3, 0.32-0.39 at 4.5 and 0.20-0.22 at 6, timing out, while `frontier` flies 1.00 to 0.93"));
    let density = "## Diagnosis: success against the forest's density";
    for (who, cells) in [
        ("guided-s1", ["0.99", "0.78", "0.32", "0.22"]),
        ("v3-none-fixed-s1", ["0.97", "0.80", "0.39", "0.20"]),
        ("frontier", ["1.00", "1.00", "0.99", "0.93"]),
    ] {
        for (k, v) in cells.iter().enumerate() {
            let c = cell_of(&g, density, who, k + 1);
            assert!(
                c.starts_with(&format!("{v} [")),
                "{who} density column {k}: {c}"
            );
        }
    }
    // The dense exploration.
    assert!(readme.contains("success in the mixture's own worlds decayed during training (the maze 0.56 to 0.29, the forest 0.97 to 0.67) and the example scenes fell to 0.00-0.81"));
    let training = "Its training success per world";
    assert_eq!(cell_of(&g, training, "maze", 1), "0.56");
    assert_eq!(cell_of(&g, training, "maze", 3), "0.29");
    assert_eq!(cell_of(&g, training, "forest", 1), "0.97");
    assert_eq!(cell_of(&g, training, "forest", 3), "0.67");
    let dense = "## Exploration: denser training worlds";
    for (scene, v) in [
        ("scene-maze", "0.00"),
        ("scene-forest", "0.01"),
        ("scene-footprints", "0.81"),
        ("scene-grove", "0.37"),
    ] {
        let c = cell_of(&g, dense, scene, 1);
        assert!(c.starts_with(&format!("{v} [")), "{scene}: {c}");
    }
}

/// The README's reading of the guided generalist's bounded arm against GUIDED.md, and the
/// `guided` model's card figures.
#[test]
fn readme_bounded_arm_and_guided_card_figures_disagree_with_their_files() {
    let readme = flat(&read("README.md"));
    let g = read("docs/results/generalist-guided/GUIDED.md");
    let main = "## Seeds 1-3 on the full mixture";
    assert!(readme.contains("Three seeds, mean action: the example maze 0.93, forest 0.37, footprints 1.00, grove 0.58; the footprints at `frontier`'s success with a higher SPL (0.38 against 0.36)"));
    for (place, v) in [
        ("scene-maze", "0.93"),
        ("scene-forest", "0.37"),
        ("scene-footprints", "1.00"),
        ("scene-grove", "0.58"),
        ("rung-b-far", "0.98"),
        ("rung-b-dense", "0.95"),
        ("rung-city", "1.00"),
    ] {
        let c = cell_of(&g, main, place, 7);
        assert!(c.starts_with(&format!("{v} [")), "{place}: {c}");
    }
    assert!(cell_of(&g, main, "scene-footprints", 7).ends_with("SPL 0.38"));
    assert!(cell_of(&g, main, "scene-footprints", 10).starts_with("1.00 SPL 0.36"));
    assert!(readme.contains("every trained rung within 0.05 of its specialist (b-far 0.98, b-dense 0.95, the City 1.00)"));
    assert!(g.contains("| bounded | no trained rung more than 0.05 below its best specialist (study under strong-novelty) |") && g.contains("city 1.00 vs 0.98 | yes |"));
    assert!(readme.contains(
        "each family left out (seed 1) 1.00 (maze), 0.79 (forest), 0.95 (clutter), 0.92 (blocks)"
    ));
    for (family, v) in [
        ("maze", "1.00"),
        ("forest", "0.79"),
        ("clutter", "0.95"),
        ("blocks", "0.92"),
    ] {
        assert!(
            g.contains(&format!("| bounded | {family} | {v} [")),
            "GUIDED.md: bounded, {family} left out"
        );
    }
    assert!(readme.contains("It ships by the rule as `models/guided` (median seed's scene mean 0.72 against version 3's 0.54)"));
    assert!(g.contains("- `bounded`: The median seed by its scene mean is seed 1 (0.72;") && g.contains("version 3's scene mean is 0.54; its worst scene against version 3's is +0.01. **By the rule it ships.**"));
    assert!(g.contains("By the arm rule, arm `bounded` (seed 1) ships as `models/guided`."));
    let card = read("models/guided/card.md");
    assert!(card.contains(
        "bench.generalist.guided's shipping rule: The median seed by its scene mean is seed 1"
    ));
    assert!(readme.contains("on its card the maze 0.90, the forest 0.35, the footprints 1.00, the grove 0.62, Scenario B 1.00, the City 0.99"));
    for (row, v) in [
        ("the maze scene (held out)", "0.90"),
        ("the forest scene (held out)", "0.35"),
        ("the footprints scene (held out)", "1.00"),
        ("the grove scene (held out)", "0.62"),
        ("Scenario B", "1.00"),
        ("the City", "0.99"),
    ] {
        let line = card
            .lines()
            .find(|l| l.starts_with(&format!("| {row} |")))
            .unwrap();
        assert!(line.contains(&format!("| {v} [")), "{line}");
    }
}

/// The README's reading of memory round four against MEMORY-4.md.
#[test]
fn readme_memory_round_four_figures_disagree_with_memory_4_md() {
    let readme = flat(&read("README.md"));
    let m = read("docs/results/memory/MEMORY-4.md");
    assert!(readme.contains("scores IQM 0.68 [0.32, 0.87] in `b-dense` with the window (its own MLP) and 0.84 [0.79, 0.90] without: still not met, and no evidence of the window's effect"));
    assert!(m.contains("| fast+mapnet |") && m.contains("| 0.68 [0.32, 0.87] |"));
    assert!(m.contains("| fast |") && m.contains("| 0.84 [0.79, 0.90] |"));
    assert!(m.contains("IQM 0.68: **not met**"));
    assert!(m.contains(": **no evidence**"));
}

/// The README's reading of the collapse, version 4 and the log-std floor against their reports.
#[test]
fn readme_stability_figures_disagree_with_their_reports() {
    let readme = flat(&read("README.md"));
    let floor = read("docs/results/generalist-v4/floor/FLOOR.md");
    let v4 = read("docs/results/generalist-v4/GENERALIST-4.md");
    assert!(readme.contains("the generator families 0.86-0.98 (0.81-0.96), the City 0.94 (0.88) and the grove 0.68 (0.53), but the example forest 0.12 (0.21) and maze 0.40 (0.42), so by version 3's rule it does not ship"));
    for row in [
        "| scene-maze | 0.40 [0.02, 0.65] SPL 0.09 | 0.42 [",
        "| scene-forest | 0.12 [0.10, 0.14] SPL 0.06 | 0.21 [",
        "| scene-grove | 0.68 [0.57, 0.74] SPL 0.16 | 0.53 [",
        "| family-maze | 0.86 [0.78, 0.96] SPL 0.38 | 0.81 [",
        "| family-blocks | 0.98 [0.97, 0.99] SPL 0.45 | 0.96 [",
        "| rung-city | 0.94 [0.92, 0.95] SPL 0.35 | 0.88 [",
        "**By the rule it would not ship.**",
    ] {
        assert!(floor.contains(row), "FLOOR.md should hold `{row}`");
    }
    assert!(v4.contains("**It does not ship.**"));
    // "entropy to about -6.4": the dense run's last eighth, without the bonus
    let stability = read("docs/results/generalist-guided/stability/STABILITY.md");
    assert!(
        readme.contains("collapses (entropy to about -6.4, half of each epoch's samples clipped")
    );
    assert!(stability.contains("| 13,500,416 | -6.38 |"));
}
