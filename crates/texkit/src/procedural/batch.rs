//! Noise over batches of points in f32, eight points at a time: the
//! lattice hashes per lane from the permutation table, then the fades,
//! corner dot products and lerps across the eight lanes, which the
//! compiler turns into SIMD (AVX2 when the CPU has it, chosen at run time;
//! no FMA, so both paths give the same bits). The result is within 2e-6 of
//! the f64 reference [`super::noise::Noise::noise3`] for points of f32
//! coordinates; non-finite points give 0, as there.

use super::noise::Noise;

pub(super) const LANES: usize = 8;

/// The tables of one noise field in the batch layout.
pub(super) struct Batch<'a> {
    perm: &'a [u8; 512],
    /// The permutation widened to i32 (the AVX2 path gathers from it).
    #[cfg(target_arch = "x86_64")]
    perm32: Box<[i32; 512]>,
    gx: Vec<f32>,
    gy: Vec<f32>,
    gz: Vec<f32>,
    mask: u8,
    quintic: bool,
}

impl<'a> Batch<'a> {
    pub(super) fn new(n: &'a Noise) -> Self {
        Batch {
            perm: &n.perm,
            #[cfg(target_arch = "x86_64")]
            perm32: Box::new(n.perm.map(i32::from)),
            gx: n.gradients.iter().map(|g| g.x as f32).collect(),
            gy: n.gradients.iter().map(|g| g.y as f32).collect(),
            gz: n.gradients.iter().map(|g| g.z as f32).collect(),
            mask: n.mask,
            quintic: n.quintic(),
        }
    }

    /// `out[i]` = noise at `points[i]`.
    pub(super) fn run(&self, points: &[[f32; 3]], out: &mut [f32]) {
        #[cfg(target_arch = "x86_64")]
        if crate::texture::simd::avx2_allowed() {
            // SAFETY: the CPU has AVX2 (`avx2_allowed` checked it).
            unsafe { self.run_avx2(points, out) };
            return;
        }
        self.run_portable(points, out);
    }

    /// Noise of eight points at a time with AVX2.
    ///
    /// # Safety
    ///
    /// The CPU must support AVX2; callers check it (`simd_path`,
    /// `avx2_allowed`) before dispatching here.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn run_avx2(&self, points: &[[f32; 3]], out: &mut [f32]) {
        let tables = super::batch_avx2::Tables {
            perm: &self.perm32,
            gx: &self.gx,
            gy: &self.gy,
            gz: &self.gz,
            mask: i32::from(self.mask),
            quintic: self.quintic,
        };
        // SAFETY (both calls): AVX2 is enabled here; the gradient tables
        // have an entry for every masked hash (`Noise` builds them so).
        let whole = points.len() / LANES * LANES;
        let (done, tail) = out.split_at_mut(whole);
        let rest = &points[whole..];
        for (p, o) in points[..whole]
            .chunks_exact(LANES)
            .zip(done.chunks_exact_mut(LANES))
        {
            let p: &[[f32; 3]; LANES] = p.try_into().expect("chunks of LANES");
            // SAFETY: this function runs only where AVX2 is (its contract).
            let v = unsafe { super::batch_avx2::eight(&tables, p) };
            o.copy_from_slice(&v);
        }
        if !rest.is_empty() {
            let mut block = [[0f32; 3]; LANES];
            block[..rest.len()].copy_from_slice(rest);
            // SAFETY: as above.
            let v = unsafe { super::batch_avx2::eight(&tables, &block) };
            tail.copy_from_slice(&v[..tail.len()]);
        }
    }

    #[inline(always)]
    fn run_portable(&self, points: &[[f32; 3]], out: &mut [f32]) {
        for (p, o) in points.chunks(LANES).zip(out.chunks_mut(LANES)) {
            let mut block = [[0f32; 3]; LANES];
            block[..p.len()].copy_from_slice(p);
            let v = self.eight(&block);
            o.copy_from_slice(&v[..o.len()]);
        }
    }

    #[inline(always)]
    fn eight(&self, p: &[[f32; 3]; LANES]) -> [f32; LANES] {
        let mut r = [[0f32; LANES]; 3];
        let mut hash = [[0u8; LANES]; 8];
        let mut finite = [true; LANES];
        let pm = self.perm;
        for k in 0..LANES {
            let mut cell = [0usize; 3];
            for a in 0..3 {
                let x = p[k][a];
                finite[k] &= x.is_finite();
                let x = if x.is_finite() { x } else { 0.0 };
                let f = x.floor();
                r[a][k] = x - f;
                // f32 beyond 2^31 saturates; only its low 8 bits matter and
                // such coordinates have no fraction left to noise anyway.
                cell[a] = (f as i64 & 255) as usize;
            }
            let [x, y, z] = cell;
            let a = pm[x] as usize + y;
            let (aa, ab) = (pm[a] as usize + z, pm[a + 1] as usize + z);
            let b = pm[x + 1] as usize + y;
            let (ba, bb) = (pm[b] as usize + z, pm[b + 1] as usize + z);
            let h = [aa, ba, ab, bb, aa + 1, ba + 1, ab + 1, bb + 1];
            for c in 0..8 {
                hash[c][k] = pm[h[c]] & self.mask;
            }
        }
        let fade = |t: f32| {
            if self.quintic {
                t * t * t * (t * (t * 6.0 - 15.0) + 10.0)
            } else {
                t * t * (3.0 - 2.0 * t)
            }
        };
        let mut n = [[0f32; LANES]; 8];
        for c in 0..8 {
            let (ox, oy, oz) = ((c & 1) as f32, ((c >> 1) & 1) as f32, (c >> 2) as f32);
            if self.quintic {
                // Perlin's grad() as selects on the hash bits, lane-parallel
                // (the same 16 edge gradients the table holds).
                for k in 0..LANES {
                    let h = u32::from(hash[c][k]);
                    let (x, y, z) = (r[0][k] - ox, r[1][k] - oy, r[2][k] - oz);
                    let u = if h < 8 { x } else { y };
                    let v = if h < 4 {
                        y
                    } else if h == 12 || h == 14 {
                        x
                    } else {
                        z
                    };
                    let u = if h & 1 == 0 { u } else { -u };
                    let v = if h & 2 == 0 { v } else { -v };
                    n[c][k] = u + v;
                }
            } else {
                for k in 0..LANES {
                    let g = hash[c][k] as usize;
                    n[c][k] = self.gx[g] * (r[0][k] - ox)
                        + self.gy[g] * (r[1][k] - oy)
                        + self.gz[g] * (r[2][k] - oz);
                }
            }
        }
        let lerp = |t: f32, a: f32, b: f32| a + t * (b - a);
        let mut out = [0f32; LANES];
        for k in 0..LANES {
            let (u, v, w) = (fade(r[0][k]), fade(r[1][k]), fade(r[2][k]));
            let y0 = lerp(v, lerp(u, n[0][k], n[1][k]), lerp(u, n[2][k], n[3][k]));
            let y1 = lerp(v, lerp(u, n[4][k], n[5][k]), lerp(u, n[6][k], n[7][k]));
            out[k] = if finite[k] { lerp(w, y0, y1) } else { 0.0 };
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use crate::procedural::noise::Noise;

    #[test]
    fn batches_match_the_f64_reference() {
        for n in [Noise::improved(), Noise::seeded(9), Noise::classic(4)] {
            let points: Vec<[f32; 3]> = (0..10_003)
                .map(|i| {
                    let i = i as f32;
                    [
                        (i * 0.618_034).fract() * 200.0 - 100.0,
                        (i * 0.414_214).fract() * 50.0,
                        i * 0.001 - 3.0,
                    ]
                })
                .chain([
                    [f32::NAN, 0.0, 0.0],
                    [f32::INFINITY, 1.0, 2.0],
                    [1e30, -1e30, 0.5],
                ])
                .collect();
            let mut out = vec![0f32; points.len()];
            n.noise3_many(&points, &mut out).unwrap();
            for (p, o) in points.iter().zip(&out) {
                let want = n.noise3(p[0].into(), p[1].into(), p[2].into());
                assert!((f64::from(*o) - want).abs() < 2e-6, "{p:?}: {o} vs {want}");
            }
        }
    }

    #[cfg(target_arch = "x86_64")]
    #[test]
    fn the_avx2_path_gives_the_portable_bits() {
        if !std::arch::is_x86_feature_detected!("avx2") {
            return;
        }
        for n in [Noise::improved(), Noise::seeded(3), Noise::classic(7)] {
            let b = super::Batch::new(&n);
            let points: Vec<[f32; 3]> = (0..4099)
                .map(|i| {
                    let i = i as f32;
                    [
                        (i * 0.754_877).fract() * 600.0 - 300.0,
                        i * 0.01,
                        -(i * 0.569_84).fract() * 9.0,
                    ]
                })
                .chain([
                    [f32::NAN, 1.0, 2.0],
                    [3e9, -3e9, 0.25],
                    [1e30, -1e30, 0.5],
                    [-0.0, 0.0, 255.5],
                ])
                .collect();
            let (mut a, mut v) = (vec![0f32; points.len()], vec![0f32; points.len()]);
            b.run_portable(&points, &mut a);
            // SAFETY: AVX2 was detected above.
            unsafe { b.run_avx2(&points, &mut v) };
            for ((p, x), y) in points.iter().zip(&a).zip(&v) {
                assert_eq!(x.to_bits(), y.to_bits(), "{p:?}: portable {x}, avx2 {y}");
            }
        }
    }
}
