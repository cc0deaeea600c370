//! Pictures of a flown episode: frame strips (the paper's Figures 9-10) and GIFs.

use crate::canvas::{self, Area, DrawResult};
use crate::error::VizError;
use crate::palette;
use crate::scene::draw_scene_panel;
use plotters::prelude::*;
use reppo_sim::{Pose, RayHit, Trace, Vec2};
use std::path::Path;

/// Panels per episode in the paper's figures.
pub const DEFAULT_FRAMES: usize = 4;

/// Pixel size of one frame panel in the strips.
const PANEL_W: u32 = 440;
const PANEL_H: u32 = 470;
/// Height of the strip naming an episode above its row of panels.
const HEADER_H: u32 = 36;
/// Pixel size of a GIF frame.
const GIF_W: u32 = 520;
const GIF_H: u32 = 560;

/// `frames` times evenly spaced over an episode of `len` steps, from 0 (the start,
/// before the first step) to `len` (after the last), rounded to whole steps, without
/// repeats (so fewer than `frames` when the episode is shorter).
pub fn frame_times(len: u32, frames: usize) -> Vec<u32> {
    let mut out: Vec<u32> = match frames {
        0 => Vec::new(),
        1 => vec![len],
        n => (0..n)
            .map(|i| ((i as f64 * len as f64) / (n - 1) as f64).round() as u32)
            .collect(),
    };
    out.dedup();
    out
}

/// The UAV's pose and readings after `t` steps (0: the initial state).
fn state_at(trace: &Trace, t: u32) -> (Pose, &[RayHit]) {
    match t.checked_sub(1).and_then(|i| trace.steps.get(i as usize)) {
        Some(s) => (s.pose, &s.hits),
        None => (trace.initial.pose, &trace.initial.hits),
    }
}

/// The path flown during the first `t` steps, starting at the start.
fn path_to(trace: &Trace, t: u32) -> Vec<Vec2> {
    std::iter::once(trace.initial.pose.pos)
        .chain(trace.steps.iter().take(t as usize).map(|s| s.pose.pos))
        .collect()
}

fn length(trace: &Trace) -> u32 {
    trace.steps.len() as u32
}

/// Caption of the panel at time `t`: the step, and the outcome on the last one.
fn caption(trace: &Trace, t: u32) -> String {
    if t == length(trace) && t > 0 {
        format!("t = {t} ({})", trace.summary.outcome.name())
    } else {
        format!("t = {t}")
    }
}

/// One line naming the episode and how it ended.
fn header(trace: &Trace) -> String {
    format!(
        "Scenario {} · seed {} · {} policy: {} after {} steps, return {:.2}",
        trace.scene.scenario.label(),
        trace.episode_seed,
        trace.policy,
        trace.summary.outcome.name(),
        trace.summary.length,
        trace.summary.ret
    )
}

/// Draws a header line and `frames` panels side by side into `area`.
fn draw_row(area: &Area<'_>, trace: &Trace, frames: usize) -> DrawResult<()> {
    let (top, body) = area.split_vertically(HEADER_H);
    top.draw_text(
        &header(trace),
        &canvas::text_style(18.0).pos(plotters::style::text_anchor::Pos::new(
            plotters::style::text_anchor::HPos::Left,
            plotters::style::text_anchor::VPos::Center,
        )),
        (12, HEADER_H as i32 / 2),
    )?;
    let header_w = top
        .estimate_text_size(&header(trace), &canvas::text_style(18.0))?
        .0 as i32;
    draw_legend(&top, HEADER_H as i32 / 2, 12 + header_w + 24)?;
    let times = frame_times(length(trace), frames);
    let panels = body.split_evenly((1, frames));
    for (panel, &t) in panels.iter().zip(&times) {
        let (pose, hits) = state_at(trace, t);
        draw_scene_panel(
            panel,
            &trace.scene,
            Some((&pose, hits)),
            &path_to(trace, t),
            &caption(trace, t),
        )?;
    }
    Ok(())
}

/// A one-line key of the colours, right-aligned in `area` at row `y`; left out when it
/// would start left of `min_x` (a narrow figure).
fn draw_legend(area: &Area<'_>, y: i32, min_x: i32) -> DrawResult<()> {
    use plotters::style::text_anchor::{HPos, Pos, VPos};
    let items: [(&str, RGBColor, bool); 8] = [
        ("building/pillar", palette::OBSTACLE, true),
        ("tree", palette::TREE, true),
        ("target", palette::TARGET, true),
        ("UAV", palette::UAV, true),
        ("path", palette::PATH, false),
        ("ray: void", palette::RAY_VOID, false),
        ("obstacle", palette::RAY_OBSTACLE, false),
        ("target", palette::RAY_TARGET, false),
    ];
    let style = canvas::text_style(14.0).pos(Pos::new(HPos::Left, VPos::Center));
    let widths: Vec<i32> = items
        .iter()
        .map(|(label, ..)| {
            area.estimate_text_size(label, &style)
                .map(|(w, _)| w as i32 + 30)
        })
        .collect::<Result<_, _>>()?;
    let (w, _) = area.dim_in_pixel();
    let mut x = w as i32 - 12 - widths.iter().sum::<i32>();
    if x < min_x {
        return Ok(());
    }
    for ((label, color, filled), dx) in items.iter().zip(&widths) {
        if *filled {
            area.draw(&Rectangle::new(
                [(x, y - 6), (x + 14, y + 6)],
                color.filled(),
            ))?;
        } else {
            area.draw(&PathElement::new(
                vec![(x - 2, y), (x + 16, y)],
                color.stroke_width(3),
            ))?;
        }
        area.draw_text(label, &style, (x + 20, y))?;
        x += dx;
    }
    Ok(())
}

fn check_frames(frames: usize) -> Result<(), VizError> {
    if frames == 0 || frames > 64 {
        return Err(VizError::Invalid(format!(
            "{frames} frames per episode (1..=64)"
        )));
    }
    Ok(())
}

/// Renders one episode as `frames` panels side by side ([`DEFAULT_FRAMES`] in the
/// paper) at [`frame_times`]: each shows the path flown so far and the UAV with its ray
/// fan at that time, captioned with the step (and the outcome on the last panel).
/// Writes the PNG `out`.
pub fn render_episode_frames(trace: &Trace, frames: usize, out: &Path) -> Result<(), VizError> {
    render_episodes_figure(std::slice::from_ref(trace), frames, out)
}

/// Renders several episodes as rows of [`render_episode_frames`] panels (the paper's
/// Figures 9-10 show 2 episodes x 4 frames), each row headed by the episode's scenario,
/// seed, policy, outcome, length and return. Writes the PNG `out`.
pub fn render_episodes_figure(traces: &[Trace], frames: usize, out: &Path) -> Result<(), VizError> {
    check_frames(frames)?;
    if traces.is_empty() {
        return Err(VizError::Invalid("no episodes to draw".into()));
    }
    let width = PANEL_W * frames as u32;
    let row_h = HEADER_H + PANEL_H;
    let height = row_h * traces.len() as u32;
    let (buf, ()) = canvas::draw_rgb(width, height, &out.display().to_string(), |area| {
        area.fill(&palette::BACKGROUND)?;
        for (row, trace) in area.split_evenly((traces.len(), 1)).iter().zip(traces) {
            draw_row(row, trace, frames)?;
        }
        Ok(())
    })?;
    canvas::save_png(&buf, width, height, out)
}

/// Writes an animated GIF of the episode at `out`: at most `max_frames` frames at
/// [`frame_times`] (the start and the end always included), each shown for
/// `frame_delay_ms` milliseconds (GIF resolution is 10 ms), looping forever.
pub fn render_episode_gif(
    trace: &Trace,
    out: &Path,
    frame_delay_ms: u32,
    max_frames: usize,
) -> Result<(), VizError> {
    if max_frames == 0 {
        return Err(VizError::Invalid("a GIF needs at least one frame".into()));
    }
    canvas::prepare_output(out, "gif")?;
    let target = out.display().to_string();
    // `prepare_output` already proved the file can be created, so a failure here is
    // an encoder error.
    let mut gif = BitMapBackend::gif(out, (GIF_W, GIF_H), frame_delay_ms)
        .map_err(|e| canvas::draw_err(&target, e))?;
    let len = length(trace);
    let title = format!(
        "Scenario {} · seed {} · {}",
        trace.scene.scenario.label(),
        trace.episode_seed,
        trace.policy
    );
    for t in frame_times(len, max_frames) {
        let (buf, ()) = canvas::draw_rgb(GIF_W, GIF_H, &target, |area| {
            area.fill(&palette::BACKGROUND)?;
            let (pose, hits) = state_at(trace, t);
            let cap = format!("{title}: {} / {len}", caption(trace, t));
            draw_scene_panel(
                area,
                &trace.scene,
                Some((&pose, hits)),
                &path_to(trace, t),
                &cap,
            )?;
            Ok(())
        })?;
        gif.blit_bitmap((0, 0), (GIF_W, GIF_H), &buf)
            .map_err(|e| canvas::draw_err(&target, e))?;
        gif.present().map_err(|e| canvas::draw_err(&target, e))?;
    }
    Ok(())
}
