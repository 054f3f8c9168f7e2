//! Workload W1 (shared ANCHORS.md): `scenes/w1.toml`, 1024 x 1024, every
//! real-time filter, both threads. Run: `cargo bench -p texkit --bench render`
//! (one filter: `cargo bench -p texkit --bench render -- w1_1024/ewa`);
//! `w1_1024/<filter>_quad` with the quad's derivatives
//! (`derivatives = "quad"`).

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use texkit::{render, Aov, Derivatives, Filter, Scene};

fn w1(c: &mut Criterion) {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenes/w1.toml");
    let scene = Scene::load(path).expect("scenes/w1.toml loads");
    let mut g = c.benchmark_group("w1_1024");
    g.sample_size(10);
    g.throughput(Throughput::Elements(1024 * 1024));
    for filter in [
        Filter::Nearest,
        Filter::Bilinear,
        Filter::Trilinear,
        Filter::Aniso,
        Filter::Ewa,
        Filter::Sat,
    ] {
        for derivatives in [Derivatives::Exact, Derivatives::Quad] {
            let mut s = scene.clone();
            s.output.derivatives = derivatives;
            for t in &mut s.textures {
                *t = t.clone().with_filter(filter);
            }
            let name = match derivatives {
                Derivatives::Exact => filter.name().to_string(),
                _ => format!("{}_{derivatives}", filter.name()),
            };
            g.bench_function(name, |b| {
                b.iter(|| render(black_box(&s), Aov::Color, &|_, _| {}).unwrap())
            });
        }
    }
    g.finish();
}

criterion_group!(benches, w1);
criterion_main!(benches);
