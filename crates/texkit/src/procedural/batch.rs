//! Noise over batches of points, eight points at a time, in f32 or f64:
//! the lattice hashes per lane from the permutation table, then the fades,
//! corner dot products and lerps across the eight lanes, which the
//! compiler turns into SIMD (AVX2 when the CPU has it, chosen at run time;
//! no FMA, so both paths give the same bits). f32 has a hand-written AVX2
//! form beside this one (`batch_avx2.rs`); its result is within 2e-6 of the
//! f64 reference [`super::noise::Noise::noise3`] for points of f32
//! coordinates. The f64 lanes give the reference's bits: the same floor,
//! table dot products and lerps in the same order. Non-finite points give
//! 0, as there.

use std::ops::{Add, Mul, Neg, Sub};

use super::noise::Noise;

pub(super) const LANES: usize = 8;

/// A lane's number type: f32 or f64.
pub(super) trait Float:
    Copy
    + Default
    + PartialOrd
    + Send
    + Sync
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Neg<Output = Self>
{
    /// Whether the 2002 gradients are Perlin's selects on the hash bits
    /// (f32, as its AVX2 form does) or the table's dot products (f64, as
    /// the reference does: the two differ in the sign of some zeros).
    const SELECTS: bool;
    fn of(x: f64) -> Self;
    fn is_finite(self) -> bool;
    /// floor(x) for finite x.
    fn floor(self) -> Self;
    /// The low 8 bits of the integer `self` (a floor), as `(i64) & 255`.
    fn cell(self) -> usize;
    /// `out[i]` = noise at `points[i]` with AVX2.
    ///
    /// # Safety
    ///
    /// The CPU must support AVX2; [`Batch::run`] checks it.
    #[cfg(target_arch = "x86_64")]
    unsafe fn run_avx2(b: &Batch<'_, Self>, points: &[[Self; 3]], out: &mut [Self]);
}

impl Float for f32 {
    const SELECTS: bool = true;
    #[inline(always)]
    fn of(x: f64) -> Self {
        x as f32
    }
    #[inline(always)]
    fn is_finite(self) -> bool {
        f32::is_finite(self)
    }
    #[inline(always)]
    fn floor(self) -> Self {
        f32::floor(self)
    }
    #[inline(always)]
    fn cell(self) -> usize {
        // f32 beyond 2^31 saturates; only its low 8 bits matter and such
        // coordinates have no fraction left to noise anyway.
        (self as i64 & 255) as usize
    }
    /// The hand-written form, `batch_avx2.rs`.
    #[cfg(target_arch = "x86_64")]
    unsafe fn run_avx2(b: &Batch<'_, f32>, points: &[[f32; 3]], out: &mut [f32]) {
        // SAFETY: the caller upholds the contract (AVX2).
        unsafe { b.run_avx2(points, out) }
    }
}

impl Float for f64 {
    const SELECTS: bool = false;
    #[inline(always)]
    fn of(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn is_finite(self) -> bool {
        f64::is_finite(self)
    }
    #[inline(always)]
    fn floor(self) -> Self {
        // The reference's floor maps -0 to +0 (`x as i64 as f64`); adding
        // +0 does the same and leaves every other floor as it is.
        f64::floor(self) + 0.0
    }
    #[inline(always)]
    fn cell(self) -> usize {
        (self as i64 & 255) as usize
    }
    /// The portable lanes compiled for AVX2.
    #[cfg(target_arch = "x86_64")]
    unsafe fn run_avx2(b: &Batch<'_, f64>, points: &[[f64; 3]], out: &mut [f64]) {
        // SAFETY: the caller upholds the contract (AVX2).
        unsafe { b.run_portable_avx2(points, out) }
    }
}

/// The tables of one noise field in the batch layout.
pub(super) struct Batch<'a, F: Float> {
    perm: &'a [u8; 512],
    /// The permutation widened to i32 (the f32 AVX2 form gathers from it).
    #[cfg(target_arch = "x86_64")]
    perm32: Box<[i32; 512]>,
    gx: Vec<F>,
    gy: Vec<F>,
    gz: Vec<F>,
    mask: u8,
    quintic: bool,
}

impl<'a, F: Float> Batch<'a, F> {
    pub(super) fn new(n: &'a Noise) -> Self {
        Batch {
            perm: &n.perm,
            #[cfg(target_arch = "x86_64")]
            perm32: Box::new(n.perm.map(i32::from)),
            gx: n.gradients.iter().map(|g| F::of(g.x)).collect(),
            gy: n.gradients.iter().map(|g| F::of(g.y)).collect(),
            gz: n.gradients.iter().map(|g| F::of(g.z)).collect(),
            mask: n.mask,
            quintic: n.quintic(),
        }
    }

    /// `out[i]` = noise at `points[i]`.
    pub(super) fn run(&self, points: &[[F; 3]], out: &mut [F]) {
        #[cfg(target_arch = "x86_64")]
        if crate::cpu::avx2_allowed() {
            // SAFETY: the CPU has AVX2 (`avx2_allowed` checked it).
            unsafe { F::run_avx2(self, points, out) };
            return;
        }
        self.run_portable(points, out);
    }

    /// The portable lanes compiled for AVX2.
    ///
    /// # Safety
    ///
    /// The CPU must support AVX2; callers check it (`avx2_allowed`).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn run_portable_avx2(&self, points: &[[F; 3]], out: &mut [F]) {
        self.run_portable(points, out);
    }

    #[inline(always)]
    fn run_portable(&self, points: &[[F; 3]], out: &mut [F]) {
        for (p, o) in points.chunks(LANES).zip(out.chunks_mut(LANES)) {
            let mut block = [[F::default(); 3]; LANES];
            block[..p.len()].copy_from_slice(p);
            let v = self.eight(&block);
            o.copy_from_slice(&v[..o.len()]);
        }
    }

    #[inline(always)]
    fn eight(&self, p: &[[F; 3]; LANES]) -> [F; LANES] {
        let zero = F::default();
        let mut r = [[zero; LANES]; 3];
        let mut hash = [[0u8; LANES]; 8];
        let mut finite = [true; LANES];
        let pm = self.perm;
        for k in 0..LANES {
            let mut cell = [0usize; 3];
            for a in 0..3 {
                let x = p[k][a];
                finite[k] &= x.is_finite();
                let x = if x.is_finite() { x } else { zero };
                let f = x.floor();
                r[a][k] = x - f;
                cell[a] = f.cell();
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
        let fade = |t: F| {
            if self.quintic {
                t * t * t * (t * (t * F::of(6.0) - F::of(15.0)) + F::of(10.0))
            } else {
                t * t * (F::of(3.0) - F::of(2.0) * t)
            }
        };
        let mut n = [[zero; LANES]; 8];
        for c in 0..8 {
            let (ox, oy, oz) = (
                F::of((c & 1) as f64),
                F::of(((c >> 1) & 1) as f64),
                F::of((c >> 2) as f64),
            );
            if self.quintic && F::SELECTS {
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
        let lerp = |t: F, a: F, b: F| a + t * (b - a);
        let mut out = [zero; LANES];
        for k in 0..LANES {
            let (u, v, w) = (fade(r[0][k]), fade(r[1][k]), fade(r[2][k]));
            let y0 = lerp(v, lerp(u, n[0][k], n[1][k]), lerp(u, n[2][k], n[3][k]));
            let y1 = lerp(v, lerp(u, n[4][k], n[5][k]), lerp(u, n[6][k], n[7][k]));
            out[k] = if finite[k] { lerp(w, y0, y1) } else { zero };
        }
        out
    }
}

impl Batch<'_, f32> {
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

    #[test]
    fn f64_batches_give_the_reference_bits() {
        for n in [Noise::improved(), Noise::seeded(5), Noise::classic(2)] {
            let points: Vec<[f64; 3]> = (0..5003)
                .map(|i| {
                    let i = f64::from(i);
                    [
                        (i * 0.618_034).fract() * 600.0 - 300.0,
                        (i * 0.414_214).fract() * 50.0 - 1.0,
                        i * 0.25 - 7.0,
                    ]
                })
                .chain([
                    [-0.0, 0.0, -0.0],
                    [-1.0, -2.0, 3.0],
                    [f64::NAN, 0.0, 0.0],
                    [f64::NEG_INFINITY, 1.0, 2.0],
                    [1e300, -1e300, 0.5],
                    [4_503_599_627_370_497.0, -9.3e18, 1e-300],
                    [-1e-300, 255.999_999_999, 256.0],
                ])
                .collect();
            let mut out = vec![0f64; points.len()];
            n.noise3_many_f64(&points, &mut out).unwrap();
            let b = super::Batch::<f64>::new(&n);
            let mut portable = vec![0f64; points.len()];
            b.run_portable(&points, &mut portable);
            for ((p, o), q) in points.iter().zip(&out).zip(&portable) {
                let want = n.noise3(p[0], p[1], p[2]);
                assert_eq!(o.to_bits(), want.to_bits(), "{p:?}: {o} vs {want}");
                assert_eq!(q.to_bits(), want.to_bits(), "{p:?}: portable {q} vs {want}");
            }
        }
    }

    #[test]
    fn octave_batches_give_fbm_and_turbulence_bit_for_bit() {
        use crate::procedural::noise::{fbm, turbulence};
        use glam::DVec3;
        let n = Noise::seeded(11);
        let points: Vec<[f64; 3]> = (0..9001)
            .map(|i| {
                let i = f64::from(i);
                [
                    (i * 0.618_034).fract() * 40.0 - 20.0,
                    i * 0.003,
                    -(i * 0.3).fract(),
                ]
            })
            .chain([[f64::NAN, 0.0, 1.0], [1e300, 2.0, 3.0], [-0.0, 0.5, 7.0]])
            .collect();
        let mut out = vec![0f64; points.len()];
        for octaves in [1, 6, 40] {
            n.fbm_many_f64(&points, &mut out, octaves, 2.03, 0.47)
                .unwrap();
            for (p, o) in points.iter().zip(&out) {
                let want = fbm(&n, DVec3::from_array(*p), octaves, 2.03, 0.47);
                assert_eq!(o.to_bits(), want.to_bits(), "fbm {octaves} at {p:?}");
            }
            n.turbulence_many_f64(&points, &mut out, octaves).unwrap();
            for (p, o) in points.iter().zip(&out) {
                let want = turbulence(&n, DVec3::from_array(*p), octaves);
                assert_eq!(o.to_bits(), want.to_bits(), "turbulence {octaves} at {p:?}");
            }
        }
        assert!(n.fbm_many_f64(&points, &mut out[1..], 3, 2.0, 0.5).is_err());
    }

    #[cfg(target_arch = "x86_64")]
    #[test]
    fn the_avx2_path_gives_the_portable_bits() {
        if !std::arch::is_x86_feature_detected!("avx2") {
            return;
        }
        for n in [Noise::improved(), Noise::seeded(3), Noise::classic(7)] {
            let b = super::Batch::<f32>::new(&n);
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
