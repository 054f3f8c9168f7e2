//! The cube-map adjoints' taps (`texture::grad::cube`) against the cube
//! map's own lookups: every filter, directions near edges and corners.

use glam::{Vec2, Vec3};

use crate::color::Rgba;
use crate::envmap::{CubeMap, EnvCoord, EnvironmentMap};
use crate::image::Image;
use crate::texture::grad::cube::{cube_forward, CubeLookups};
use crate::texture::grad::cube_tests::{as_levels, cube_levels, lookups, FILTERS};
use crate::texture::grad::{GradFilter, GradOptions};
use crate::texture::{level_of_detail, LevelBlend, LodRule};

#[test]
fn cube_taps_sum_to_the_cube_maps_lookups() {
    let n = 8;
    let (faces, stacked) = cube_levels(n, 4, 1);
    let imgs: [Image<Rgba>; 6] = std::array::from_fn(|f| {
        Image::from_vec(
            n,
            n,
            faces[f]
                .chunks(4)
                .map(|t| Rgba::new(t[0], t[1], t[2], t[3]))
                .collect(),
        )
        .unwrap()
    });
    let env = EnvironmentMap::from_cube(CubeMap::from_faces(imgs).unwrap());
    let cube = env.as_cube().unwrap();
    let (dir, da, bias) = lookups(600, n, 2);
    let levels = as_levels(&stacked, 4);
    for filter in FILTERS {
        let lk = CubeLookups {
            dir: &dir,
            uv_da: Some(&da),
            bias: Some(&bias),
        };
        let got = cube_forward(&levels, &lk, &GradOptions::new(filter)).unwrap();
        for i in 0..dir.len() {
            let at = |k: usize| Vec3::new(da[i][k], da[i][k + 2], da[i][k + 4]);
            let c = EnvCoord {
                dir: Vec3::from_array(dir[i]),
                dx: at(0),
                dy: at(1),
            };
            let (face, t) = env.tex_coord(&c).unwrap();
            let level = (level_of_detail(t.dx, t.dy, Vec2::splat(n as f32), LodRule::Major)
                + bias[i])
                .clamp(0.0, 3.0);
            let want = match filter {
                GradFilter::Nearest => cube.nearest(face, t.uv),
                GradFilter::Bilinear => cube.lookup_level(face, t.uv, 0.0, LevelBlend::Linear),
                GradFilter::MipNearest => cube.lookup_level(face, t.uv, level, LevelBlend::Floor),
                _ => cube.lookup_level(face, t.uv, level, LevelBlend::Linear),
            }
            .to_array();
            for ch in 0..4 {
                let g = got[4 * i + ch];
                assert!(
                    (g - want[ch]).abs() < 1e-4,
                    "{filter} lookup {i} {:?}: {g} vs {}",
                    dir[i],
                    want[ch]
                );
            }
        }
    }
}
