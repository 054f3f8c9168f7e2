//! Forward-mode derivatives of one lookup's own parameters: a value and
//! its partial derivatives with respect to the seven numbers a lookup
//! takes ([`Param`]). The adjoints compute every position, level and weight
//! of a lookup in [`Dual`]s, so a tap's weight comes with its derivative
//! (chain rule through probe placement, the footprint ellipse and the level
//! of detail) without a hand-written formula for each.

use std::ops::{Add, Div, Mul, Neg, Sub};

/// The per-lookup parameters, in the order of [`Dual::d`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(usize)]
pub(crate) enum Param {
    U = 0,
    V = 1,
    /// du/dX, du/dY, dv/dX, dv/dY: nvdiffrast's `uv_da` order.
    DuDx = 2,
    DuDy = 3,
    DvDx = 4,
    DvDy = 5,
    Bias = 6,
}

/// How many parameters a lookup has.
pub(crate) const PARAMS: usize = 7;

/// A value and its derivatives with respect to the lookup's parameters
/// (`N` of them: [`PARAMS`] for 2D lookups; cube maps differentiate their
/// projection with respect to a direction and its derivatives, nine).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Dual<const N: usize = PARAMS> {
    pub(crate) v: f32,
    pub(crate) d: [f32; N],
}

impl Dual {
    /// Parameter `p` itself, with value `v`.
    #[inline(always)]
    pub(crate) fn var(v: f32, p: Param) -> Dual {
        Dual::nth(v, p as usize)
    }
}

impl<const N: usize> Dual<N> {
    /// A constant (no derivatives).
    #[inline(always)]
    pub(crate) const fn c(v: f32) -> Self {
        Dual { v, d: [0.0; N] }
    }

    /// Variable `i` itself, with value `v`.
    #[inline(always)]
    pub(crate) fn nth(v: f32, i: usize) -> Self {
        let mut d = [0.0; N];
        d[i] = 1.0;
        Dual { v, d }
    }

    #[inline(always)]
    fn map(self, v: f32, slope: f32) -> Self {
        Dual {
            v,
            d: self.d.map(|x| x * slope),
        }
    }

    #[inline(always)]
    pub(crate) fn sqrt(self) -> Self {
        let r = self.v.sqrt();
        // d sqrt(x) = dx / (2 sqrt x); at 0 the one-sided slope is
        // infinite, taken as 0 (a degenerate footprint).
        self.map(r, if r > 0.0 { 0.5 / r } else { 0.0 })
    }

    /// log2, with the forward pass's [`log2`](crate::texture::filter::log2)
    /// as the value.
    #[inline(always)]
    pub(crate) fn log2(self) -> Self {
        let slope = if self.v > 0.0 && self.v.is_finite() {
            std::f32::consts::LOG2_E / self.v
        } else {
            0.0
        };
        self.map(crate::texture::filter::log2(self.v), slope)
    }

    /// The larger of the two; the derivative of the one taken (the first
    /// on a tie).
    #[inline(always)]
    pub(crate) fn max(self, o: Self) -> Self {
        if o.v > self.v {
            o
        } else {
            self
        }
    }

    #[inline(always)]
    pub(crate) fn abs(self) -> Self {
        if self.v < 0.0 {
            -self
        } else {
            self
        }
    }
}

impl<const N: usize> Add for Dual<N> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        Dual {
            v: self.v + o.v,
            d: std::array::from_fn(|i| self.d[i] + o.d[i]),
        }
    }
}

impl<const N: usize> Sub for Dual<N> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        Dual {
            v: self.v - o.v,
            d: std::array::from_fn(|i| self.d[i] - o.d[i]),
        }
    }
}

impl<const N: usize> Mul for Dual<N> {
    type Output = Self;
    #[inline(always)]
    #[allow(clippy::suspicious_arithmetic_impl)] // the product rule
    fn mul(self, o: Self) -> Self {
        Dual {
            v: self.v * o.v,
            d: std::array::from_fn(|i| self.d[i] * o.v + self.v * o.d[i]),
        }
    }
}

impl<const N: usize> Div for Dual<N> {
    type Output = Self;
    #[inline(always)]
    #[allow(clippy::suspicious_arithmetic_impl)] // the quotient rule
    fn div(self, o: Self) -> Self {
        let q = self.v / o.v;
        Dual {
            v: q,
            d: std::array::from_fn(|i| (self.d[i] - q * o.d[i]) / o.v),
        }
    }
}

impl<const N: usize> Neg for Dual<N> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        Dual {
            v: -self.v,
            d: self.d.map(|x| -x),
        }
    }
}

impl<const N: usize> Add<f32> for Dual<N> {
    type Output = Self;
    #[inline(always)]
    fn add(mut self, o: f32) -> Self {
        self.v += o;
        self
    }
}

impl<const N: usize> Sub<f32> for Dual<N> {
    type Output = Self;
    #[inline(always)]
    fn sub(mut self, o: f32) -> Self {
        self.v -= o;
        self
    }
}

impl<const N: usize> Mul<f32> for Dual<N> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, o: f32) -> Self {
        self.map(self.v * o, o)
    }
}

/// Two [`Dual`]s: a point or a vector in uv or texel space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Dual2 {
    pub(crate) x: Dual,
    pub(crate) y: Dual,
}

impl Dual2 {
    #[inline(always)]
    pub(crate) fn new(x: Dual, y: Dual) -> Dual2 {
        Dual2 { x, y }
    }

    #[inline(always)]
    pub(crate) fn scale(self, sx: f32, sy: f32) -> Dual2 {
        Dual2::new(self.x * sx, self.y * sy)
    }

    #[inline(always)]
    pub(crate) fn mul(self, s: Dual) -> Dual2 {
        Dual2::new(self.x * s, self.y * s)
    }

    #[inline(always)]
    pub(crate) fn add(self, o: Dual2) -> Dual2 {
        Dual2::new(self.x + o.x, self.y + o.y)
    }

    #[inline(always)]
    pub(crate) fn dot(self, o: Dual2) -> Dual {
        self.x * o.x + self.y * o.y
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each operation's derivative against a central difference in f64 of
    /// the same formula.
    #[test]
    fn operations_differentiate_as_their_formulas() {
        let f = |u: Dual, v: Dual| ((u * v + 1.5).sqrt() / (v - 3.0)) * 2.0 + u.log2();
        let g = |u: f64, v: f64| ((u * v + 1.5).sqrt() / (v - 3.0)) * 2.0 + u.log2();
        let (u0, v0) = (0.7f32, 1.3f32);
        let r = f(Dual::var(u0, Param::U), Dual::var(v0, Param::V));
        let h = 1e-6;
        let (u, v) = (f64::from(u0), f64::from(v0));
        let du = (g(u + h, v) - g(u - h, v)) / (2.0 * h);
        let dv = (g(u, v + h) - g(u, v - h)) / (2.0 * h);
        assert!((f64::from(r.v) - g(u, v)).abs() < 1e-5);
        assert!((f64::from(r.d[0]) - du).abs() < 1e-4 * du.abs().max(1.0));
        assert!((f64::from(r.d[1]) - dv).abs() < 1e-4 * dv.abs().max(1.0));
        assert!(r.d[2..].iter().all(|&d| d == 0.0));
    }
}
