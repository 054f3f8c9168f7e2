//! A scene: camera, textures, materials, objects and lights, as built in
//! code or read from a TOML scene file ([`file`]).

pub mod camera;
pub mod channel;
pub mod file;
pub mod light;
pub mod material;

use glam::{Mat4, Vec3};

pub use camera::{Camera, View};
pub use channel::{Channel, Component, Source, UvTransform, VolumeFilter, VolumeSource};
pub use light::Light;
pub use material::{AlphaMode, Lighting, Material, Reflect};

use crate::color::Rgba;
use crate::envmap::EnvironmentMap;
use crate::geometry::Mesh;
use crate::raster::Interp;
use crate::texture::Texture2D;

/// Output settings.
#[derive(Clone, Debug, PartialEq)]
pub struct Output {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Linear RGB where no surface is hit.
    pub background: Vec3,
    /// N: each pixel is the box average of N x N stratified sub-pixel samples.
    pub spp: u32,
    /// Attribute interpolation.
    pub interp: Interp,
    /// Skip triangles that face away from the camera.
    pub cull_back_faces: bool,
    /// An environment (index into [`Scene::environments`]) seen where no
    /// surface is hit, instead of `background`.
    pub environment: Option<usize>,
    /// Cast a shadow ray to each directional and point light.
    pub shadows: bool,
    /// Transparent fragments kept a sub-pixel (the A-buffer's bound): the
    /// nearest this many in front of the nearest opaque surface are
    /// composited, farther ones are dropped.
    pub transparency_layers: u32,
}

impl Default for Output {
    fn default() -> Self {
        Output {
            width: 512,
            height: 512,
            background: Vec3::ZERO,
            spp: 1,
            interp: Interp::Perspective,
            cull_back_faces: false,
            environment: None,
            shadows: false,
            transparency_layers: 16,
        }
    }
}

/// An object: a world-space mesh and its material.
#[derive(Clone, Debug)]
pub struct Object {
    /// The mesh, already transformed to world space.
    pub mesh: Mesh,
    /// Index into [`Scene::materials`].
    pub material: usize,
    /// Object-to-world transform the mesh was placed with (solid textures
    /// are evaluated in object space).
    pub transform: Mat4,
}

/// Everything a render needs.
#[derive(Clone, Debug)]
pub struct Scene {
    /// Output settings.
    pub output: Output,
    /// The camera.
    pub camera: Camera,
    /// Textures, referred to by index from materials.
    pub textures: Vec<Texture2D>,
    /// Materials, referred to by index from objects.
    pub materials: Vec<Material>,
    /// The objects.
    pub objects: Vec<Object>,
    /// The lights.
    pub lights: Vec<Light>,
    /// Environment maps, referred to by index from materials and the output.
    pub environments: Vec<EnvironmentMap>,
    /// Horizon maps, referred to by index from materials' detail.
    pub horizon_maps: Vec<crate::surface::HorizonMap>,
    /// Raster solid textures, referred to by index from channels.
    pub volumes: Vec<crate::texture::volume::Texture3D>,
}

impl Scene {
    /// A scene with one camera and nothing in it.
    #[must_use]
    pub fn new(camera: Camera, output: Output) -> Self {
        Scene {
            output,
            camera,
            textures: Vec::new(),
            materials: Vec::new(),
            objects: Vec::new(),
            lights: Vec::new(),
            environments: Vec::new(),
            horizon_maps: Vec::new(),
            volumes: Vec::new(),
        }
    }

    /// Adds a texture and returns its index.
    pub fn add_texture(&mut self, t: Texture2D) -> usize {
        self.textures.push(t);
        self.textures.len() - 1
    }

    /// Adds a material and returns its index.
    pub fn add_material(&mut self, m: Material) -> usize {
        self.materials.push(m);
        self.materials.len() - 1
    }

    /// Adds an environment map and returns its index.
    pub fn add_environment(&mut self, e: EnvironmentMap) -> usize {
        self.environments.push(e);
        self.environments.len() - 1
    }

    /// Adds an object (world-space mesh, object space = world space) with a
    /// material index.
    pub fn add_object(&mut self, mesh: Mesh, material: usize) {
        self.add_placed_object(mesh, material, Mat4::IDENTITY);
    }

    /// Adds an object whose world-space mesh was placed by `transform`.
    pub fn add_placed_object(&mut self, mesh: Mesh, material: usize, transform: Mat4) {
        self.objects.push(Object {
            mesh,
            material,
            transform,
        });
    }
}

/// The linear colour of a background vector with alpha 1.
pub(crate) fn opaque(c: Vec3) -> Rgba {
    Rgba::new(c.x, c.y, c.z, 1.0)
}
