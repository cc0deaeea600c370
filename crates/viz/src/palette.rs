//! The colours of every picture (public so tests and other tools can match pixels).

use plotters::style::RGBColor;

/// Background.
pub const BACKGROUND: RGBColor = RGBColor(255, 255, 255);
/// Border walls.
pub const WALL: RGBColor = RGBColor(0, 0, 0);
/// Outside a scene's arena (unreachable ground).
pub const OUTSIDE: RGBColor = RGBColor(225, 225, 225);
/// Box obstacles: pillars and buildings.
pub const OBSTACLE: RGBColor = RGBColor(85, 85, 85);
/// Circle obstacles: trees.
pub const TREE: RGBColor = RGBColor(46, 94, 52);
/// The target disc.
pub const TARGET: RGBColor = RGBColor(230, 0, 190);
/// The UAV disc.
pub const UAV: RGBColor = RGBColor(25, 80, 230);
/// The UAV's heading tick.
pub const HEADING: RGBColor = RGBColor(0, 20, 90);
/// The flown path.
pub const PATH: RGBColor = RGBColor(90, 150, 245);
/// The start marker.
pub const START: RGBColor = RGBColor(0, 0, 0);
/// A ray that hit nothing.
pub const RAY_VOID: RGBColor = RGBColor(190, 190, 190);
/// A ray that hit an obstacle or wall.
pub const RAY_OBSTACLE: RGBColor = RGBColor(240, 90, 20);
/// A ray that hit the target.
pub const RAY_TARGET: RGBColor = RGBColor(0, 175, 60);
/// Text and axes.
pub const TEXT: RGBColor = RGBColor(0, 0, 0);

/// Distinct line colours for curve series (Tableau 10), cycled.
pub const SERIES: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// The colour of series `i`.
pub fn series_color(i: usize) -> RGBColor {
    SERIES[i % SERIES.len()]
}
