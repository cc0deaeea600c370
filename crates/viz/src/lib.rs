//! Pictures of the RE-PPO world: top-down scenes with ray fans and paths, episode
//! frame strips (the paper's Figures 9-10), animated GIFs, and training curves with
//! standard-deviation bands (Figures 7-8).
//!
//! Everything renders with `plotters`' pure-Rust bitmap backend; text uses a bundled
//! DejaVu Sans font (see `fonts/LICENSE-DejaVu.txt`), so no system font or library is
//! needed. PNG outputs must have a `.png` extension.
//!
//! * [`render_scene`], [`render_scene_rgb`]: one scene with an optional UAV and path.
//! * [`render_episode_frames`], [`render_episodes_figure`]: panels at evenly spaced times.
//! * [`render_episode_gif`]: an animation of one episode.
//! * [`plot_curves`], [`smooth`]: learning curves.
//! * [`viewer_html`]: a self-contained HTML page that replays episodes in a browser.
//! * [`render_side_view`]: a space world's episode seen from the south (x and height).
//!
//! This crate knows nothing of neural networks.
#![warn(missing_docs)]

mod canvas;
pub mod curves;
pub mod episode;
mod error;
mod font;
pub mod palette;
pub mod scene;
pub mod side;
pub mod viewer;

pub use curves::{plot_curves, smooth, CurvePanel, Series};
pub use episode::{
    frame_times, render_episode_frames, render_episode_gif, render_episodes_figure, DEFAULT_FRAMES,
};
pub use error::VizError;
pub use scene::{render_scene, render_scene_rgb, render_scene_rgb_mapped, PixelMap, SceneView};
pub use side::render_side_view;
pub use viewer::{viewer_html, MAX_VIEWER_EPISODES};

#[cfg(test)]
mod tests;
