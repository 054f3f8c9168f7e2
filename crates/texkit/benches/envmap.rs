//! Environment-map benchmarks (docs/PERFORMANCE.md has the figures). Run:
//! `cargo bench -p texkit --bench envmap`.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use texkit::envmap::irradiance::{exact_irradiance, sphere_directions, Sh9};
use texkit::envmap::{EnvCoord, EnvKind, EnvironmentMap};
use texkit::glam::Vec3;
use texkit::{Filter, Rgba};

const LOOKUPS: usize = 1 << 20;

fn sky(d: Vec3) -> Rgba {
    let s = (d.x * 9.0).sin() * (d.y * 7.0).cos() * 0.5 + 0.5;
    Rgba::new(s, 0.5 + 0.5 * d.y, 1.0 - s, 1.0)
}

/// Mirror-like lookups: scattered directions whose derivatives span one
/// to a hundred texels of a 1024-wide panorama.
fn coords() -> Vec<EnvCoord> {
    let dirs = sphere_directions(LOOKUPS);
    dirs.iter()
        .enumerate()
        .map(|(k, &d)| {
            let s = 2f32.powf((k % 7) as f32) * 0.006;
            let t = d.any_orthonormal_vector();
            EnvCoord {
                dir: dirs[(k * 7919) % LOOKUPS],
                dx: t * s,
                dy: d.cross(t) * s * 0.5,
            }
        })
        .collect()
}

fn lookups(c: &mut Criterion) {
    let coords = coords();
    let mut out = vec![Rgba::TRANSPARENT; LOOKUPS];
    let mut g = c.benchmark_group("envmap_lookups_1M");
    g.sample_size(10);
    g.throughput(Throughput::Elements(LOOKUPS as u64));
    for (kind, size) in [
        (EnvKind::LatLong, 512),
        (EnvKind::Cube, 256),
        (EnvKind::Sphere, 512),
    ] {
        let env = EnvironmentMap::from_fn(kind, size, sky).unwrap();
        for filter in [Filter::Bilinear, Filter::Trilinear, Filter::Aniso] {
            let e = env.clone().with_filter(filter).unwrap();
            g.bench_function(format!("{kind}_{size}_{filter}"), |b| {
                b.iter(|| e.sample_many(black_box(&coords), &mut out).unwrap())
            });
        }
    }
    g.finish();
}

fn irradiance(c: &mut Criterion) {
    let env = EnvironmentMap::from_fn(EnvKind::LatLong, 512, sky).unwrap();
    let normals = sphere_directions(512);
    let mut g = c.benchmark_group("irradiance_latlong_1024x512");
    g.sample_size(10);
    g.bench_function("sh9_projection", |b| b.iter(|| Sh9::of(black_box(&env))));
    g.bench_function("exact_512_normals", |b| {
        b.iter(|| exact_irradiance(black_box(&env), &normals))
    });
    g.finish();
}

criterion_group!(benches, lookups, irradiance);
criterion_main!(benches);
