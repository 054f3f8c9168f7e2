//! Both paths of the core against each other: every filter, wrap mode, LOD
//! rule and texel format, footprints from magnification to the last
//! level, NaN and infinite uv and derivatives, far-away coordinates, and
//! blocks of four as the renderer calls them.

use glam::{Vec2, Vec4};

use super::*;
use crate::cpu::{simd_disabled_by_env, simd_path, SIMD_ENV};
use crate::image::ColorSpace;
use crate::image::Image;
use crate::texture::{FilterOptions, LodRule, MipFilter, MipMap, Texture2D, Wrap2, WrapMode};

/// xorshift64: reproducible test inputs in [0, 1).
pub(crate) struct Rng(pub u64);

impl Rng {
    pub(crate) fn f(&mut self) -> f32 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 40) as f32 / (1u64 << 24) as f32
    }
}

/// Lookups over a few periods with footprints from 1/256 texel to past
/// the last level, and the awkward cases at fixed places.
fn coords(rng: &mut Rng, n: usize) -> Vec<TexCoord> {
    let mut c: Vec<TexCoord> = (0..n)
        .map(|i| {
            let uv = Vec2::new(rng.f() * 6.0 - 3.0, rng.f() * 6.0 - 3.0);
            // Every 8th lookup on an exact texel edge or centre of a 16-texel grid.
            let uv = if i % 8 == 3 {
                (uv * 32.0).round() / 32.0
            } else {
                uv
            };
            let r = 2f32.powf(rng.f() * 14.0 - 8.0) / 32.0;
            let a = rng.f() * 6.3;
            TexCoord::new(
                uv,
                Vec2::new(a.cos(), a.sin()) * r,
                Vec2::new(-a.sin(), a.cos()) * r * (0.1 + rng.f()),
            )
        })
        .collect();
    c[3].uv.x = f32::NAN;
    c[12].uv.y = f32::INFINITY;
    c[20].dx.x = f32::INFINITY;
    c[21].dy.y = f32::NAN;
    // Whole periods away, and beyond the texel-space limit.
    c[27].uv = Vec2::new(-12345.6, 98765.4);
    c[35].uv = Vec2::new(3.0e9, -7.5e8);
    // Far wider than the texture, beyond EWA's cap even on the last level.
    c[44].dx = Vec2::new(3000.0, 100.0);
    c[44].dy = Vec2::new(-50.0, 2000.0);
    // A point lookup and a line.
    c[50].dx = Vec2::ZERO;
    c[50].dy = Vec2::ZERO;
    c[51].dy = c[51].dx;
    c
}

fn pyramids() -> [MipMap; 4] {
    let img = Image::from_fn(37, 20, |x, y| {
        [(x * 7) as u8, (y * 11) as u8, ((x * y) % 256) as u8, 200]
    })
    .unwrap();
    let unorm = MipMap::from_rgba8(&img, ColorSpace::Srgb, MipFilter::Box, Wrap2::default());
    let bytes = MipMap::from_rgba8(&img, ColorSpace::Linear, MipFilter::Box, Wrap2::default());
    let float = MipMap::from_image(
        Image::from_fn(24, 40, |x, y| {
            Rgba::new(x as f32 / 7.0, y as f32 / 5.0, 2.0, 0.5)
        })
        .unwrap(),
        MipFilter::Box,
        Wrap2::default(),
    )
    .unwrap();
    let one = MipMap::from_image(
        Image::from_fn(1, 1, |_, _| Rgba::new(0.5, 0.25, 0.125, 1.0)).unwrap(),
        MipFilter::Box,
        Wrap2::default(),
    )
    .unwrap();
    [unorm, float, one, bytes]
}

/// How far the two paths may differ for `filter` at value `want`: 1e-6
/// relative (the float texture's values reach 5), 1e-4 for aniso, whose
/// lane form places its probes in uv rather than texel space.
fn tolerance(filter: Filter, want: Vec4) -> f32 {
    let rel = if filter == Filter::Aniso { 1e-4 } else { 2e-6 };
    rel * want.abs().max_element().max(1.0)
}

#[test]
fn both_paths_agree_on_every_filter_wrap_and_lod_rule() {
    let mut rng = Rng(17);
    let mut lane_runs = 0;
    for mip in pyramids() {
        let base = Texture2D::new(mip).with_border(Rgba::new(0.25, 0.5, 0.75, 1.0));
        for filter in Filter::ALL {
            for lod in LodRule::ALL {
                for u in WrapMode::ALL {
                    for v in WrapMode::ALL {
                        let tex = base
                            .clone()
                            .with_filter(FilterOptions::new(filter).with_lod(lod))
                            .with_wrap(Wrap2 { u, v });
                        // 203: four-block groups, single blocks and a partial one.
                        let c = coords(&mut rng, 203);
                        let (fast, portable) = (tex.sampler(), tex.portable_sampler());
                        lane_runs += usize::from(fast.in_lanes());
                        let mut got = vec![Rgba::TRANSPARENT; c.len()];
                        let mut want = got.clone();
                        fast.sample_with(|i| c[i], &mut got);
                        portable.sample_with(|i| c[i], &mut want);
                        for (k, (g, w)) in got.iter().zip(&want).enumerate() {
                            let (g, w) = (g.to_vec4(), w.to_vec4());
                            assert!(
                                (g - w).abs().max_element() <= tolerance(filter, w),
                                "{filter} {lod} {u}/{v} lookup {k} {:?}: lanes {g:?}, definition {w:?}",
                                c[k]
                            );
                        }
                    }
                }
            }
        }
    }
    if simd_path() == SimdPath::Avx2Fma {
        // Five lane filters on four pyramids, every rule and wrap pair.
        assert_eq!(lane_runs, 5 * 4 * LodRule::ALL.len() * 16);
    }
}

/// A linear 8-bit level 0 read as bytes gives the bits it gives in 16
/// bits, on both paths, with every filter and wrap mode.
#[test]
fn bytes_read_as_their_16_bit_values() {
    let [.., bytes] = pyramids();
    let wide = bytes.widened();
    let mut rng = Rng(5);
    for filter in Filter::ALL {
        for wrap in WrapMode::ALL {
            let tex = |m: &MipMap| {
                Texture2D::new(m.clone())
                    .with_filter(filter)
                    .with_wrap(Wrap2::both(wrap))
                    .with_border(Rgba::new(0.25, 0.5, 0.75, 1.0))
            };
            let (a, b) = (tex(&bytes), tex(&wide));
            let c = coords(&mut rng, 203);
            for (sa, sb) in [
                (a.sampler(), b.sampler()),
                (a.portable_sampler(), b.portable_sampler()),
            ] {
                let mut got = vec![Rgba::TRANSPARENT; c.len()];
                let mut want = got.clone();
                sa.sample_with(|i| c[i], &mut got);
                sb.sample_with(|i| c[i], &mut want);
                for (k, (g, w)) in got.iter().zip(&want).enumerate() {
                    assert_eq!(
                        g.to_vec4().to_array().map(f32::to_bits),
                        w.to_vec4().to_array().map(f32::to_bits),
                        "{filter} {wrap} lookup {k} {:?}",
                        c[k]
                    );
                }
            }
        }
    }
}

/// The renderer's row form equals lookups of the same coordinates.
#[test]
fn rows_equal_their_lookups_on_both_paths() {
    let [mip, ..] = pyramids();
    for quad in [None, Some(QuadRow::Top), Some(QuadRow::Bottom)] {
        rows_equal_their_lookups(
            &mip,
            RowPlanes {
                q: [0.8, -0.01, 0.003],
                u: [0.3, 0.05, -0.02],
                v: [-1.2, 0.013, 0.04],
                quad,
            },
        );
    }
}

fn rows_equal_their_lookups(mip: &MipMap, planes: RowPlanes) {
    // Quads start at even sub-pixels.
    let first = if planes.quad.is_some() { 6 } else { 5 };
    for filter in [
        Filter::Nearest,
        Filter::Bilinear,
        Filter::Trilinear,
        Filter::Aniso,
        Filter::Ewa,
    ] {
        let tex = Texture2D::new(mip.clone()).with_filter(filter);
        let c: Vec<TexCoord> = (0..32).map(|k| planes.at((first + k) as f32)).collect();
        if planes.quad.is_some() {
            // One footprint a quad: pairs of lookups share their derivatives.
            for pair in c.chunks(2) {
                assert_eq!((pair[0].dx, pair[0].dy), (pair[1].dx, pair[1].dy));
            }
        }
        for s in [tex.sampler(), tex.portable_sampler()] {
            let mut row = [[Vec4::ZERO; 8]; 4];
            s.sample_row(&planes, first, &mut row);
            let mut one = vec![Rgba::TRANSPARENT; 32];
            s.sample_with(|i| c[i], &mut one);
            for (k, (r, o)) in row.as_flattened().iter().zip(&one).enumerate() {
                assert!(
                    (*r - o.to_vec4()).abs().max_element() <= tolerance(filter, *r),
                    "{filter} sub-pixel {k}: {r:?} vs {o:?}"
                );
                // The lane form's coordinates are `RowPlanes::at`'s bit for
                // bit, and trilinear's one level a quad is lane by lane's.
                if s.in_lanes() && matches!(filter, Filter::Bilinear | Filter::Trilinear) {
                    assert_eq!(*r, o.to_vec4(), "{filter} sub-pixel {k} {:?}", planes.quad);
                }
            }
        }
    }
}

/// No lookups: nothing read, nothing written, on both paths.
#[test]
fn empty_batches_are_empty() {
    let [mip, ..] = pyramids();
    for filter in Filter::ALL {
        let tex = Texture2D::new(mip.clone()).with_filter(filter);
        for s in [tex.sampler(), tex.portable_sampler()] {
            s.sample_with(|_| unreachable!("no lookup to load"), &mut []);
        }
        tex.sample_many(&[], &mut []).unwrap();
    }
}

#[test]
fn the_environment_variable_takes_auto_and_off() {
    // Each value in a child process: the variable is read once a process.
    let exe = std::env::current_exe().unwrap();
    for (value, ok) in [("off", true), ("auto", true), ("", true), ("fast", false)] {
        let out = std::process::Command::new(&exe)
            .args([
                "--exact",
                "texture::simd::tests::report_the_setting",
                "--nocapture",
            ])
            .env(SIMD_ENV, value)
            .env("TEXKIT_REPORT_SIMD", "1")
            .output()
            .unwrap();
        let text = String::from_utf8_lossy(&out.stdout);
        assert_eq!(text.contains("setting ok"), ok, "{value}: {text}");
        if value == "off" {
            assert!(text.contains("portable (TEXKIT_SIMD=off)"), "{text}");
        }
    }
}

/// Run by the test above in a child process.
#[test]
fn report_the_setting() {
    if std::env::var_os("TEXKIT_REPORT_SIMD").is_none() {
        return;
    }
    match simd_disabled_by_env() {
        Ok(_) => println!("setting ok: {}", simd_path()),
        Err(e) => println!("setting refused: {e}"),
    }
}

/// Flat arrays (numpy's layout, read eight lookups at a time by the lane
/// form) give the bits of the same lookups one `TexCoord` at a time, with
/// and without derivatives, on both paths.
#[test]
fn flat_arrays_read_as_their_lookups() {
    let mut rng = Rng(29);
    let [_, _, _, bytes] = pyramids();
    for filter in Filter::ALL {
        let tex = Texture2D::new(bytes.clone()).with_filter(filter);
        // 203: whole groups of 32, then a partial one.
        let c = coords(&mut rng, 203);
        let flat = |f: fn(&TexCoord) -> Vec2| c.iter().flat_map(|c| f(c).to_array()).collect();
        let (uv, dx, dy): (Vec<f32>, Vec<f32>, Vec<f32>) =
            (flat(|c| c.uv), flat(|c| c.dx), flat(|c| c.dy));
        for s in [tex.sampler(), tex.portable_sampler()] {
            for derivatives in [true, false] {
                let f = Flat {
                    uv: &uv,
                    dx: derivatives.then_some(&dx[..]),
                    dy: derivatives.then_some(&dy[..]),
                };
                let mut got = vec![Rgba::TRANSPARENT; c.len()];
                s.sample_flat(f, &mut got);
                let mut want = got.clone();
                s.sample_with(|i| f.get(i), &mut want);
                for (k, (g, w)) in got.iter().zip(&want).enumerate() {
                    assert_eq!(g, w, "{filter} lookup {k} (derivatives {derivatives})");
                }
                // `from` starts at a lookup.
                s.sample_flat(f.from(40), &mut got[40..]);
                assert_eq!(got, want, "{filter} from lookup 40");
                if derivatives {
                    let mut one = want.clone();
                    s.sample_with(|i| c[i], &mut one);
                    assert_eq!(one, want, "{filter}: Flat::get is the lookup");
                }
            }
        }
    }
}
