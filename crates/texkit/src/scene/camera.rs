//! The pinhole camera. Conventions (exact; tests and benchmarks rely on
//! them): F = normalize(look_at - position), R = normalize(F x up),
//! U = R x F. Pixel (i, j), i to the right and j downward, has its centre at
//! (i + 0.5, j + 0.5); its ray direction is
//! F + (2 (i + 0.5) / W - 1) tan(fov_y / 2) (W / H) R + (1 - 2 (j + 0.5) / H) tan(fov_y / 2) U.
//! Row 0 is the top row of the output.

use glam::{DVec3, DVec4, Vec3};

use crate::error::{Error, Result};

/// A pinhole camera.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// Eye position.
    pub position: Vec3,
    /// A point the camera looks at.
    pub look_at: Vec3,
    /// The up direction (need not be perpendicular to the view).
    pub up: Vec3,
    /// Vertical field of view in degrees, in (0, 180).
    pub fov_y: f32,
}

/// A camera's frame and image mapping, ready to project points. Computed
/// in f64 so that projected positions of distant geometry stay exact to
/// well below a texel.
#[derive(Clone, Copy, Debug)]
pub struct View {
    /// Eye position.
    pub origin: DVec3,
    /// Forward unit vector F.
    pub forward: DVec3,
    /// Right unit vector R.
    pub right: DVec3,
    /// Up unit vector U.
    pub up: DVec3,
    /// tan(fov_y / 2).
    pub tan_half: f64,
    /// Width / height of the image.
    pub aspect: f64,
    /// Image size in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
}

impl Camera {
    /// A camera at `position` looking at `look_at`, up +y, a vertical field
    /// of view of 60 degrees (the scene file's defaults).
    #[must_use]
    pub fn new(position: Vec3, look_at: Vec3) -> Self {
        Camera {
            position,
            look_at,
            up: Vec3::Y,
            fov_y: 60.0,
        }
    }

    /// The camera's frame for a `width` x `height` image.
    pub fn view(&self, width: u32, height: u32) -> Result<View> {
        let finite = self.position.is_finite() && self.look_at.is_finite() && self.up.is_finite();
        if !finite || !self.fov_y.is_finite() {
            return Err(Error::invalid(
                "camera",
                "position, look_at, up and fov_y must be finite numbers",
            ));
        }
        if !(self.fov_y > 0.0 && self.fov_y < 180.0) {
            return Err(Error::invalid(
                "camera fov_y",
                format!("{} degrees; expected a value between 0 and 180", self.fov_y),
            ));
        }
        let forward = (self.look_at.as_dvec3() - self.position.as_dvec3()).normalize_or_zero();
        if forward == DVec3::ZERO {
            return Err(Error::invalid(
                "camera",
                "look_at is the camera position; it must be a different point",
            ));
        }
        let right = forward.cross(self.up.as_dvec3()).normalize_or_zero();
        if right == DVec3::ZERO || right.length_squared() < 1e-20 {
            return Err(Error::invalid(
                "camera up",
                "it is parallel to the view direction; choose an up vector across it",
            ));
        }
        if width == 0 || height == 0 {
            return Err(Error::invalid(
                "image size",
                format!("{width} x {height}; both sides must be at least 1"),
            ));
        }
        Ok(View {
            origin: self.position.as_dvec3(),
            forward,
            right,
            up: right.cross(forward),
            tan_half: (f64::from(self.fov_y).to_radians() / 2.0).tan(),
            aspect: f64::from(width) / f64::from(height),
            width,
            height,
        })
    }
}

impl View {
    /// The (unnormalised) direction of the ray through continuous pixel
    /// coordinates (x, y); pixel centres are at half-integers.
    #[must_use]
    pub fn ray(&self, x: f64, y: f64) -> DVec3 {
        let sx = 2.0 * x / f64::from(self.width) - 1.0;
        let sy = 1.0 - 2.0 * y / f64::from(self.height);
        self.forward
            + self.right * (sx * self.tan_half * self.aspect)
            + self.up * (sy * self.tan_half)
    }

    /// Homogeneous clip coordinates of a world point: (X, Y, 0, w) with w the
    /// distance along the view direction and X / w, Y / w in [-1, 1] on the
    /// image (Y up).
    #[must_use]
    pub fn clip(&self, p: Vec3) -> DVec4 {
        let d = p.as_dvec3() - self.origin;
        DVec4::new(
            d.dot(self.right) / (self.tan_half * self.aspect),
            d.dot(self.up) / self.tan_half,
            0.0,
            d.dot(self.forward),
        )
    }

    /// Continuous pixel coordinates (x right, y down) of clip coordinates.
    #[must_use]
    pub fn to_pixels(&self, c: DVec4) -> (f64, f64) {
        (
            (c.x / c.w + 1.0) * 0.5 * f64::from(self.width),
            (1.0 - c.y / c.w) * 0.5 * f64::from(self.height),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn projection_inverts_the_ray() {
        let cam = Camera {
            position: Vec3::new(1.0, 2.0, 3.0),
            look_at: Vec3::new(0.0, 0.5, -1.0),
            up: Vec3::Y,
            fov_y: 50.0,
        };
        let v = cam.view(320, 200).unwrap();
        for (x, y) in [(0.5, 0.5), (160.0, 100.0), (319.5, 12.25)] {
            let p = (v.origin + v.ray(x, y) * 7.0).as_vec3();
            let (px, py) = v.to_pixels(v.clip(p));
            assert!((px - x).abs() < 1e-3 && (py - y).abs() < 1e-3, "{px} {py}");
            assert!((v.clip(p).w - 7.0).abs() < 1e-4);
        }
        // Right is to the right: a point along +R lands right of centre.
        let (px, _) = v.to_pixels(v.clip((v.origin + v.forward + v.right * 0.1).as_vec3()));
        assert!(px > 160.0);
    }

    #[test]
    fn bad_cameras_are_errors() {
        let ok = Camera {
            position: Vec3::ZERO,
            look_at: Vec3::NEG_Z,
            up: Vec3::Y,
            fov_y: 60.0,
        };
        assert!(ok.view(10, 10).is_ok());
        assert!(Camera {
            look_at: Vec3::ZERO,
            ..ok
        }
        .view(10, 10)
        .is_err());
        assert!(Camera { up: Vec3::Z, ..ok }.view(10, 10).is_err());
        assert!(Camera { fov_y: 180.0, ..ok }.view(10, 10).is_err());
        assert!(Camera {
            fov_y: f32::NAN,
            ..ok
        }
        .view(10, 10)
        .is_err());
        assert!(ok.view(0, 10).is_err());
    }
}
