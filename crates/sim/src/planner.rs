//! Shortest collision-free paths of the UAV's disc: the length `L*` that SPL divides by,
//! and the route the map-knowing oracle flies.
//!
//! The UAV is a disc of radius `r`, so its centre must stay out of every obstacle grown
//! by `r` (a circle of radius `R + r`, or a box with rounded corners: the convex hull of
//! four circles of radius `r` at its corners) and inside the arena shrunk by `r`. In such
//! a world a shortest path is made of straight segments tangent to those circles and arcs
//! along them (the tangent visibility graph; no path bends at the arena's walls, whose
//! free side is convex). The planner builds that graph exactly (every bitangent of every
//! pair of circles, every tangent from the start, and every straight approach to the
//! arrival disc), keeps the pieces that stay in free space, and runs Dijkstra. The
//! arrival rule is the world's: the episode succeeds when the UAV's centre comes within
//! `uav.radius + target.radius + reward.d_min` of the target's centre, so the goal is that
//! disc. Everything is computed in `f64`; a piece counts as free when it keeps at least
//! `r - 1e-6` m from every obstacle (the tolerance of touching tangents).
//!
//! Cost: a layout of `k` circles gives `O(k^2)` candidate segments. In the City only the
//! obstacles that can matter are used: those within the ellipse of points `p` with
//! `|p - start| + |p - goal| <= L`, where `L` is doubled until the path found is no longer
//! than `L` (then no shorter path can leave the ellipse), while every segment is still
//! checked against every obstacle nearby.

use crate::geometry::{Shape, Vec2};
use crate::layout::Layout;
use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// Distance tolerance for "touching is free", metres.
const EPS: f64 = 1e-6;

/// A shortest path found by [`shortest_path`].
#[derive(Clone, Debug, PartialEq)]
pub struct PlannedPath {
    /// Its length, metres: from the start to the first point of the arrival disc.
    pub length: f64,
    /// The path as a polyline from the start to its end on the arrival disc; arcs are
    /// replaced by chords of at most [`MAX_ARC_STEP`] radians that cut at most
    /// [`MAX_CHORD_SAG`] into the arc.
    pub waypoints: Vec<Vec2>,
}

/// Largest angle an arc of the path is split into in [`PlannedPath::waypoints`].
pub const MAX_ARC_STEP: f64 = std::f64::consts::PI / 8.0;

/// Largest distance a chord of [`PlannedPath::waypoints`] cuts into its arc, metres.
pub const MAX_CHORD_SAG: f64 = 0.005;

#[derive(Clone, Copy, Debug, PartialEq)]
struct P {
    x: f64,
    y: f64,
}

impl P {
    fn new(x: f64, y: f64) -> Self {
        Self { x, y }
    }
    fn of(v: Vec2) -> Self {
        Self::new(v.x as f64, v.y as f64)
    }
    fn v(self) -> Vec2 {
        Vec2::new(self.x as f32, self.y as f32)
    }
    fn sub(self, o: P) -> P {
        P::new(self.x - o.x, self.y - o.y)
    }
    fn add(self, o: P) -> P {
        P::new(self.x + o.x, self.y + o.y)
    }
    fn scale(self, s: f64) -> P {
        P::new(self.x * s, self.y * s)
    }
    fn dot(self, o: P) -> f64 {
        self.x * o.x + self.y * o.y
    }
    fn len(self) -> f64 {
        self.dot(self).sqrt()
    }
    fn angle(self) -> f64 {
        self.y.atan2(self.x)
    }
    fn unit(a: f64) -> P {
        P::new(a.cos(), a.sin())
    }
}

/// An obstacle in `f64`: a box in its own frame or a circle.
#[derive(Clone, Copy, Debug)]
enum Obs {
    Box {
        c: P,
        hx: f64,
        hy: f64,
        cos: f64,
        sin: f64,
    },
    Circle {
        c: P,
        r: f64,
    },
}

impl Obs {
    fn of(s: &Shape) -> Self {
        match *s {
            Shape::Box { center, half, yaw } => Obs::Box {
                c: P::of(center),
                hx: half.x as f64,
                hy: half.y as f64,
                cos: (yaw as f64).cos(),
                sin: (yaw as f64).sin(),
            },
            Shape::Circle { center, radius } => Obs::Circle {
                c: P::of(center),
                r: radius as f64,
            },
            // A segment is a box of zero height: its grown form is a capsule.
            Shape::Segment { a, b } => {
                let (a, b) = (P::of(a), P::of(b));
                let d = b.sub(a);
                let len = d.len();
                let (cos, sin) = if len > 0.0 {
                    (d.x / len, d.y / len)
                } else {
                    (1.0, 0.0)
                };
                Obs::Box {
                    c: a.add(b).scale(0.5),
                    hx: 0.5 * len,
                    hy: 0.0,
                    cos,
                    sin,
                }
            }
        }
    }

    /// To the box's frame.
    fn local(&self, p: P) -> P {
        match *self {
            Obs::Box { c, cos, sin, .. } => {
                let d = p.sub(c);
                P::new(cos * d.x + sin * d.y, -sin * d.x + cos * d.y)
            }
            Obs::Circle { c, .. } => p.sub(c),
        }
    }

    /// Distance from `p` to the obstacle (0 inside).
    fn dist_point(&self, p: P) -> f64 {
        match *self {
            Obs::Box { hx, hy, .. } => {
                let q = self.local(p);
                let dx = (q.x.abs() - hx).max(0.0);
                let dy = (q.y.abs() - hy).max(0.0);
                (dx * dx + dy * dy).sqrt()
            }
            Obs::Circle { c, r } => (p.sub(c).len() - r).max(0.0),
        }
    }

    /// Distance from the segment `a`-`b` to the obstacle (0 if they meet).
    fn dist_segment(&self, a: P, b: P) -> f64 {
        match *self {
            Obs::Circle { c, r } => (seg_point_dist(a, b, c) - r).max(0.0),
            Obs::Box { hx, hy, .. } => {
                let (la, lb) = (self.local(a), self.local(b));
                if seg_hits_box(la, lb, hx, hy) {
                    return 0.0;
                }
                let corners = [
                    P::new(hx, hy),
                    P::new(-hx, hy),
                    P::new(-hx, -hy),
                    P::new(hx, -hy),
                ];
                let to_corners = corners
                    .iter()
                    .map(|&k| seg_point_dist(la, lb, k))
                    .fold(f64::INFINITY, f64::min);
                self.dist_point(a).min(self.dist_point(b)).min(to_corners)
            }
        }
    }

    /// The circles whose convex hull is this obstacle grown by `r`.
    fn circles(&self, r: f64) -> Vec<(P, f64)> {
        match *self {
            Obs::Circle { c, r: rr } => vec![(c, rr + r)],
            Obs::Box {
                c,
                hx,
                hy,
                cos,
                sin,
            } => [(hx, hy), (-hx, hy), (-hx, -hy), (hx, -hy)][..if hy == 0.0 { 2 } else { 4 }]
                .iter()
                .map(|&(x, y)| (c.add(P::new(cos * x - sin * y, sin * x + cos * y)), r))
                .collect(),
        }
    }

    fn center(&self) -> P {
        match *self {
            Obs::Box { c, .. } | Obs::Circle { c, .. } => c,
        }
    }

    fn bound(&self) -> f64 {
        match *self {
            Obs::Box { hx, hy, .. } => (hx * hx + hy * hy).sqrt(),
            Obs::Circle { r, .. } => r,
        }
    }
}

/// Distance from point `p` to the segment `a`-`b`.
fn seg_point_dist(a: P, b: P, p: P) -> f64 {
    let ab = b.sub(a);
    let l2 = ab.dot(ab);
    let t = if l2 > 0.0 {
        (p.sub(a).dot(ab) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    a.add(ab.scale(t)).sub(p).len()
}

/// Whether the segment `a`-`b` meets the box `[-hx, hx] x [-hy, hy]` (slab test).
fn seg_hits_box(a: P, b: P, hx: f64, hy: f64) -> bool {
    let d = b.sub(a);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (o, dd, h) in [(a.x, d.x, hx), (a.y, d.y, hy)] {
        if dd.abs() < 1e-15 {
            if o.abs() > h {
                return false;
            }
        } else {
            let (mut ta, mut tb) = ((-h - o) / dd, (h - o) / dd);
            if ta > tb {
                std::mem::swap(&mut ta, &mut tb);
            }
            t0 = t0.max(ta);
            t1 = t1.min(tb);
            if t0 > t1 {
                return false;
            }
        }
    }
    true
}

/// The free space of one query: obstacles, the disc's radius and the arena's half side.
struct Free<'a> {
    obs: &'a [Obs],
    r: f64,
    half: f64,
}

impl Free<'_> {
    fn point(&self, p: P) -> bool {
        let lim = self.half - self.r + EPS;
        p.x.abs() <= lim
            && p.y.abs() <= lim
            && self.obs.iter().all(|o| o.dist_point(p) >= self.r - EPS)
    }
    fn segment(&self, a: P, b: P) -> bool {
        // Both ends inside the (convex) shrunk arena keep the whole segment inside.
        let lim = self.half - self.r + EPS;
        let inside = |p: P| p.x.abs() <= lim && p.y.abs() <= lim;
        if !inside(a) || !inside(b) {
            return false;
        }
        let (mid, half_len) = (a.add(b).scale(0.5), b.sub(a).len() * 0.5);
        self.obs.iter().all(|o| {
            // Cheap rejection by bounding circles, then the exact distance.
            o.center().sub(mid).len() > o.bound() + half_len + self.r
                || o.dist_segment(a, b) >= self.r - EPS
        })
    }
    fn arc(&self, c: P, rad: f64, a0: f64, a1: f64) -> bool {
        let steps = ((a1 - a0).abs() / 0.05).ceil().max(1.0) as usize;
        (1..steps).all(|i| {
            let a = a0 + (a1 - a0) * i as f64 / steps as f64;
            self.point(c.add(P::unit(a).scale(rad)))
        })
    }
}

/// A graph node: a point, on a circle at `angle` (the start: angle 0, on none).
#[derive(Clone, Copy, Debug)]
struct Node {
    p: P,
    angle: f64,
}

#[derive(Clone, Copy, Debug)]
enum Edge {
    Segment,
    Arc { circle: usize, from: f64, to: f64 },
    Goal,
}

#[derive(Clone, Copy, PartialEq)]
struct Item(f64, usize);
impl Eq for Item {}
impl PartialOrd for Item {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Item {
    fn cmp(&self, o: &Self) -> Ordering {
        o.0.total_cmp(&self.0).then(o.1.cmp(&self.1))
    }
}

/// Tangent points of the outer and inner bitangents of two circles.
fn bitangents(c1: P, r1: f64, c2: P, r2: f64) -> Vec<(P, f64, P, f64)> {
    let d = c2.sub(c1);
    let dist = d.len();
    let th = d.angle();
    let mut out = Vec::new();
    if dist > (r1 - r2).abs() + 1e-12 {
        let a = ((r1 - r2) / dist).acos();
        for s in [1.0, -1.0] {
            let ang = th + s * a;
            out.push((
                c1.add(P::unit(ang).scale(r1)),
                ang,
                c2.add(P::unit(ang).scale(r2)),
                ang,
            ));
        }
    }
    if dist > r1 + r2 + 1e-12 {
        let a = ((r1 + r2) / dist).acos();
        for s in [1.0, -1.0] {
            let ang = th + s * a;
            let ang2 = ang + std::f64::consts::PI;
            out.push((
                c1.add(P::unit(ang).scale(r1)),
                ang,
                c2.add(P::unit(ang2).scale(r2)),
                ang2,
            ));
        }
    }
    out
}

/// The two tangent points from `p` to a circle (none if `p` is inside it).
fn point_tangents(p: P, c: P, r: f64) -> Vec<(P, f64)> {
    let d = p.sub(c);
    let dist = d.len();
    if dist <= r + 1e-12 {
        return Vec::new();
    }
    let a = (r / dist).acos();
    let th = d.angle();
    [th + a, th - a]
        .iter()
        .map(|&ang| (c.add(P::unit(ang).scale(r)), ang))
        .collect()
}

/// The shortest path of a disc of radius `radius` from `start` to the disc of radius
/// `goal_radius` around `goal`, among the obstacles of `layout` and inside its arena;
/// `None` when the goal cannot be reached. See the module docs.
pub fn shortest_path(
    layout: &Layout,
    start: Vec2,
    goal: Vec2,
    goal_radius: f32,
    radius: f32,
) -> Option<PlannedPath> {
    let obs: Vec<Obs> = layout.shapes.iter().map(Obs::of).collect();
    let (s, g) = (P::of(start), P::of(goal));
    let free = Free {
        obs: &obs,
        r: radius as f64,
        half: layout.half_size as f64,
    };
    if !free.point(s) {
        return None;
    }
    let direct = s.sub(g).len();
    let world = 4.0 * layout.half_size as f64;
    let mut bound = (1.5 * direct).max(direct + 10.0);
    loop {
        let everything = bound >= 2.0 * world;
        let relevant: Vec<usize> = (0..obs.len())
            .filter(|&i| {
                let o = &obs[i];
                let reach = o.bound() + free.r;
                everything
                    || o.center().sub(s).len() + o.center().sub(g).len() - 2.0 * reach <= bound
            })
            .collect();
        let found = plan(&free, &relevant, s, g, goal_radius as f64);
        match found {
            Some(p) if everything || p.length <= bound => return Some(p),
            Some(p) => bound = (2.0 * bound).max(p.length),
            None if everything => return None,
            None => bound *= 2.0,
        }
        bound = bound.min(2.0 * world);
    }
}

/// Dijkstra over the tangent graph of the circles of obstacles `relevant`: the graph
/// ([`Graph::build`]), the straight approaches to the arrival disc of radius `rho`
/// ([`goal_approaches`]), the search ([`search`]) and the path back ([`trace_back`]).
fn plan(free: &Free<'_>, relevant: &[usize], s: P, g: P, rho: f64) -> Option<PlannedPath> {
    let graph = Graph::build(free, relevant, s, g);
    let to_goal = goal_approaches(free, &graph.nodes, g, rho);
    let (dist, prev) = search(&graph.edges, &to_goal);
    let goal_id = graph.nodes.len();
    if !dist[goal_id].is_finite() {
        return None;
    }
    Some(PlannedPath {
        length: dist[goal_id],
        waypoints: trace_back(&graph, &to_goal, &prev, s),
    })
}

/// An edge of the graph: to the node it leads to, its length and its kind.
type Adjacent = (usize, f64, Edge);

/// The tangent visibility graph of one query. Node 0 is the start; the order in which
/// nodes and edges are added is the order the search breaks ties by.
struct Graph {
    /// The circles of the relevant obstacles grown by the disc's radius.
    circles: Vec<(P, f64)>,
    /// The start, then tangent points.
    nodes: Vec<Node>,
    /// Each node's edges, in the order they were added.
    edges: Vec<Vec<Adjacent>>,
    /// The nodes on each circle.
    on_circle: Vec<Vec<usize>>,
}

impl Graph {
    /// The graph of the circles of obstacles `relevant` between start `s` and goal `g`:
    /// tangents from the start, tangent points towards the goal, the free bitangents of
    /// every pair of circles, then the free arcs along each circle.
    fn build(free: &Free<'_>, relevant: &[usize], s: P, g: P) -> Graph {
        let r = free.r;
        let circles: Vec<(P, f64)> = relevant
            .iter()
            .flat_map(|&i| free.obs[i].circles(r))
            .collect();
        let mut graph = Graph {
            on_circle: vec![Vec::new(); circles.len()],
            circles,
            nodes: vec![Node { p: s, angle: 0.0 }],
            edges: vec![Vec::new()],
        };
        graph.add_start_tangents(free, s);
        graph.add_goal_tangents(free, g);
        graph.add_bitangents(free);
        graph.add_arcs(free);
        graph
    }

    /// A node at `p`, on circle `c` at angle `a`; returns its index.
    fn add_node(&mut self, p: P, c: usize, a: f64) -> usize {
        self.nodes.push(Node { p, angle: a });
        self.edges.push(Vec::new());
        self.on_circle[c].push(self.nodes.len() - 1);
        self.nodes.len() - 1
    }

    /// A straight edge of length `len` between nodes `a` and `b`, both ways.
    fn add_segment(&mut self, a: usize, b: usize, len: f64) {
        self.edges[a].push((b, len, Edge::Segment));
        self.edges[b].push((a, len, Edge::Segment));
    }

    /// Tangents from the start (node 0) to every circle, where free.
    fn add_start_tangents(&mut self, free: &Free<'_>, s: P) {
        for ci in 0..self.circles.len() {
            let (c, rad) = self.circles[ci];
            for (p, a) in point_tangents(s, c, rad) {
                if free.point(p) && free.segment(s, p) {
                    let k = self.add_node(p, ci, a);
                    self.add_segment(0, k, s.sub(p).len());
                }
            }
        }
    }

    /// Tangents towards the goal's centre: where a straight approach leaves a circle
    /// (nodes only; their approaches are [`goal_approaches`]).
    fn add_goal_tangents(&mut self, free: &Free<'_>, g: P) {
        for ci in 0..self.circles.len() {
            let (c, rad) = self.circles[ci];
            for (p, a) in point_tangents(g, c, rad) {
                if free.point(p) {
                    self.add_node(p, ci, a);
                }
            }
        }
    }

    /// Bitangents of every pair of circles, where free.
    fn add_bitangents(&mut self, free: &Free<'_>) {
        for i in 0..self.circles.len() {
            for j in i + 1..self.circles.len() {
                let ((c1, r1), (c2, r2)) = (self.circles[i], self.circles[j]);
                for (p1, a1, p2, a2) in bitangents(c1, r1, c2, r2) {
                    if free.point(p1) && free.point(p2) && free.segment(p1, p2) {
                        let k1 = self.add_node(p1, i, a1);
                        let k2 = self.add_node(p2, j, a2);
                        self.add_segment(k1, k2, p1.sub(p2).len());
                    }
                }
            }
        }
    }

    /// Arcs between angularly consecutive nodes of each circle, where free (nodes at one
    /// point, from different tangents, are joined by arcs of length 0).
    fn add_arcs(&mut self, free: &Free<'_>) {
        let tau = std::f64::consts::TAU;
        let Graph {
            circles,
            nodes,
            edges,
            on_circle,
        } = self;
        for (ci, ks) in on_circle.iter_mut().enumerate() {
            let (c, rad) = circles[ci];
            let ang = |k: usize| nodes[k].angle.rem_euclid(tau);
            ks.sort_by(|&a, &b| ang(a).total_cmp(&ang(b)));
            let m = ks.len();
            if m < 2 {
                continue;
            }
            for w in 0..m {
                let (a, b) = (ks[w], ks[(w + 1) % m]);
                let from = ang(a);
                let to = if w + 1 == m { ang(b) + tau } else { ang(b) };
                if w + 1 == m && m == 2 && to - from >= tau - 1e-12 {
                    continue; // two nodes at one point: the arc of length 0 is already there
                }
                let len = (to - from) * rad;
                if free.arc(c, rad, from, to) {
                    edges[a].push((
                        b,
                        len,
                        Edge::Arc {
                            circle: ci,
                            from,
                            to,
                        },
                    ));
                    edges[b].push((
                        a,
                        len,
                        Edge::Arc {
                            circle: ci,
                            from: to,
                            to: from,
                        },
                    ));
                }
            }
        }
    }
}

/// Straight approaches to the arrival disc (radius `rho` around `g`): from each node,
/// towards the goal's centre, until the disc's edge, where free; the length and the
/// point reached.
fn goal_approaches(free: &Free<'_>, nodes: &[Node], g: P, rho: f64) -> Vec<Option<(f64, P)>> {
    let goal_edge = |p: P| -> Option<(f64, P)> {
        let d = g.sub(p);
        let dist = d.len();
        if dist <= rho {
            return Some((0.0, p));
        }
        let end = p.add(d.scale((dist - rho) / dist));
        free.segment(p, end).then_some((dist - rho, end))
    };
    let mut to_goal: Vec<Option<(f64, P)>> = vec![None; nodes.len()];
    for (k, n) in nodes.iter().enumerate() {
        to_goal[k] = goal_edge(n.p);
    }
    to_goal
}

/// Dijkstra from node 0; the goal is a virtual node (index `edges.len()`) reached
/// through `to_goal`. Returns every node's distance and the edge it was reached by.
fn search(
    edges: &[Vec<Adjacent>],
    to_goal: &[Option<(f64, P)>],
) -> (Vec<f64>, Vec<Option<(usize, Edge)>>) {
    let n = edges.len();
    let goal_id = n;
    let mut dist = vec![f64::INFINITY; n + 1];
    let mut prev: Vec<Option<(usize, Edge)>> = vec![None; n + 1];
    let mut heap = BinaryHeap::new();
    dist[0] = 0.0;
    heap.push(Item(0.0, 0));
    while let Some(Item(d, u)) = heap.pop() {
        if d > dist[u] {
            continue;
        }
        if u == goal_id {
            break;
        }
        if let Some((len, _)) = to_goal[u] {
            let nd = d + len;
            if nd < dist[goal_id] {
                dist[goal_id] = nd;
                prev[goal_id] = Some((u, Edge::Goal));
                heap.push(Item(nd, goal_id));
            }
        }
        for &(v, len, e) in &edges[u] {
            let nd = d + len;
            if nd < dist[v] {
                dist[v] = nd;
                prev[v] = Some((u, e));
                heap.push(Item(nd, v));
            }
        }
    }
    (dist, prev)
}

/// The path from the start `s` to the goal the search reached, as waypoints: walked
/// back from the goal through `prev`, arcs split into chords (at most [`MAX_ARC_STEP`],
/// sagging at most [`MAX_CHORD_SAG`]), repeated points dropped.
fn trace_back(
    graph: &Graph,
    to_goal: &[Option<(f64, P)>],
    prev: &[Option<(usize, Edge)>],
    s: P,
) -> Vec<Vec2> {
    let goal_id = graph.nodes.len();
    let mut rev = Vec::new();
    let (last, _) = prev[goal_id].expect("reached");
    rev.push(to_goal[last].expect("an approach").1);
    let mut at = last;
    while let Some((u, e)) = prev[at] {
        rev.push(graph.nodes[at].p);
        if let Edge::Arc { circle, from, to } = e {
            let (c, rad) = graph.circles[circle];
            // `e` leads from `u` to `at`: walk back from `to` to `from`.
            let sag_step = 2.0 * (1.0 - MAX_CHORD_SAG / rad).clamp(-1.0, 1.0).acos();
            let step = MAX_ARC_STEP.min(sag_step.max(1e-3));
            let steps = ((to - from).abs() / step).ceil() as usize;
            for i in 1..steps {
                let a = to + (from - to) * i as f64 / steps as f64;
                rev.push(c.add(P::unit(a).scale(rad)));
            }
        }
        at = u;
    }
    rev.push(s);
    rev.reverse();
    rev.dedup_by(|a, b| a.sub(*b).len() < 1e-9);
    rev.into_iter().map(P::v).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{ScenarioKind, SimConfig};

    fn empty() -> Layout {
        let cfg = SimConfig::for_scenario(ScenarioKind::A);
        Layout::generate(&cfg, 0).unwrap()
    }

    fn with(shapes: Vec<Shape>) -> Layout {
        let mut l = empty();
        l.shapes = shapes;
        l
    }

    #[test]
    fn in_an_empty_arena_the_path_is_the_straight_line_to_the_arrival_disc() {
        let l = empty();
        let p = shortest_path(&l, Vec2::new(-10.0, -5.0), Vec2::new(8.0, 7.0), 0.9, 0.3).unwrap();
        let want = (18.0f64.powi(2) + 12.0f64.powi(2)).sqrt() - 0.9;
        assert!((p.length - want).abs() < 1e-6, "{} vs {want}", p.length);
        assert_eq!(p.waypoints.len(), 2);
    }

    #[test]
    fn around_one_round_pillar_the_path_is_two_tangents_and_an_arc() {
        // Start and goal 10 m either side of a pillar of radius 2 (grown to 2.3).
        let l = with(vec![Shape::Circle {
            center: Vec2::new(0.0, 0.0),
            radius: 2.0,
        }]);
        let (d, rr, rho) = (10.0f64, 2.3f64, 0.9f64);
        let p = shortest_path(
            &l,
            Vec2::new(-10.0, 0.0),
            Vec2::new(10.0, 0.0),
            rho as f32,
            0.3,
        )
        .unwrap();
        // To the goal's centre: two tangents of sqrt(d^2 - R^2) and the arc between the
        // tangent points, 2 (acos(R/d) ... ) -> arc angle pi - 2 acos(R / d).
        let tangent = (d * d - rr * rr).sqrt();
        let arc = rr * (std::f64::consts::PI - 2.0 * (rr / d).acos());
        // The last straight piece ends rho before the centre, along the tangent.
        let want = 2.0 * tangent + arc - rho;
        assert!((p.length - want).abs() < 1e-5, "{} vs {want}", p.length);
        // The path never enters the grown pillar.
        for w in p.waypoints.windows(2) {
            let (a, b) = (P::of(w[0]), P::of(w[1]));
            assert!(seg_point_dist(a, b, P::new(0.0, 0.0)) > rr - 0.1, "{w:?}");
        }
    }

    #[test]
    fn around_one_square_pillar_the_path_wraps_its_rounded_corners() {
        // A 4 x 4 box: the centre path passes its corners at 0.3 m; by symmetry the
        // shortest route goes around two corners: tangent to (-2, 2.3)'s circle ...
        let l = with(vec![Shape::Box {
            center: Vec2::new(0.0, 0.0),
            half: Vec2::new(2.0, 2.0),
            yaw: 0.0,
        }]);
        let p = shortest_path(&l, Vec2::new(-10.0, 0.0), Vec2::new(10.0, 0.0), 0.9, 0.3).unwrap();
        // Going over the top: from (-10, 0) tangent to the corner circle at (-2, 2),
        // along the top edge at y = 2.3 to (2, 2), then down to (10, 0).
        let c = P::new(-2.0, 2.0);
        let t = ((c.sub(P::new(-10.0, 0.0))).len().powi(2) - 0.09).sqrt();
        // The tangent line's angle; the arc from its tangent point to the top of the
        // corner circle turns by the same angle.
        let line =
            c.sub(P::new(-10.0, 0.0)).angle() + (0.3f64 / c.sub(P::new(-10.0, 0.0)).len()).asin();
        let arc = 0.3 * line;
        let want = 2.0 * (t + arc) + 4.0 - 0.9;
        assert!((p.length - want).abs() < 1e-4, "{} vs {want}", p.length);
    }

    #[test]
    fn a_walled_off_goal_is_unreachable() {
        // Four boxes seal a 4 m square around the goal.
        let wall = |x: f32, y: f32, hx: f32, hy: f32| Shape::Box {
            center: Vec2::new(x, y),
            half: Vec2::new(hx, hy),
            yaw: 0.0,
        };
        let l = with(vec![
            wall(0.0, 3.0, 3.5, 0.5),
            wall(0.0, -3.0, 3.5, 0.5),
            wall(3.0, 0.0, 0.5, 3.5),
            wall(-3.0, 0.0, 0.5, 3.5),
        ]);
        assert!(shortest_path(&l, Vec2::new(-12.0, 0.0), Vec2::new(0.0, 0.0), 0.9, 0.3).is_none());
        // A gap narrower than the UAV seals it too; a wider one lets it in.
        let l = with(vec![
            wall(0.0, 3.0, 3.5, 0.5),
            wall(0.0, -3.0, 3.5, 0.5),
            wall(3.0, 0.0, 0.5, 3.5),
            wall(-3.0, 1.8, 0.5, 1.5),
            wall(-3.0, -1.8, 0.5, 1.5),
        ]);
        // Gap between y = -0.3 and 0.3: 0.6 m, exactly the UAV's width: closed (touching).
        assert!(shortest_path(&l, Vec2::new(-12.0, 0.0), Vec2::new(0.0, 0.0), 0.9, 0.31).is_none());
        assert!(shortest_path(&l, Vec2::new(-12.0, 0.0), Vec2::new(0.0, 0.0), 0.9, 0.25).is_some());
    }
}
