//! `reppo view`: one self-contained HTML file that replays traced episodes in a browser.
//!
//! The page (`viewer.html`, plain JavaScript on two canvases, no library, no network)
//! draws the layout, the target, the UAV with its ray fan coloured by label and the path
//! so far, with play / pause, step buttons, a frame slider, an episode picker and a plot of
//! the reward terms. The traces are inlined as JSON, trimmed to what the page draws (the
//! observation vectors are left out, since the hits carry the same information).

use crate::VizError;
use reppo_sim::trace::Trace;
use serde_json::{json, Value};

const TEMPLATE: &str = include_str!("viewer.html");
const PLACEHOLDER: &str = "/*REPPO_DATA*/";

/// Most episodes one page holds (each costs about 2 kB per 10 steps).
pub const MAX_VIEWER_EPISODES: usize = 100;

/// The data one episode contributes to the page.
fn episode_value(t: &Trace) -> Value {
    let steps: Vec<Value> = t
        .steps
        .iter()
        .map(|s| {
            json!({
                "t": s.t,
                "pose": s.pose,
                "hits": s.hits,
                "reward": s.reward,
                "components": s.components,
                "outcome": s.outcome,
            })
        })
        .collect();
    json!({
        "policy": t.policy,
        // A string: a JavaScript number keeps 53 bits, and a seed shown rounded
        // (13552094220808356000) would replay another episode.
        "episode_seed": t.episode_seed.to_string(),
        "scene": t.scene,
        "initial": {"pose": t.initial.pose, "hits": t.initial.hits},
        "steps": steps,
        "summary": t.summary,
    })
}

/// The viewer page for `traces` as one HTML string.
///
/// Errors when there is no episode or more than [`MAX_VIEWER_EPISODES`].
pub fn viewer_html(traces: &[Trace]) -> Result<String, VizError> {
    if traces.is_empty() || traces.len() > MAX_VIEWER_EPISODES {
        return Err(VizError::Invalid(format!(
            "the viewer takes 1 to {MAX_VIEWER_EPISODES} episodes, got {}",
            traces.len()
        )));
    }
    let episodes: Vec<Value> = traces.iter().map(episode_value).collect();
    let data = json!({"schema": "reppo-viewer/1", "episodes": episodes});
    // `<` never needs to appear in JSON text: escaping it keeps `</script>` or `<!--` in
    // a policy name from ending the data block early.
    let text = serde_json::to_string(&data)
        .map_err(|e| VizError::Invalid(format!("cannot serialise the traces: {e}")))?
        .replace('<', "\\u003c");
    Ok(TEMPLATE.replacen(PLACEHOLDER, &text, 1))
}
