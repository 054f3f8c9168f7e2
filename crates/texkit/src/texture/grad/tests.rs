//! The adjoints against independent computations: the forward filters,
//! central differences, the adjoint identity, partition of unity, thread
//! counts and bad input.

use glam::Vec2;

use super::pyramid::{adjoint, build, FloatLevel};
use super::*;
use crate::color::Rgba;
use crate::image::Image;
use crate::texture::{Filter, FilterOptions, MipFilter, MipMap, TexCoord, Texture2D, WrapMode};

/// A small deterministic generator (no dependency, same on every run).
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f32 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 40) as f32) / (1u64 << 24) as f32
    }
}

/// A smooth-ish positive texture of `c` channels.
fn texels(w: u32, h: u32, c: usize, seed: u64) -> Vec<f32> {
    let mut r = Lcg(seed);
    (0..w as usize * h as usize * c)
        .map(|_| 0.2 + 0.6 * r.next())
        .collect()
}

fn levels_of(p: &[FloatLevel], c: usize) -> Levels<'_> {
    Levels::new(
        c,
        p.iter()
            .map(|l| Level {
                width: l.width,
                height: l.height,
                texels: &l.texels,
            })
            .collect(),
    )
    .unwrap()
}

/// Random lookups: uv over two periods, derivatives of 0.3 to 6 texels
/// in any direction (of a `w` x `h` texture), biases in [-1, 2].
fn lookups(n: usize, w: u32, h: u32, seed: u64) -> (Vec<[f32; 2]>, Vec<[f32; 4]>, Vec<f32>) {
    let mut r = Lcg(seed);
    let mut uv = Vec::new();
    let mut da = Vec::new();
    let mut bias = Vec::new();
    for _ in 0..n {
        uv.push([r.next() * 2.0 - 0.5, r.next() * 2.0 - 0.5]);
        let (a, s1, s2, b) = (
            r.next() * 6.3,
            0.3 + 5.7 * r.next(),
            0.3 + 3.0 * r.next(),
            r.next() * 6.3,
        );
        let (wf, hf) = (w as f32, h as f32);
        da.push([
            s1 * a.cos() / wf,
            s2 * b.cos() / wf,
            s1 * a.sin() / hf,
            s2 * b.sin() / hf,
        ]);
        bias.push(r.next() * 3.0 - 1.0);
    }
    (uv, da, bias)
}

const FILTERS: [GradFilter; 6] = [
    GradFilter::Nearest,
    GradFilter::Bilinear,
    GradFilter::MipNearest,
    GradFilter::MipLinear,
    GradFilter::Aniso,
    GradFilter::Ewa,
];

const WRAPS: [WrapMode; 4] = [
    WrapMode::Repeat,
    WrapMode::Clamp,
    WrapMode::Mirror,
    WrapMode::Border,
];

#[test]
fn taps_sum_to_the_forward_filters() {
    let (w, h) = (16, 12);
    let base = texels(w, h, 4, 1);
    let pyr = build(&base, w, h, 4, MipFilter::Box, Wrap2::default()).unwrap();
    let img = Image::from_vec(
        w,
        h,
        base.chunks(4)
            .map(|t| Rgba::new(t[0], t[1], t[2], t[3]))
            .collect(),
    )
    .unwrap();
    let mip =
        std::sync::Arc::new(MipMap::from_image(img, MipFilter::Box, Wrap2::default()).unwrap());
    // The pyramid is the forward pass's.
    for (k, l) in pyr.iter().enumerate() {
        let f = mip.level(k);
        let flat: Vec<f32> = f
            .texels()
            .iter()
            .flat_map(|t| t.to_vec4().to_array())
            .collect();
        assert_eq!(flat, l.texels, "level {k}");
    }
    let (uv, da, _) = lookups(400, w, h, 2);
    for wrap in WRAPS {
        for (gf, f) in [
            (GradFilter::Nearest, Filter::Nearest),
            (GradFilter::Bilinear, Filter::Bilinear),
            (GradFilter::MipLinear, Filter::Trilinear),
            (GradFilter::Aniso, Filter::Aniso),
            (GradFilter::Ewa, Filter::Ewa),
        ] {
            let opts = GradOptions {
                wrap: Wrap2::from(wrap),
                ..GradOptions::new(gf)
            };
            let lk = Lookups {
                uv: &uv,
                uv_da: Some(&da),
                bias: None,
            };
            let got = texture_forward(&levels_of(&pyr, 4), &lk, &opts).unwrap();
            let t = Texture2D::new(mip.clone())
                .with_filter(FilterOptions::new(f).with_lod(LodRule::Major))
                .with_wrap(wrap)
                .with_border(Rgba::new(0.0, 0.0, 0.0, 0.0));
            for (i, (uv, d)) in uv.iter().zip(&da).enumerate() {
                let c = TexCoord::new(
                    Vec2::from(*uv),
                    Vec2::new(d[0], d[2]),
                    Vec2::new(d[1], d[3]),
                );
                let want = t.sample(c).to_vec4().to_array();
                for ch in 0..4 {
                    let g = got[4 * i + ch];
                    assert!(
                        (g - want[ch]).abs() < 2e-5,
                        "{gf} {wrap} lookup {i}: {g} vs {}",
                        want[ch]
                    );
                }
            }
        }
    }
}

/// sum(a * b) in f64.
pub(super) fn dot64(a: &[f32], b: &[f32]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| f64::from(*x) * f64::from(*y))
        .sum()
}

/// <grads, levels> summed over levels, in f64.
pub(super) fn levels_dot(grads: &[Vec<f32>], levels: &[FloatLevel]) -> f64 {
    grads
        .iter()
        .zip(levels)
        .map(|(g, l)| dot64(g, &l.texels))
        .sum()
}

/// sum(dy * forward) in f64.
fn loss(levels: &Levels, lk: &Lookups, dy: &[f32], opts: &GradOptions) -> f64 {
    dot64(&texture_forward(levels, lk, opts).unwrap(), dy)
}

/// Central differences of each lookup parameter against the gradient, at
/// points where two step sizes agree (no kink within the step).
#[test]
fn parameter_gradients_match_central_differences() {
    let (w, h, c) = (16, 16, 3);
    let pyr = build(
        &texels(w, h, c, 3),
        w,
        h,
        c,
        MipFilter::Box,
        Wrap2::default(),
    )
    .unwrap();
    let levels = levels_of(&pyr, c);
    let (uv, da, bias) = lookups(120, w, h, 4);
    let mut r = Lcg(5);
    for filter in [
        GradFilter::Bilinear,
        GradFilter::MipLinear,
        GradFilter::Aniso,
        GradFilter::Ewa,
    ] {
        for wrap in [WrapMode::Repeat, WrapMode::Border] {
            let opts = GradOptions {
                wrap: Wrap2::from(wrap),
                analytic_ewa: true,
                ..GradOptions::new(filter)
            };
            let (mut checked, mut total) = (0, 0);
            for i in 0..uv.len() {
                let dy: Vec<f32> = (0..c).map(|_| r.next() - 0.3).collect();
                let one = |uv: [f32; 2], da: [f32; 4], b: f32| {
                    let lk = Lookups {
                        uv: &[uv],
                        uv_da: Some(&[da]),
                        bias: Some(&[b]),
                    };
                    (lk_loss(&levels, &lk, &dy, &opts), ())
                };
                let lk = Lookups {
                    uv: &uv[i..=i],
                    uv_da: Some(&da[i..=i]),
                    bias: Some(&bias[i..=i]),
                };
                let g = texture_grad(&levels, &lk, &dy, &opts).unwrap();
                let mut analytic = vec![g.uv.as_ref().unwrap()[0][0], g.uv.as_ref().unwrap()[0][1]];
                if filter != GradFilter::Bilinear {
                    analytic.extend(g.uv_da.as_ref().unwrap()[0]);
                }
                if filter == GradFilter::MipLinear {
                    analytic.push(g.bias.as_ref().unwrap()[0]);
                }
                for (p, &a) in analytic.iter().enumerate() {
                    let fd = |step: f32| {
                        let at = |s: f32| {
                            let (mut u, mut d, mut b) = (uv[i], da[i], bias[i]);
                            match p {
                                0 | 1 => u[p] += s,
                                2..=5 => d[p - 2] += s,
                                _ => b += s,
                            }
                            one(u, d, b).0
                        };
                        (at(step) - at(-step)) / (2.0 * f64::from(step))
                    };
                    // Steps of about 1/50 texel or of the derivative.
                    let base = if p < 2 {
                        0.02 / w as f32
                    } else if p < 6 {
                        0.02 * da[i][p - 2].abs().max(0.1 / w as f32)
                    } else {
                        0.02
                    };
                    let (f1, f2) = (fd(base), fd(0.5 * base));
                    total += 1;
                    // The same taps at both ends of the step: no texel
                    // boundary, level or probe count change within it.
                    let moved = |s: f32| {
                        let (mut u, mut d, mut b) = (uv[i], da[i], bias[i]);
                        match p {
                            0 | 1 => u[p] += s,
                            2..=5 => d[p - 2] += s,
                            _ => b += s,
                        }
                        tap_set(&levels, u, d, b, &opts)
                    };
                    if moved(base) != moved(-base) {
                        continue;
                    }
                    let scale = f1.abs().max(f2.abs()).max(1e-2);
                    if (f1 - f2).abs() > 0.02 * scale {
                        continue; // a kink (a tap entering, a level clamp) within the step
                    }
                    checked += 1;
                    let err = (f64::from(a) - f2).abs();
                    assert!(err <= 0.02 * scale + 1e-3, "{filter} {wrap} lookup {i} param {p}: gradient {a}, central difference {f2} ({f1})");
                }
            }
            assert!(
                checked * 10 >= total * 6,
                "{filter} {wrap}: only {checked} of {total} points were smooth"
            );
        }
    }
}

/// The texels a lookup reads (level, x, y), in order; a tap of weight zero
/// (a level at the clamp) is not read.
pub(super) struct TapSet(pub(super) Vec<(usize, u32, u32)>);

impl Sink for TapSet {
    fn tap(&mut self, level: usize, x: u32, y: u32, w: f32) -> f32 {
        if w != 0.0 {
            self.0.push((level, x, y));
        }
        0.0
    }
    fn add(&mut self, _: &[f32; dual::PARAMS]) {}
}

/// The texels a lookup reads (level, x, y), in order.
fn tap_set(
    levels: &Levels,
    uv: [f32; 2],
    da: [f32; 4],
    b: f32,
    opts: &GradOptions,
) -> Vec<(usize, u32, u32)> {
    let sizes: Vec<(u32, u32)> = levels
        .levels()
        .iter()
        .map(|l| (l.width, l.height))
        .collect();
    let lk = Lookups {
        uv: &[uv],
        uv_da: Some(&[da]),
        bias: Some(&[b]),
    };
    let mut set = TapSet(Vec::new());
    if let Some(l) = lookup(&lk, 0, opts) {
        taps(&sizes, &l, &mut set);
    }
    set.0
}

fn lk_loss(levels: &Levels, lk: &Lookups, dy: &[f32], opts: &GradOptions) -> f64 {
    loss(levels, lk, dy, opts)
}

/// <dy, f(levels)> = <grad, levels>: each filter is linear in its texels.
#[test]
fn texel_gradients_are_the_transpose() {
    let (w, h, c) = (13, 10, 2);
    let pyr = build(
        &texels(w, h, c, 6),
        w,
        h,
        c,
        MipFilter::Box,
        Wrap2::default(),
    )
    .unwrap();
    let levels = levels_of(&pyr, c);
    let (uv, da, bias) = lookups(500, w, h, 7);
    let mut r = Lcg(8);
    let dy: Vec<f32> = (0..uv.len() * c).map(|_| r.next() - 0.5).collect();
    for filter in FILTERS {
        for wrap in WRAPS {
            let opts = GradOptions {
                wrap: Wrap2::from(wrap),
                ..GradOptions::new(filter)
            };
            let lk = Lookups {
                uv: &uv,
                uv_da: Some(&da),
                bias: Some(&bias),
            };
            let lhs = loss(&levels, &lk, &dy, &opts);
            let g = texture_grad(&levels, &lk, &dy, &opts).unwrap();
            let rhs = levels_dot(&g.levels, &pyr);
            assert!(
                (lhs - rhs).abs() < 1e-4 * lhs.abs().max(1.0),
                "{filter} {wrap}: {lhs} vs {rhs}"
            );
            if wrap == WrapMode::Repeat {
                // Partition of unity: the weights of each lookup sum to 1.
                for ch in 0..c {
                    let want: f64 = dy.iter().skip(ch).step_by(c).map(|&d| f64::from(d)).sum();
                    let got: f64 = g
                        .levels
                        .iter()
                        .flat_map(|g| g.iter().skip(ch).step_by(c))
                        .map(|&d| f64::from(d))
                        .sum();
                    assert!(
                        (want - got).abs() < 1e-3,
                        "{filter}: texel gradients sum to {got}, dy to {want}"
                    );
                }
            }
        }
    }
}

#[test]
fn pyramid_adjoint_is_the_transpose_of_the_build() {
    for (w, h) in [(16, 16), (13, 6), (1, 9), (7, 1)] {
        for filter in MipFilter::ALL {
            let c = 3;
            let base = texels(w, h, c, 9);
            let pyr = build(&base, w, h, c, filter, Wrap2::default()).unwrap();
            let mut r = Lcg(10);
            let grads: Vec<Vec<f32>> = pyr
                .iter()
                .map(|l| l.texels.iter().map(|_| r.next() - 0.5).collect())
                .collect();
            // <g, build(base)> summed over levels = <adjoint(g), base> (no
            // clamp at zero is in force on this positive, smooth-ish texture).
            let lhs = levels_dot(&grads, &pyr);
            let g0 = adjoint(&levels_of(&pyr, c), grads.clone(), filter, Wrap2::default());
            let rhs = dot64(&g0, &base);
            assert!(
                (lhs - rhs).abs() < 1e-4 * lhs.abs().max(1.0),
                "{w}x{h} {filter}: {lhs} vs {rhs}"
            );
        }
    }
}

#[test]
fn gradients_are_the_same_bits_on_any_thread_count() {
    let (w, h, c) = (64, 48, 4);
    let pyr = build(
        &texels(w, h, c, 11),
        w,
        h,
        c,
        MipFilter::Box,
        Wrap2::default(),
    )
    .unwrap();
    let levels = levels_of(&pyr, c);
    // More lookups than one round, crowded onto few texels.
    let (mut uv, da, bias) = lookups(70_000, w, h, 12);
    for u in &mut uv {
        u[0] *= 0.2;
    }
    let dy: Vec<f32> = {
        let mut r = Lcg(13);
        (0..uv.len() * c).map(|_| r.next() - 0.5).collect()
    };
    for filter in [GradFilter::Bilinear, GradFilter::MipLinear, GradFilter::Ewa] {
        let opts = GradOptions::new(filter);
        let lk = Lookups {
            uv: &uv,
            uv_da: Some(&da),
            bias: Some(&bias),
        };
        let run = |threads: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| texture_grad(&levels, &lk, &dy, &opts).unwrap())
        };
        let one = run(1);
        for t in [2, 4] {
            assert!(run(t) == one, "{filter}: {t} threads differ from 1");
        }
    }
}

#[test]
fn bad_input_is_an_error_or_a_zero_gradient() {
    let (w, h, c) = (8, 8, 3);
    let pyr = build(
        &texels(w, h, c, 14),
        w,
        h,
        c,
        MipFilter::Box,
        Wrap2::default(),
    )
    .unwrap();
    let levels = levels_of(&pyr, c);
    let uv = [[f32::NAN, 0.5], [0.5, f32::INFINITY], [0.3, 0.6]];
    let da = [[f32::NAN; 4], [0.1; 4], [f32::INFINITY, 0.0, 0.0, 0.1]];
    for filter in FILTERS {
        let opts = GradOptions::new(filter);
        let lk = Lookups {
            uv: &uv,
            uv_da: Some(&da),
            bias: None,
        };
        let e = texture_grad(&levels, &lk, &[0.0; 4], &opts)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("4 values") && e.contains("3 lookups of 3 channels are 9"),
            "{e}"
        );
        let g = texture_grad(&levels, &lk, &[1.0; 9], &opts).unwrap();
        if let Some(u) = &g.uv {
            assert_eq!(&u[..2], &[[0.0; 2]; 2]);
            assert!(u[2].iter().all(|v| v.is_finite()));
        }
        let empty = Lookups {
            uv: &[],
            uv_da: Some(&[]),
            bias: None,
        };
        let g = texture_grad(&levels, &empty, &[], &opts).unwrap();
        assert!(g.levels.iter().flatten().all(|&v| v == 0.0));
    }
    let no_da = Lookups {
        uv: &uv,
        uv_da: None,
        bias: None,
    };
    let e = texture_grad(
        &levels,
        &no_da,
        &[1.0; 9],
        &GradOptions::new(GradFilter::Ewa),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("needs uv_da"), "{e}");
    let e = Levels::new(
        3,
        vec![Level {
            width: 4,
            height: 4,
            texels: &[0.0; 47],
        }],
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("47 values") && e.contains("48"), "{e}");
    assert_eq!(
        "linear-mipmap-linear".parse::<GradFilter>().unwrap(),
        GradFilter::MipLinear
    );
    assert!("cubic"
        .parse::<GradFilter>()
        .unwrap_err()
        .to_string()
        .contains("mip-linear"));
}
