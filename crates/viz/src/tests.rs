//! Rendering tests: files, sizes, pixel colours at known world points, GIF frames.

use crate::palette;
use crate::*;
use plotters::style::RGBColor;
use reppo_sim::{HitKind, ObsMode, ScenarioKind, SceneDesc, Shape, SimConfig, Trace, UavEnv, Vec2};
use std::path::Path;

fn env(kind: ScenarioKind, seed: u64) -> UavEnv {
    UavEnv::new(&SimConfig::for_scenario(kind), seed)
}

/// A deterministic pseudo-random policy (the viz crate has no rand dependency).
fn random_policy(seed: u64) -> impl FnMut(&UavEnv, &[f32]) -> Vec<f32> {
    let mut s = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    move |_, _| {
        let mut next = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 40) as f32 / (1u64 << 24) as f32) * 2.0 - 1.0
        };
        vec![next(), 0.5 * next()]
    }
}

fn trace(kind: ScenarioKind, seed: u64) -> Trace {
    Trace::record(
        &SimConfig::for_scenario(kind),
        seed,
        "random",
        ObsMode::Absolute,
        random_policy(seed),
    )
}

/// Width and height from a PNG's IHDR chunk.
fn png_size(path: &Path) -> (u32, u32) {
    let b = std::fs::read(path).unwrap();
    assert_eq!(
        &b[..8],
        b"\x89PNG\r\n\x1a\n",
        "{} is not a PNG",
        path.display()
    );
    assert_eq!(&b[12..16], b"IHDR");
    let be = |i: usize| u32::from_be_bytes([b[i], b[i + 1], b[i + 2], b[i + 3]]);
    (be(16), be(20))
}

fn pixel(buf: &[u8], width: u32, (x, y): (i32, i32)) -> RGBColor {
    let i = (y as usize * width as usize + x as usize) * 3;
    RGBColor(buf[i], buf[i + 1], buf[i + 2])
}

/// Whether `color` occurs within `r` pixels of `at`.
fn near(buf: &[u8], width: u32, height: u32, at: (i32, i32), r: i32, color: RGBColor) -> bool {
    (-r..=r).any(|dy| {
        (-r..=r).any(|dx| {
            let (x, y) = (at.0 + dx, at.1 + dy);
            x >= 0
                && y >= 0
                && x < width as i32
                && y < height as i32
                && pixel(buf, width, (x, y)) == color
        })
    })
}

#[test]
fn every_scenario_renders_a_png_of_the_requested_size() {
    let dir = tempfile::tempdir().unwrap();
    for kind in [ScenarioKind::A, ScenarioKind::B, ScenarioKind::City] {
        let e = env(kind, 7);
        let scene = SceneDesc::of(&e);
        let view = SceneView::at_start(
            &scene,
            e.hits().to_vec(),
            format!("Scenario {}", kind.name()),
        )
        .with_size(640, 680);
        let out = dir.path().join(format!("scene_{}.png", kind.name()));
        render_scene(&scene, &view, &out).unwrap();
        assert_eq!(png_size(&out), (640, 680));
    }
}

#[test]
fn pixels_at_known_points_have_the_palette_colours() {
    for kind in [ScenarioKind::B, ScenarioKind::City] {
        let e = env(kind, 3);
        let scene = SceneDesc::of(&e);
        let view = SceneView::new("");
        let (buf, map) = render_scene_rgb_mapped(&scene, &view).unwrap();
        assert_eq!(buf.len(), (view.width * view.height * 3) as usize);
        let (w, h) = (view.width, view.height);
        let t = scene.target.center;
        assert_eq!(
            pixel(&buf, w, map.to_pixel(t)),
            palette::TARGET,
            "{kind:?} target centre"
        );
        // An obstacle centre away from the target and start marker.
        let far = |c: Vec2| (c - t).length() > 3.0 && (c - scene.start.pos).length() > 3.0;
        let boxed = scene
            .obstacles
            .iter()
            .find(|s| matches!(s, Shape::Box { .. }) && far(s.center()))
            .unwrap();
        assert_eq!(
            pixel(&buf, w, map.to_pixel(boxed.center())),
            palette::OBSTACLE,
            "{kind:?} box"
        );
        if kind == ScenarioKind::City {
            let tree = scene
                .obstacles
                .iter()
                .find(|s| matches!(s, Shape::Circle { .. }) && far(s.center()))
                .unwrap();
            assert_eq!(
                pixel(&buf, w, map.to_pixel(tree.center())),
                palette::TREE,
                "tree"
            );
        }
        let wall = Vec2::new(scene.half_size + 0.5, 0.0);
        assert_eq!(
            pixel(&buf, w, map.to_pixel(wall)),
            palette::WALL,
            "{kind:?} wall"
        );
        // The corner outside the walls is background.
        assert_eq!(pixel(&buf, w, (2, h as i32 - 2)), palette::BACKGROUND);
    }
}

#[test]
fn rays_are_coloured_by_what_they_hit() {
    let e = env(ScenarioKind::B, 11);
    let scene = SceneDesc::of(&e);
    let pose = e.pose();
    let hits = e.hits().to_vec();
    let view = SceneView::at_start(&scene, hits.clone(), "rays");
    let (buf, map) = render_scene_rgb_mapped(&scene, &view).unwrap();
    let mut checked = [false; 2];
    for (hit, off) in hits.iter().zip(&scene.sensor.offsets) {
        let (frac, color, slot) = match hit.kind {
            HitKind::Void => (0.8, palette::RAY_VOID, 0),
            HitKind::Obstacle if hit.distance > 4.0 => (0.6, palette::RAY_OBSTACLE, 1),
            _ => continue,
        };
        let p = pose.pos + Vec2::from_angle(pose.heading + off).scale(frac * hit.distance);
        assert!(
            near(&buf, view.width, view.height, map.to_pixel(p), 1, color),
            "{hit:?} at {off}"
        );
        checked[slot] = true;
    }
    assert!(checked[0] || checked[1], "no ray checked: {hits:?}");
    // The UAV's centre is the UAV colour (the heading tick starts there, so look around).
    assert!(near(
        &buf,
        view.width,
        view.height,
        map.to_pixel(pose.pos),
        3,
        palette::UAV
    ));
}

#[test]
fn a_ray_that_sees_the_target_is_green() {
    // Put the UAV 6 m from the target, looking at it, with nothing in between.
    let mut e = env(ScenarioKind::A, 5);
    let target = Vec2::new(0.0, 0.0);
    let start = reppo_sim::Pose {
        pos: Vec2::new(-6.0, 0.0),
        heading: 0.0,
        speed: 0.0,
    };
    e.set_state(start, target);
    let scene = SceneDesc::of(&e);
    let mid = scene.sensor.rays / 2;
    assert_eq!(e.hits()[mid].kind, HitKind::Target);
    let view = SceneView::at_start(&scene, e.hits().to_vec(), "");
    let (buf, map) = render_scene_rgb_mapped(&scene, &view).unwrap();
    let p = Vec2::new(-6.0 + 0.6 * e.hits()[mid].distance, 0.0);
    assert!(near(
        &buf,
        view.width,
        view.height,
        map.to_pixel(p),
        1,
        palette::RAY_TARGET
    ));
}

#[test]
fn titles_render_text() {
    let e = env(ScenarioKind::A, 1);
    let scene = SceneDesc::of(&e);
    let blank = render_scene_rgb(&scene, &SceneView::new("")).unwrap();
    let (buf, map) = render_scene_rgb_mapped(&scene, &SceneView::new("Scenario A")).unwrap();
    assert_ne!(blank, buf);
    // The title strip above the map holds dark (text) pixels.
    let w = 800usize;
    let dark = buf[..map.top_left.1 as usize * w * 3]
        .chunks(3)
        .filter(|p| p[0] < 100 && p[1] < 100)
        .count();
    assert!(dark > 50, "only {dark} dark pixels in the title strip");
}

#[test]
fn episode_frames_and_figure_have_panel_sizes() {
    let dir = tempfile::tempdir().unwrap();
    let a = trace(ScenarioKind::B, 4);
    let b = trace(ScenarioKind::City, 9);
    let one = dir.path().join("frames.png");
    render_episode_frames(&a, DEFAULT_FRAMES, &one).unwrap();
    assert_eq!(png_size(&one), (4 * 440, 36 + 470));
    let two = dir.path().join("figure.png");
    render_episodes_figure(&[a, b], 3, &two).unwrap();
    assert_eq!(png_size(&two), (3 * 440, 2 * (36 + 470)));
}

#[test]
fn frame_times_are_even_and_span_the_episode() {
    assert_eq!(frame_times(300, 4), vec![0, 100, 200, 300]);
    assert_eq!(frame_times(10, 3), vec![0, 5, 10]);
    assert_eq!(frame_times(2, 5), vec![0, 1, 2]);
    assert_eq!(frame_times(7, 1), vec![7]);
    assert!(frame_times(7, 0).is_empty());
}

/// Number of image descriptors in a GIF, walking its block structure.
fn gif_frames(b: &[u8]) -> usize {
    let skip_sub_blocks = |mut i: usize| {
        while b[i] != 0 {
            i += b[i] as usize + 1;
        }
        i + 1
    };
    let packed = b[10];
    let mut i = 13
        + if packed & 0x80 != 0 {
            3 << ((packed & 7) + 1)
        } else {
            0
        };
    let mut frames = 0;
    loop {
        match b[i] {
            0x21 => i = skip_sub_blocks(i + 2),
            0x2C => {
                frames += 1;
                let p = b[i + 9];
                i += 10 + if p & 0x80 != 0 { 3 << ((p & 7) + 1) } else { 0 };
                i = skip_sub_blocks(i + 1); // LZW minimum code size, then data
            }
            0x3B => return frames,
            other => panic!("bad GIF block 0x{other:02x} at {i}"),
        }
    }
}

#[test]
fn gif_is_animated_and_subsampled() {
    let dir = tempfile::tempdir().unwrap();
    let t = trace(ScenarioKind::A, 2);
    assert!(t.steps.len() >= 3, "episode too short: {}", t.steps.len());
    let out = dir.path().join("episode.gif");
    render_episode_gif(&t, &out, 120, 6).unwrap();
    let b = std::fs::read(&out).unwrap();
    assert_eq!(&b[..6], b"GIF89a");
    let n = gif_frames(&b);
    assert_eq!(n, frame_times(t.steps.len() as u32, 6).len());
    assert!(n > 1);
}

#[test]
fn curves_with_std_bands_render() {
    let dir = tempfile::tempdir().unwrap();
    let x: Vec<f64> = (0..50).map(|i| i as f64 * 20_000.0).collect();
    let ret = |k: f64| Series {
        label: format!("seed mean {k}"),
        x: x.clone(),
        mean: x.iter().map(|v| k * (1.0 - (-v / 3e5).exp())).collect(),
        std: Some(x.iter().map(|v| 0.1 + 0.1 * (v / 1e6)).collect()),
        band: None,
    };
    let panels = vec![
        CurvePanel {
            title: "Return".into(),
            x_label: "steps".into(),
            y_label: "return".into(),
            series: vec![ret(1.0), ret(0.6)],
        },
        CurvePanel {
            title: "Episode length".into(),
            x_label: "steps".into(),
            y_label: "steps".into(),
            series: vec![Series {
                label: "RE-PPO".into(),
                x: x.clone(),
                mean: smooth(&x.iter().map(|v| 1000.0 - v / 2e3).collect::<Vec<_>>(), 5),
                std: None,
                band: None,
            }],
        },
    ];
    let out = dir.path().join("curves.png");
    plot_curves(&panels, &out).unwrap();
    assert_eq!(png_size(&out), (2 * 640, 460));
    // Mismatched lengths are refused.
    let mut bad = panels.clone();
    bad[0].series[0].mean.pop();
    assert!(matches!(plot_curves(&bad, &out), Err(VizError::Invalid(_))));
}

#[test]
fn smooth_is_a_trailing_moving_average() {
    assert_eq!(
        smooth(&[1.0, 2.0, 3.0, 4.0, 5.0], 3),
        vec![1.0, 1.5, 2.0, 3.0, 4.0]
    );
    assert_eq!(smooth(&[1.0, 5.0], 1), vec![1.0, 5.0]);
    assert_eq!(smooth(&[1.0, 5.0], 0), vec![1.0, 5.0]);
    assert_eq!(smooth(&[2.0, f64::NAN, 4.0], 2), vec![2.0, 2.0, 4.0]);
    assert!(smooth(&[], 4).is_empty());
}

#[test]
fn errors_name_the_output_path() {
    let e = env(ScenarioKind::A, 1);
    let scene = SceneDesc::of(&e);
    let out = std::env::temp_dir()
        .join("reppo-viz-no-such-dir-8c1f")
        .join("x.png");
    let err = render_scene(&scene, &SceneView::new("t"), &out).unwrap_err();
    assert!(
        matches!(err, VizError::Io { ref path, .. } if path == &out),
        "{err:?}"
    );
    assert!(
        err.to_string().contains("reppo-viz-no-such-dir-8c1f"),
        "{err}"
    );
    let err = render_scene(&scene, &SceneView::new("t"), Path::new("picture.jpeg")).unwrap_err();
    assert!(matches!(err, VizError::Invalid(_)), "{err:?}");
    assert!(matches!(
        render_scene_rgb(&scene, &SceneView::new("t").with_size(0, 10)),
        Err(VizError::Invalid(_))
    ));
}

/// The inlined data block of a viewer page, parsed back.
fn viewer_data(html: &str) -> serde_json::Value {
    let start = html.find("application/json\">").unwrap() + "application/json\">".len();
    let end = start + html[start..].find("</script>").unwrap();
    serde_json::from_str(&html[start..end]).unwrap()
}

#[test]
fn viewer_inlines_every_step_of_every_episode() {
    let traces = vec![trace(ScenarioKind::A, 3), trace(ScenarioKind::City, 4)];
    let html = viewer_html(&traces).unwrap();
    assert!(
        !html.contains("/*REPPO_DATA*/"),
        "placeholder left in the page"
    );
    assert!(
        !html.contains("http://") && !html.contains("https://"),
        "the page must not fetch anything"
    );
    let data = viewer_data(&html);
    let eps = data["episodes"].as_array().unwrap();
    assert_eq!(eps.len(), 2);
    for (e, t) in eps.iter().zip(&traces) {
        assert_eq!(e["steps"].as_array().unwrap().len(), t.steps.len());
        let last = t.steps.last().unwrap();
        let x = e["steps"][t.steps.len() - 1]["pose"]["pos"]["x"]
            .as_f64()
            .unwrap();
        assert_eq!(x as f32, last.pose.pos.x);
        assert_eq!(
            e["scene"]["obstacles"].as_array().unwrap().len(),
            t.scene.obstacles.len()
        );
    }
}

#[test]
fn viewer_policy_name_with_script_end_tag_stays_inside_the_data_block() {
    let mut t = trace(ScenarioKind::A, 5);
    t.policy = "</script><script>alert(1)</script>".into();
    let html = viewer_html(&[t]).unwrap();
    let data = viewer_data(&html);
    assert_eq!(
        data["episodes"][0]["policy"],
        "</script><script>alert(1)</script>"
    );
}

#[test]
fn viewer_refuses_no_episodes() {
    assert!(matches!(viewer_html(&[]), Err(VizError::Invalid(_))));
}

#[test]
fn viewer_keeps_seeds_above_2_pow_53_exact() {
    // 2^64 - 59: as a JavaScript number it would read 18446744073709552000.
    let t = trace(ScenarioKind::B, 18_446_744_073_709_551_557);
    let html = viewer_html(&[t]).unwrap();
    let data = viewer_data(&html);
    assert_eq!(data["episodes"][0]["episode_seed"], "18446744073709551557");
    assert!(html.contains("\"episode_seed\":\"18446744073709551557\""));
    // The page shows the string as it is (no Number() or arithmetic on the seed).
    assert!(html.contains("episode seed ${e.episode_seed}"));
    assert!(html.contains("seed ${e.episode_seed},"));
    assert!(!html.contains("Number(e.episode_seed)"));
}
