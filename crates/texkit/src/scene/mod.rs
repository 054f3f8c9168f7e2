//! A scene: camera, textures, materials, objects and lights, as built in
//! code or read from a TOML scene file ([`mod@file`]).

pub mod camera;
pub mod file;
pub mod light;

use glam::{Mat4, Vec3};

pub use camera::{Camera, View};
pub use light::Light;

use crate::color::Rgba;
use crate::envmap::{EnvironmentMap, Generate};
use crate::geometry::Mesh;
use crate::material::Material;
use crate::raster::{Derivatives, Interp};
use crate::texture::{CacheOptions, FilterOptions, Texture2D, TextureSystem};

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
    /// The screen derivatives texture lookups take: each pixel's exact
    /// ones, or one pair a 2 x 2 quad as GPUs take them.
    pub derivatives: Derivatives,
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
    /// The budget and policies of the scene's tile cache
    /// ([`Scene::texture_cache`]), which serves its tiled textures.
    pub texture_cache: CacheOptions,
}

impl Default for Output {
    fn default() -> Self {
        Output {
            width: 512,
            height: 512,
            background: Vec3::ZERO,
            spp: 1,
            interp: Interp::Perspective,
            derivatives: Derivatives::Exact,
            cull_back_faces: false,
            environment: None,
            shadows: false,
            transparency_layers: 16,
            texture_cache: CacheOptions::default(),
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

/// An environment map a scene asks for that waits for
/// `render::bake_environments`: loading a scene only parses it.
#[derive(Clone, Debug)]
pub enum PendingEnvironment {
    /// A map read from its file, waiting behind a map to be made so that
    /// every map keeps its index.
    Loaded(EnvironmentMap),
    /// A map to make from the scene: it sees the environments before it.
    Generate {
        /// The scene file's name for it, for errors.
        name: String,
        /// What to make.
        generate: Generate,
        /// The filter to read it with (the map's default when `None`).
        filter: Option<FilterOptions>,
    },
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
    /// Environment maps still to be made from the scene, in index order
    /// after `environments` (`render::bake_environments` makes them;
    /// rendering refuses a scene that still has some).
    pub pending_environments: Vec<PendingEnvironment>,
    /// Horizon maps, referred to by index from materials' detail.
    pub horizon_maps: Vec<crate::surface::HorizonMap>,
    /// Raster solid textures, referred to by index from channels.
    pub volumes: Vec<crate::texture::volume::Texture3D>,
    /// The tile cache the scene's tiled textures are read through (made
    /// with `output.texture_cache`; clones of the scene share it).
    pub texture_cache: TextureSystem,
}

impl Scene {
    /// A scene with one camera and nothing in it.
    #[must_use]
    pub fn new(camera: Camera, output: Output) -> Self {
        Scene {
            camera,
            textures: Vec::new(),
            materials: Vec::new(),
            objects: Vec::new(),
            lights: Vec::new(),
            environments: Vec::new(),
            pending_environments: Vec::new(),
            horizon_maps: Vec::new(),
            volumes: Vec::new(),
            // An invalid budget (which `Scene::load` refuses) keeps the defaults.
            texture_cache: TextureSystem::new(output.texture_cache).unwrap_or_default(),
            output,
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

    /// Adds an environment map and returns its index (after any pending
    /// ones, which keep their indices).
    pub fn add_environment(&mut self, e: EnvironmentMap) -> usize {
        let index = self.environment_count();
        if self.pending_environments.is_empty() {
            self.environments.push(e);
        } else {
            self.pending_environments
                .push(PendingEnvironment::Loaded(e));
        }
        index
    }

    /// Environments made and pending: the range of valid indices.
    #[must_use]
    pub fn environment_count(&self) -> usize {
        self.environments.len() + self.pending_environments.len()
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
