//! Forward-mode derivatives for the direction <-> texture-coordinate
//! mappings: a value with its derivatives along the screen's x and y. Each
//! mapping is written once over [`Dual`], so a lookup's uv derivatives are
//! the exact chain rule of the mapping applied to the direction's
//! derivatives, not differences of neighbouring lookups.

use std::ops::{Add, Div, Mul, Neg, Sub};

use glam::{Vec2, Vec3};

/// A value and its derivatives along x and y.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Dual {
    pub v: f32,
    pub dx: f32,
    pub dy: f32,
}

impl Dual {
    #[inline]
    pub(crate) const fn constant(v: f32) -> Self {
        Dual {
            v,
            dx: 0.0,
            dy: 0.0,
        }
    }

    #[inline]
    fn chain(self, v: f32, dv: f32) -> Self {
        Dual {
            v,
            dx: dv * self.dx,
            dy: dv * self.dy,
        }
    }

    #[inline]
    pub(crate) fn sqrt(self) -> Self {
        let r = self.v.sqrt();
        self.chain(r, if r > 0.0 { 0.5 / r } else { 0.0 })
    }

    /// acos, its derivative -1 / sqrt(1 - v^2) kept finite at the poles.
    #[inline]
    pub(crate) fn acos(self) -> Self {
        let v = self.v.clamp(-1.0, 1.0);
        let s = (1.0 - v * v).sqrt().max(1e-12);
        self.chain(v.acos(), -1.0 / s)
    }

    /// atan2(self, x).
    #[inline]
    pub(crate) fn atan2(self, x: Dual) -> Self {
        let y = self;
        let r2 = (x.v * x.v + y.v * y.v).max(1e-30);
        Dual {
            v: y.v.atan2(x.v),
            dx: (x.v * y.dx - y.v * x.dx) / r2,
            dy: (x.v * y.dy - y.v * x.dy) / r2,
        }
    }

    #[inline]
    pub(crate) fn scale(self, k: f32) -> Self {
        Dual {
            v: self.v * k,
            dx: self.dx * k,
            dy: self.dy * k,
        }
    }

    #[inline]
    pub(crate) fn offset(self, k: f32) -> Self {
        Dual {
            v: self.v + k,
            ..self
        }
    }
}

impl Add for Dual {
    type Output = Dual;
    #[inline]
    fn add(self, o: Dual) -> Dual {
        Dual {
            v: self.v + o.v,
            dx: self.dx + o.dx,
            dy: self.dy + o.dy,
        }
    }
}

impl Sub for Dual {
    type Output = Dual;
    #[inline]
    fn sub(self, o: Dual) -> Dual {
        self + -o
    }
}

impl Neg for Dual {
    type Output = Dual;
    #[inline]
    fn neg(self) -> Dual {
        self.scale(-1.0)
    }
}

impl Mul for Dual {
    type Output = Dual;
    #[inline]
    fn mul(self, o: Dual) -> Dual {
        Dual {
            v: self.v * o.v,
            dx: self.dx * o.v + self.v * o.dx,
            dy: self.dy * o.v + self.v * o.dy,
        }
    }
}

impl Div for Dual {
    type Output = Dual;
    #[inline]
    fn div(self, o: Dual) -> Dual {
        let inv = 1.0 / o.v;
        Dual {
            v: self.v * inv,
            dx: (self.dx - self.v * inv * o.dx) * inv,
            dy: (self.dy - self.v * inv * o.dy) * inv,
        }
    }
}

/// A direction with its screen derivatives, as three duals.
pub(crate) type Dir = [Dual; 3];

/// The unit direction of `d` with the derivatives of the normalisation.
#[inline]
pub(crate) fn normalized(d: Vec3, dx: Vec3, dy: Vec3) -> Dir {
    let len = d.length();
    let n = d / len;
    // d(d / |d|) = (dd - n (n . dd)) / |d|
    let px = (dx - n * n.dot(dx)) / len;
    let py = (dy - n * n.dot(dy)) / len;
    [
        Dual {
            v: n.x,
            dx: px.x,
            dy: py.x,
        },
        Dual {
            v: n.y,
            dx: px.y,
            dy: py.y,
        },
        Dual {
            v: n.z,
            dx: px.z,
            dy: py.z,
        },
    ]
}

/// A texture coordinate pair's value and derivatives as (uv, duv/dx, duv/dy).
#[inline]
pub(crate) fn split(u: Dual, v: Dual) -> (Vec2, Vec2, Vec2) {
    (
        Vec2::new(u.v, v.v),
        Vec2::new(u.dx, v.dx),
        Vec2::new(u.dy, v.dy),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Central differences of f along x, for checking the chain rule.
    fn numeric(f: impl Fn(f32) -> f32, x: f32) -> f32 {
        let h = 1e-3;
        (f(x + h) - f(x - h)) / (2.0 * h)
    }

    #[test]
    fn derivatives_match_differences() {
        let x = |v: f32| Dual {
            v,
            dx: 1.0,
            dy: 0.0,
        };
        let c = Dual::constant;
        let at = 0.37;
        type Case<'a> = (&'a dyn Fn(Dual) -> Dual, &'a dyn Fn(f32) -> f32);
        let cases: [Case; 5] = [
            (&|a| a.sqrt(), &|a: f32| a.sqrt()),
            (&|a| a.acos(), &|a: f32| a.acos()),
            (&|a| a.atan2(c(-0.4)), &|a: f32| a.atan2(-0.4)),
            (&|a| c(0.8).atan2(a), &|a: f32| 0.8f32.atan2(a)),
            (&|a| (a * a + c(1.0)) / (a - c(2.0)), &|a: f32| {
                (a * a + 1.0) / (a - 2.0)
            }),
        ];
        for (dual, plain) in cases {
            let d = dual(x(at));
            assert!((d.v - plain(at)).abs() < 1e-6);
            assert!(
                (d.dx - numeric(plain, at)).abs() < 1e-3,
                "{} vs {}",
                d.dx,
                numeric(plain, at)
            );
            assert_eq!(d.dy, 0.0);
        }
    }
}
