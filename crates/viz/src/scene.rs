//! One top-down scene: walls, obstacles, target, start, path, and the UAV with its ray fan.

use crate::canvas::{self, Area, DrawResult};
use crate::error::VizError;
use crate::palette;
use plotters::prelude::*;
use reppo_sim::{HitKind, Pose, RayHit, SceneDesc, Shape, Vec2};
use std::path::Path;

/// What to draw over a scene, and at what size.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneView {
    /// The UAV's pose and its ray readings at that pose, if the UAV is to be drawn.
    pub uav: Option<(Pose, Vec<RayHit>)>,
    /// The path flown so far, world metres (drawn as a polyline; may be empty).
    pub path: Vec<Vec2>,
    /// Title above the scene (empty for none).
    pub title: String,
    /// Picture width, pixels.
    pub width: u32,
    /// Picture height, pixels.
    pub height: u32,
}

impl Default for SceneView {
    fn default() -> Self {
        Self {
            uav: None,
            path: Vec::new(),
            title: String::new(),
            width: 800,
            height: 840,
        }
    }
}

impl SceneView {
    /// An 800 x 840 view with `title`, no UAV and no path.
    pub fn new(title: impl Into<String>) -> Self {
        Self {
            title: title.into(),
            ..Self::default()
        }
    }

    /// The view of `scene` at its start: the UAV at the start pose with `hits`.
    pub fn at_start(scene: &SceneDesc, hits: Vec<RayHit>, title: impl Into<String>) -> Self {
        Self {
            uav: Some((scene.start, hits)),
            path: vec![scene.start.pos],
            ..Self::new(title)
        }
    }

    /// Sets the picture size.
    pub fn with_size(mut self, width: u32, height: u32) -> Self {
        self.width = width;
        self.height = height;
        self
    }
}

/// Where world coordinates land in a rendered picture (pixels, y down).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PixelMap {
    /// Pixel of the world point `(x_min, y_max)` (top-left of the plotted square).
    pub top_left: (i32, i32),
    /// Pixel of the world point `(x_max, y_min)` (bottom-right).
    pub bottom_right: (i32, i32),
    /// World x range plotted, metres.
    pub x_range: (f64, f64),
    /// World y range plotted, metres.
    pub y_range: (f64, f64),
}

impl PixelMap {
    /// The pixel `(column, row)` at world point `p` (rounded; may lie outside the picture).
    pub fn to_pixel(&self, p: Vec2) -> (i32, i32) {
        let fx = (p.x as f64 - self.x_range.0) / (self.x_range.1 - self.x_range.0);
        let fy = (self.y_range.1 - p.y as f64) / (self.y_range.1 - self.y_range.0);
        let (l, t) = self.top_left;
        let (r, b) = self.bottom_right;
        (
            l + ((r - l) as f64 * fx).round() as i32,
            t + ((b - t) as f64 * fy).round() as i32,
        )
    }

    /// Pixels per metre along x.
    pub fn pixels_per_metre(&self) -> f64 {
        (self.bottom_right.0 - self.top_left.0) as f64 / (self.x_range.1 - self.x_range.0)
    }
}

/// Renders `scene` with `view`'s overlays to the PNG file `out`.
///
/// Errors: [`VizError::Io`] naming `out` if the file cannot be created,
/// [`VizError::Invalid`] for a zero size or a name not ending in `.png`.
pub fn render_scene(scene: &SceneDesc, view: &SceneView, out: &Path) -> Result<(), VizError> {
    let buf = render_scene_rgb(scene, view)?;
    canvas::save_png(&buf, view.width, view.height, out)
}

/// Renders `scene` with `view`'s overlays into an RGB8 buffer of
/// `view.width * view.height * 3` bytes, row-major from the top-left pixel.
pub fn render_scene_rgb(scene: &SceneDesc, view: &SceneView) -> Result<Vec<u8>, VizError> {
    render_scene_rgb_mapped(scene, view).map(|(buf, _)| buf)
}

/// [`render_scene_rgb`], also returning where world points landed.
pub fn render_scene_rgb_mapped(
    scene: &SceneDesc,
    view: &SceneView,
) -> Result<(Vec<u8>, PixelMap), VizError> {
    canvas::draw_rgb(view.width, view.height, "in-memory buffer", |area| {
        area.fill(&palette::BACKGROUND)?;
        let uav = view.uav.as_ref().map(|(p, h)| (p, h.as_slice()));
        draw_scene_panel(area, scene, uav, &view.path, &view.title)
    })
}

/// Font sizes and stroke widths for a panel of this pixel size.
pub(crate) struct PanelStyle {
    pub title_px: f64,
    pub tick_px: f64,
    pub stroke: u32,
}

impl PanelStyle {
    pub(crate) fn for_size(w: u32, h: u32) -> Self {
        let s = (w.min(h) as f64 / 800.0).clamp(0.35, 2.0);
        Self {
            title_px: (24.0 * s).max(17.0),
            tick_px: (15.0 * s).max(11.0),
            stroke: if s >= 0.7 { 2 } else { 1 },
        }
    }
}

/// Draws one scene panel filling `area` (title strip on top, then a square map with
/// metre axes) and returns the world-to-pixel map.
pub(crate) fn draw_scene_panel(
    area: &Area<'_>,
    scene: &SceneDesc,
    uav: Option<(&Pose, &[RayHit])>,
    path: &[Vec2],
    title: &str,
) -> DrawResult<PixelMap> {
    let (w, h) = area.dim_in_pixel();
    let st = PanelStyle::for_size(w, h);
    let area = if title.is_empty() {
        area.clone()
    } else {
        area.titled(title, canvas::text_style(st.title_px))?
    };
    // A square plotting region centred in what is left, with room for tick labels.
    let (w, h) = area.dim_in_pixel();
    let margin = (st.tick_px * 0.8) as i32;
    let x_lab = (st.tick_px * 2.6) as i32;
    let y_lab = (st.tick_px * 3.2) as i32;
    let side = (w as i32 - 2 * margin - y_lab)
        .min(h as i32 - 2 * margin - x_lab)
        .max(8);
    let left = (w as i32 - side - y_lab) / 2;
    let top = (h as i32 - side - x_lab) / 2;
    let sub = area.shrink(
        (left.max(0), top.max(0)),
        ((side + y_lab) as u32, (side + x_lab) as u32),
    );

    let hs = scene.half_size as f64;
    let ext = hs + 1.3; // the border walls are 1 m thick just outside the square
    let mut chart = ChartBuilder::on(&sub)
        .x_label_area_size(x_lab)
        .y_label_area_size(y_lab)
        .build_cartesian_2d(-ext..ext, -ext..ext)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_labels(5)
        .y_labels(5)
        .label_style(canvas::text_style(st.tick_px))
        .x_label_formatter(&|v| format!("{v:.0}"))
        .y_label_formatter(&|v| format!("{v:.0}"))
        .draw()?;
    let map = PixelMap {
        top_left: chart.backend_coord(&(-ext, ext)),
        bottom_right: chart.backend_coord(&(ext, -ext)),
        x_range: (-ext, ext),
        y_range: (-ext, ext),
    };
    let ppm = map.pixels_per_metre();
    let stroke = st.stroke;

    // Outside a scene's non-square arena: shaded, the arena itself left white.
    if !scene.arena.is_empty() {
        chart.draw_series(std::iter::once(Rectangle::new(
            [(-hs, -hs), (hs, hs)],
            palette::OUTSIDE.filled(),
        )))?;
        chart.draw_series(std::iter::once(Polygon::new(
            scene
                .arena
                .iter()
                .map(|p| (p.x as f64, p.y as f64))
                .collect::<Vec<_>>(),
            WHITE.filled(),
        )))?;
    }
    // A scene's polygons filled, obstacles, segments (polygon edges, arena walls) as
    // lines, then the border walls on top.
    for ring in &scene.polygons {
        chart.draw_series(std::iter::once(Polygon::new(
            ring.iter()
                .map(|p| (p.x as f64, p.y as f64))
                .collect::<Vec<_>>(),
            palette::OBSTACLE.filled(),
        )))?;
    }
    for s in &scene.obstacles {
        let color = match s {
            Shape::Box { .. } => palette::OBSTACLE,
            Shape::Circle { .. } => palette::TREE,
            Shape::Segment { a, b } => {
                chart.draw_series(std::iter::once(PathElement::new(
                    vec![(a.x as f64, a.y as f64), (b.x as f64, b.y as f64)],
                    palette::WALL.stroke_width(stroke + 1),
                )))?;
                continue;
            }
        };
        chart.draw_series(std::iter::once(Polygon::new(
            shape_outline(s),
            color.filled(),
        )))?;
    }
    for s in &scene.walls {
        chart.draw_series(std::iter::once(Polygon::new(
            shape_outline(s),
            palette::WALL.filled(),
        )))?;
    }

    // Target: a disc of its true radius, with a halo ring when it would be tiny.
    let t = &scene.target;
    draw_disc(
        &mut chart,
        t.center,
        t.radius,
        palette::TARGET,
        ppm,
        5.0,
        stroke,
    )?;

    // Path so far.
    if path.len() >= 2 {
        chart.draw_series(std::iter::once(PathElement::new(
            path.iter()
                .map(|p| (p.x as f64, p.y as f64))
                .collect::<Vec<_>>(),
            palette::PATH.stroke_width(stroke),
        )))?;
    }

    // Start: a hollow square.
    let half = (0.6f64).max(5.0 / ppm);
    let (sx, sy) = (scene.start.pos.x as f64, scene.start.pos.y as f64);
    chart.draw_series(std::iter::once(PathElement::new(
        vec![
            (sx - half, sy - half),
            (sx + half, sy - half),
            (sx + half, sy + half),
            (sx - half, sy + half),
            (sx - half, sy - half),
        ],
        palette::START.stroke_width(stroke),
    )))?;

    if let Some((pose, hits)) = uav {
        draw_rays(&mut chart, scene, pose, hits, stroke)?;
        let r = scene.uav_radius;
        draw_disc(&mut chart, pose.pos, r, palette::UAV, ppm, 4.0, stroke)?;
        // Heading tick from the centre to past the rim.
        let len = (2.5 * r as f64).max(10.0 / ppm);
        let d = Vec2::from_angle(pose.heading);
        let (px, py) = (pose.pos.x as f64, pose.pos.y as f64);
        chart.draw_series(std::iter::once(PathElement::new(
            vec![(px, py), (px + d.x as f64 * len, py + d.y as f64 * len)],
            palette::HEADING.stroke_width(stroke + 1),
        )))?;
    }
    Ok(map)
}

type Chart<'a, 'b> = ChartContext<
    'a,
    BitMapBackend<'b>,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

/// The ray fan: each ray from the UAV to where its sphere stopped, coloured by what it
/// hit; for hits, the cast sphere's outline at contact.
fn draw_rays(
    chart: &mut Chart<'_, '_>,
    scene: &SceneDesc,
    pose: &Pose,
    hits: &[RayHit],
    stroke: u32,
) -> DrawResult<()> {
    let (px, py) = (pose.pos.x as f64, pose.pos.y as f64);
    let cast_r = scene.sensor.cast_radius;
    // Void rays first so the informative ones sit on top.
    for pass in [HitKind::Void, HitKind::Obstacle, HitKind::Target] {
        for (k, (hit, off)) in hits.iter().zip(&scene.sensor.offsets).enumerate() {
            if hit.kind != pass {
                continue;
            }
            let color = ray_color(hit.kind);
            let d = Vec2::from_angle(pose.heading + off);
            // A space world's tilted rays are drawn as their horizontal projections.
            let flat = scene.sensor.elevations.get(k).map_or(1.0, |e| e.cos());
            let end = pose.pos + d.scale(hit.distance * flat);
            chart.draw_series(std::iter::once(PathElement::new(
                vec![(px, py), (end.x as f64, end.y as f64)],
                color.stroke_width(stroke),
            )))?;
            if hit.kind != HitKind::Void && cast_r > 0.0 {
                chart.draw_series(std::iter::once(PathElement::new(
                    circle_points(end, cast_r, true),
                    color.stroke_width(1),
                )))?;
            }
        }
    }
    Ok(())
}

/// The colour of a ray by what it hit.
pub(crate) fn ray_color(kind: HitKind) -> RGBColor {
    match kind {
        HitKind::Void => palette::RAY_VOID,
        HitKind::Obstacle => palette::RAY_OBSTACLE,
        HitKind::Target => palette::RAY_TARGET,
    }
}

/// A filled disc of true radius `r`; if that is under `min_px` pixels, also a ring of
/// `min_px` so it can be found.
fn draw_disc(
    chart: &mut Chart<'_, '_>,
    c: Vec2,
    r: f32,
    color: RGBColor,
    ppm: f64,
    min_px: f64,
    stroke: u32,
) -> DrawResult<()> {
    chart.draw_series(std::iter::once(Polygon::new(
        circle_points(c, r, false),
        color.filled(),
    )))?;
    if (r as f64) * ppm < min_px {
        chart.draw_series(std::iter::once(PathElement::new(
            circle_points(c, (min_px / ppm) as f32, true),
            color.stroke_width(stroke),
        )))?;
    }
    Ok(())
}

/// Points of a circle in world coordinates (`closed` repeats the first at the end).
fn circle_points(c: Vec2, r: f32, closed: bool) -> Vec<(f64, f64)> {
    const N: usize = 48;
    let n = if closed { N + 1 } else { N };
    (0..n)
        .map(|i| {
            let a = std::f64::consts::TAU * i as f64 / N as f64;
            (
                c.x as f64 + r as f64 * a.cos(),
                c.y as f64 + r as f64 * a.sin(),
            )
        })
        .collect()
}

/// The outline of an obstacle shape in world coordinates.
fn shape_outline(s: &Shape) -> Vec<(f64, f64)> {
    match *s {
        Shape::Box { center, half, yaw } => {
            let (sn, cs) = yaw.sin_cos();
            [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
                .iter()
                .map(|&(sx, sy)| {
                    let p = center + Vec2::new(sx * half.x, sy * half.y).rotate_cs(cs, sn);
                    (p.x as f64, p.y as f64)
                })
                .collect()
        }
        Shape::Circle { center, radius } => circle_points(center, radius, false),
        Shape::Segment { a, b } => vec![(a.x as f64, a.y as f64), (b.x as f64, b.y as f64)],
    }
}
