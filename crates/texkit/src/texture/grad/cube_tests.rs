//! Cube-map adjoints against central differences of the direction and its
//! derivatives, the adjoint identity and partition of unity (the corner
//! rule included); `envmap/cube_grad_tests.rs` checks their taps against
//! the cube map's own lookups.

use super::cube::{cube_forward, cube_grad, CubeLookups};
use super::pyramid::{build, FloatLevel};
use super::tests::{dot64, levels_dot};
use super::*;
use crate::texture::MipFilter;

pub(crate) struct Lcg(pub(crate) u64);

impl Lcg {
    pub(crate) fn next(&mut self) -> f32 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 40) as f32) / (1u64 << 24) as f32
    }
}

/// Six n x n faces of `c` channels, each face's pyramid, stacked.
pub(crate) fn cube_levels(n: u32, c: usize, seed: u64) -> (Vec<Vec<f32>>, Vec<FloatLevel>) {
    let mut r = Lcg(seed);
    let faces: Vec<Vec<f32>> = (0..6)
        .map(|_| {
            (0..(n * n) as usize * c)
                .map(|_| 0.2 + 0.6 * r.next())
                .collect()
        })
        .collect();
    let pyramids: Vec<Vec<FloatLevel>> = faces
        .iter()
        .map(|f| build(f, n, n, c, MipFilter::Box, Wrap2::default()).unwrap())
        .collect();
    let stacked = (0..pyramids[0].len())
        .map(|k| FloatLevel {
            width: pyramids[0][k].width,
            height: 6 * pyramids[0][k].height,
            texels: pyramids
                .iter()
                .flat_map(|p| p[k].texels.iter().copied())
                .collect(),
        })
        .collect();
    (faces, stacked)
}

pub(crate) fn as_levels(s: &[FloatLevel], c: usize) -> Levels<'_> {
    Levels::cube(
        c,
        s.iter()
            .map(|l| Level {
                width: l.width,
                height: l.height,
                texels: &l.texels,
            })
            .collect(),
    )
    .unwrap()
}

/// Directions everywhere, many near edges and corners, with derivatives of
/// 0.3 to 4 texels of an `n` face.
pub(crate) fn lookups(count: usize, n: u32, seed: u64) -> (Vec<[f32; 3]>, Vec<[f32; 6]>, Vec<f32>) {
    let mut r = Lcg(seed);
    let (mut dir, mut da, mut bias) = (Vec::new(), Vec::new(), Vec::new());
    for k in 0..count {
        let mut d = [
            r.next() * 2.0 - 1.0,
            r.next() * 2.0 - 1.0,
            r.next() * 2.0 - 1.0,
        ];
        if k % 3 == 0 {
            // Near an edge or a corner: two (or three) axes almost equal.
            d[1] = d[0].abs().copysign(d[1]) * (1.0 + 0.01 * (r.next() - 0.5));
            if k % 6 == 0 {
                d[2] = d[0].abs().copysign(d[2]) * (1.0 + 0.01 * (r.next() - 0.5));
            }
        }
        dir.push(d);
        let s = (0.3 + 3.7 * r.next()) * 2.0 / n as f32;
        da.push(std::array::from_fn(|_| (r.next() - 0.5) * s));
        bias.push(r.next() * 2.0 - 0.5);
    }
    (dir, da, bias)
}

pub(crate) const FILTERS: [GradFilter; 4] = [
    GradFilter::Nearest,
    GradFilter::Bilinear,
    GradFilter::MipNearest,
    GradFilter::MipLinear,
];

#[test]
fn cube_gradients_match_central_differences_and_the_transpose() {
    let (n, c) = (8, 3);
    let (_, stacked) = cube_levels(n, c, 3);
    let levels = as_levels(&stacked, c);
    let (dir, da, bias) = lookups(150, n, 4);
    let mut r = Lcg(5);
    let dy: Vec<f32> = (0..dir.len() * c).map(|_| r.next() - 0.3).collect();
    for filter in FILTERS {
        let opts = GradOptions::new(filter);
        let lk = CubeLookups {
            dir: &dir,
            uv_da: Some(&da),
            bias: Some(&bias),
        };
        let g = cube_grad(&levels, &lk, &dy, &opts).unwrap();
        // The transpose and partition of unity (a corner's three texels
        // get a third each).
        let out = cube_forward(&levels, &lk, &opts).unwrap();
        let (lhs, rhs) = (dot64(&out, &dy), levels_dot(&g.levels, &stacked));
        assert!(
            (lhs - rhs).abs() < 1e-4 * lhs.abs().max(1.0),
            "{filter}: {lhs} vs {rhs}"
        );
        let total: f64 = g.levels.iter().flatten().map(|&v| f64::from(v)).sum();
        let want: f64 = dy.iter().map(|&v| f64::from(v)).sum();
        assert!(
            (total - want).abs() < 1e-3,
            "{filter}: texel gradients sum to {total}, dy to {want}"
        );
        if filter == GradFilter::Nearest {
            assert!(g.dir.is_none());
            continue;
        }
        // Central differences, one lookup at a time, where the same texels
        // are read at both ends of the step.
        let (mut checked, mut total) = (0, 0);
        for i in 0..dir.len() {
            let dyi = &dy[i * c..][..c];
            let f = |d: [f32; 3], a: [f32; 6], b: f32| {
                let lk = CubeLookups {
                    dir: &[d],
                    uv_da: Some(&[a]),
                    bias: Some(&[b]),
                };
                let o = cube_forward(&levels, &lk, &opts).unwrap();
                o.iter()
                    .zip(dyi)
                    .map(|(x, y)| f64::from(*x) * f64::from(*y))
                    .sum::<f64>()
            };
            let mut analytic: Vec<f32> = g.dir.as_ref().unwrap()[i].to_vec();
            if filter != GradFilter::Bilinear {
                analytic.extend(g.uv_da.as_ref().unwrap()[i]);
                analytic.push(g.bias.as_ref().unwrap()[i]);
            }
            for (p, &a) in analytic.iter().enumerate() {
                let moved = |s: f32| {
                    let (mut d, mut q, mut b) = (dir[i], da[i], bias[i]);
                    match p {
                        0..=2 => d[p] += s,
                        3..=8 => q[p - 3] += s,
                        _ => b += s,
                    }
                    (d, q, b)
                };
                let h = match p {
                    0..=2 => 0.02 / n as f32,
                    3..=8 => 0.02 * da[i][p - 3].abs().max(0.1 / n as f32),
                    _ => 0.02,
                };
                let same = |s: f32| {
                    let (d, q, b) = moved(s);
                    let lk = CubeLookups {
                        dir: &[d],
                        uv_da: Some(&[q]),
                        bias: Some(&[b]),
                    };
                    super::cube::tap_set(&levels, &lk, &opts)
                };
                total += 1;
                if same(h) != same(-h) {
                    continue;
                }
                let fd = |s: f32| {
                    let ((d1, q1, b1), (d0, q0, b0)) = (moved(s), moved(-s));
                    (f(d1, q1, b1) - f(d0, q0, b0)) / (2.0 * f64::from(s))
                };
                let (f1, f2) = (fd(h), fd(0.5 * h));
                let scale = f1.abs().max(f2.abs()).max(1e-2);
                if (f1 - f2).abs() > 0.02 * scale {
                    continue;
                }
                checked += 1;
                assert!(
                    (f64::from(a) - f2).abs() <= 0.02 * scale + 1e-3,
                    "{filter} lookup {i} {:?} param {p}: {a} vs {f2}",
                    dir[i]
                );
            }
        }
        assert!(
            checked * 10 >= total * 6,
            "{filter}: {checked} of {total} smooth"
        );
    }
}
