//! Scanline coverage (seed section 2.1): a triangle in fixed point with
//! [`SUBPIXEL_BITS`] fractional bits, and for each scanline the exact span
//! of pixels whose centres it covers under the top-left fill rule.
//!
//! A pixel centre on an edge belongs to the triangle only when the edge is a
//! top edge (horizontal, the triangle below it) or a left edge, so triangles
//! that share an edge cover each pixel along it exactly once. Spans come
//! from the three edge functions by exact integer arithmetic: one division
//! per edge for a run of rows, then each row's bounds by carrying quotient
//! and remainder (edge walking without accumulated error).

/// Fractional bits of vertex positions (1/256 pixel).
pub(crate) const SUBPIXEL_BITS: u32 = 8;
const ONE: i64 = 1 << SUBPIXEL_BITS;
const HALF: i64 = ONE / 2;

/// Largest pixel coordinate magnitude accepted (the clipper's guard band
/// keeps vertices inside it); products of coordinates stay below 2^62.
pub(crate) const MAX_COORD: f64 = (1u64 << 21) as f64;

/// One edge: E(p) = a px + b py + c >= threshold inside, with p in subpixels.
#[derive(Clone, Copy, Debug)]
struct Edge {
    a: i64,
    b: i64,
    c: i64,
    /// 0 for top and left edges (ties included), 1 otherwise.
    threshold: i64,
}

/// A triangle ready for scan conversion.
#[derive(Clone, Copy, Debug)]
pub(crate) struct ScanTriangle {
    edges: [Edge; 3],
    /// Pixel rows and columns that can be covered (inclusive).
    pub rows: (i64, i64),
    /// Pixel columns that can be covered (inclusive).
    pub cols: (i64, i64),
    /// Whether the triangle winds counter-clockwise on screen (front-facing).
    pub front: bool,
}

fn fixed(v: f64) -> i64 {
    (v.clamp(-MAX_COORD, MAX_COORD) * ONE as f64).round() as i64
}

/// floor(n / d) for d > 0.
fn floor_div(n: i64, d: i64) -> i64 {
    n.div_euclid(d)
}

/// ceil(n / d) for d > 0.
fn ceil_div(n: i64, d: i64) -> i64 {
    -(-n).div_euclid(d)
}

/// floor(n / d) for n = n0 + t step, d > 0, at t = 0, 1, 2, ...: exact,
/// by carrying the quotient and remainder from row to row, so a triangle's
/// rows cost one division per edge instead of one per row.
#[derive(Clone, Copy, Debug)]
struct FloorWalk {
    q: i64,
    r: i64,
    dq: i64,
    dr: i64,
    d: i64,
}

impl FloorWalk {
    fn new(n0: i64, step: i64, d: i64) -> Self {
        FloorWalk {
            q: n0.div_euclid(d),
            r: n0.rem_euclid(d),
            dq: step.div_euclid(d),
            dr: step.rem_euclid(d),
            d,
        }
    }

    fn advance(&mut self) {
        self.q += self.dq;
        self.r += self.dr;
        if self.r >= self.d {
            self.r -= self.d;
            self.q += 1;
        }
    }
}

/// How one edge bounds a row's span.
#[derive(Clone, Copy, Debug)]
enum EdgeWalk {
    /// The first covered column is -q.
    First(FloorWalk),
    /// The last covered column is q.
    Last(FloorWalk),
    /// A horizontal edge: rows where m < 0 are outside; m grows by `step`.
    Flat { m: i64, step: i64 },
}

/// The spans of consecutive rows of a triangle: (row, first, last), empty
/// when first > last. From [`ScanTriangle::spans`].
#[derive(Clone, Debug)]
pub(crate) struct Spans {
    row: i64,
    last_row: i64,
    cols: (i64, i64),
    edges: [EdgeWalk; 3],
}

impl Iterator for Spans {
    type Item = (i64, i64, i64);

    #[inline]
    fn next(&mut self) -> Option<Self::Item> {
        if self.row > self.last_row {
            return None;
        }
        let (mut lo, mut hi) = self.cols;
        for e in &mut self.edges {
            match e {
                EdgeWalk::First(w) => {
                    lo = lo.max(-w.q);
                    w.advance();
                }
                EdgeWalk::Last(w) => {
                    hi = hi.min(w.q);
                    w.advance();
                }
                EdgeWalk::Flat { m, step } => {
                    if *m < 0 {
                        (lo, hi) = (1, 0);
                    }
                    *m += *step;
                }
            }
        }
        let j = self.row;
        self.row += 1;
        Some((j, lo, hi))
    }
}

impl ScanTriangle {
    /// Sets up the triangle with vertices at continuous pixel coordinates
    /// (x right, y down); `None` when it has no area in fixed point.
    #[must_use]
    pub(crate) fn new(p: [(f64, f64); 3]) -> Option<Self> {
        let mut x = p.map(|(x, _)| fixed(x));
        let mut y = p.map(|(_, y)| fixed(y));
        let area = (x[1] - x[0]) * (y[2] - y[0]) - (x[2] - x[0]) * (y[1] - y[0]);
        if area == 0 {
            return None;
        }
        // With y down, counter-clockwise on screen has negative area; make
        // every triangle positive so that inside is E >= 0 for all edges.
        let front = area < 0;
        if front {
            x.swap(1, 2);
            y.swap(1, 2);
        }
        let edge = |i: usize, j: usize| {
            let (dx, dy) = (x[j] - x[i], y[j] - y[i]);
            let top_left = dy < 0 || (dy == 0 && dx > 0);
            // E(p) = dx (py - yi) - dy (px - xi)
            Edge {
                a: -dy,
                b: dx,
                c: dy * x[i] - dx * y[i],
                threshold: if top_left { 0 } else { 1 },
            }
        };
        let (xmin, xmax) = (*x.iter().min()?, *x.iter().max()?);
        let (ymin, ymax) = (*y.iter().min()?, *y.iter().max()?);
        Some(ScanTriangle {
            edges: [edge(0, 1), edge(1, 2), edge(2, 0)],
            // Pixel j's centre is at j * ONE + HALF.
            rows: (ceil_div(ymin - HALF, ONE), floor_div(ymax - HALF, ONE)),
            cols: (ceil_div(xmin - HALF, ONE), floor_div(xmax - HALF, ONE)),
            front,
        })
    }

    /// The covered pixels of row `j` as an inclusive range [first, last]
    /// (empty when first > last).
    #[must_use]
    pub(crate) fn span(&self, j: i64) -> (i64, i64) {
        self.spans(j, j).next().map_or((1, 0), |(_, a, b)| (a, b))
    }

    /// The spans of rows `first..=last`, as [`ScanTriangle::span`] gives
    /// them, walked edge by edge without a division per row.
    #[must_use]
    pub(crate) fn spans(&self, first: i64, last: i64) -> Spans {
        let py = first * ONE + HALF;
        let edges = self.edges.map(|e| {
            // E(x) = a (x ONE + HALF) + b py + c = (a ONE) x + k >= threshold,
            // so with m = k - threshold: x >= ceil(-m / slope) = -floor(m /
            // slope) for slope > 0, and x <= floor(m / -slope) for slope < 0.
            // m grows by b ONE a row.
            let m = e.a * HALF + e.b * py + e.c - e.threshold;
            let (slope, step) = (e.a * ONE, e.b * ONE);
            match slope.signum() {
                1 => EdgeWalk::First(FloorWalk::new(m, step, slope)),
                -1 => EdgeWalk::Last(FloorWalk::new(m, step, -slope)),
                _ => EdgeWalk::Flat { m, step },
            }
        });
        Spans {
            row: first,
            last_row: last,
            cols: self.cols,
            edges,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn covered(t: &ScanTriangle, w: i64, h: i64) -> Vec<(i64, i64)> {
        let mut out = Vec::new();
        let rows = (t.rows.0.max(0), t.rows.1.min(h - 1));
        for (j, a, b) in t.spans(rows.0, rows.1) {
            assert_eq!(t.span(j), (a, b), "row {j} walked and alone");
            for i in a.max(0)..=b.min(w - 1) {
                out.push((i, j));
            }
        }
        out
    }

    /// The reference: test every pixel centre against the edge functions.
    fn brute(p: [(f64, f64); 3], w: i64, h: i64) -> Vec<(i64, i64)> {
        let t = ScanTriangle::new(p).unwrap();
        let mut out = Vec::new();
        for j in 0..h {
            for i in 0..w {
                let (px, py) = (i * ONE + HALF, j * ONE + HALF);
                if t.edges
                    .iter()
                    .all(|e| e.a * px + e.b * py + e.c >= e.threshold)
                {
                    out.push((i, j));
                }
            }
        }
        out
    }

    /// Uniform numbers in [0, 1) from a xorshift generator.
    fn uniform(seed: u64) -> impl FnMut() -> f64 {
        let mut s = seed;
        move || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    #[test]
    fn spans_equal_per_pixel_edge_tests() {
        let mut u = uniform(12345);
        let mut r = || u() * 40.0 - 4.0;
        for _ in 0..300 {
            let p = [(r(), r()), (r(), r()), (r(), r())];
            if let Some(t) = ScanTriangle::new(p) {
                assert_eq!(covered(&t, 32, 32), brute(p, 32, 32), "{p:?}");
            }
        }
    }

    #[test]
    fn walked_spans_equal_exact_division_on_large_triangles() {
        // Long edges at the guard band's size: quotients and remainders
        // carried over thousands of rows, against the division per row.
        let mut u = uniform(99);
        let mut r = || (u() * 2.0 - 1.0) * MAX_COORD;
        for _ in 0..50 {
            let p = [(r(), r()), (r(), r()), (r(), r())];
            let Some(t) = ScanTriangle::new(p) else {
                continue;
            };
            let first = t.rows.0.max(-3000);
            for (j, a, b) in t.spans(first, first + 4000) {
                let py = j * ONE + HALF;
                let (mut lo, mut hi) = t.cols;
                for e in &t.edges {
                    let k = e.a * HALF + e.b * py + e.c;
                    let slope = e.a * ONE;
                    if slope > 0 {
                        lo = lo.max(ceil_div(e.threshold - k, slope));
                    } else if slope < 0 {
                        hi = hi.min(floor_div(k - e.threshold, -slope));
                    } else if k < e.threshold {
                        (lo, hi) = (1, 0);
                    }
                }
                assert_eq!((a, b), (lo, hi), "row {j} of {p:?}");
            }
        }
    }

    #[test]
    fn fan_around_a_shared_vertex_covers_each_pixel_exactly_once() {
        // piglit-style: triangles around a shared centre, on and off pixel
        // centres, in both windings; every pixel inside the polygon once.
        for (cx, cy) in [(16.0, 16.0), (16.5, 16.5), (16.25, 15.75)] {
            for reverse in [false, true] {
                let n = 11;
                let mut count = vec![0u32; 32 * 32];
                for k in 0..n {
                    let ang = |k: usize| k as f64 / n as f64 * std::f64::consts::TAU;
                    let a = (cx + 12.0 * ang(k).cos(), cy + 12.0 * ang(k).sin());
                    let b = (cx + 12.0 * ang(k + 1).cos(), cy + 12.0 * ang(k + 1).sin());
                    let tri = if reverse {
                        [(cx, cy), b, a]
                    } else {
                        [(cx, cy), a, b]
                    };
                    let t = ScanTriangle::new(tri).unwrap();
                    for (i, j) in covered(&t, 32, 32) {
                        count[(j * 32 + i) as usize] += 1;
                    }
                }
                assert!(count.iter().all(|&c| c <= 1), "a pixel drawn twice");
                // Pixels well inside the polygon are all drawn.
                for j in 0..32 {
                    for i in 0..32 {
                        let d =
                            ((i as f64 + 0.5 - cx).powi(2) + (j as f64 + 0.5 - cy).powi(2)).sqrt();
                        if d < 11.0 {
                            assert_eq!(count[(j * 32 + i) as usize], 1, "pixel ({i}, {j}) missed");
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn top_left_rule_on_a_split_square() {
        // A 4 x 4 square on pixel boundaries split along its diagonal, whose
        // pixel centres fall exactly on the diagonal: 16 pixels, each once.
        let (a, b, c, d) = ((0.5, 0.5), (4.5, 0.5), (4.5, 4.5), (0.5, 4.5));
        let t1 = ScanTriangle::new([a, b, c]).unwrap();
        let t2 = ScanTriangle::new([a, c, d]).unwrap();
        let mut all = covered(&t1, 8, 8);
        all.extend(covered(&t2, 8, 8));
        all.sort();
        let before = all.len();
        all.dedup();
        assert_eq!(before, all.len());
        // Centres at 0.5..4.5: the top and left edges are included, bottom and right not.
        assert_eq!(all.len(), 16);
        assert!(all.contains(&(0, 0)) && !all.contains(&(4, 0)) && !all.contains(&(0, 4)));
    }

    #[test]
    fn degenerate_and_orientation() {
        assert!(ScanTriangle::new([(0.0, 0.0), (1.0, 1.0), (2.0, 2.0)]).is_none());
        // Counter-clockwise on screen (y down): (0,0) -> (0,10) -> (10,0).
        assert!(
            ScanTriangle::new([(0.0, 0.0), (0.0, 10.0), (10.0, 0.0)])
                .unwrap()
                .front
        );
        assert!(
            !ScanTriangle::new([(0.0, 0.0), (10.0, 0.0), (0.0, 10.0)])
                .unwrap()
                .front
        );
    }
}
