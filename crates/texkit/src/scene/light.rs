//! Lights: ambient, directional and point.

use glam::Vec3;

/// A light source. Colours are linear RGB radiance scales.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum Light {
    /// Light from everywhere: adds `color` x base colour.
    Ambient {
        /// Intensity.
        color: Vec3,
    },
    /// Parallel light travelling along `direction` (from the light into the scene).
    Directional {
        /// Direction of travel.
        direction: Vec3,
        /// Intensity.
        color: Vec3,
    },
    /// Light from a point, falling off with the square of the distance.
    Point {
        /// Position.
        position: Vec3,
        /// Intensity at distance 1.
        color: Vec3,
    },
}
