//! Geometric primitives: where a ray meets them, and what the surface is like there.
//!
//! One file per primitive. Each knows three things:
//! - `intersect`: the nearest `t` in `(t_min, t_max)` where a ray meets it. This is
//!   the renderer's hot path: `f32`, no allocation, everything it needs precomputed.
//! - `hit_geometry`: point, normals, texture coordinates and their derivatives at a
//!   hit; computed once per ray that hits, so it may take its time.
//! - `bounds`: the box the BVH in [`crate::accel`] sorts it by (`None`: unbounded).
//!
//! [`Shape`] dispatches over the primitives with a `match`, never a trait object.
//! Normals and texture coordinates follow Rayshade 4.0 (`sphere.c`, `triangle.c`,
//! `poly.c`, `plane.c`, `disc.c`, `box.c`); each file says where and why it differs.
//!
//! Rays' directions are unit length, so `t` is a distance.

mod axis_box;
mod blob;
mod csg;
mod cylinder;
mod disc;
mod gated;
mod group;
mod heightfield;
pub mod mesh;
mod moving;
mod plane;
mod polygon;
mod sphere;
mod torus;
mod transformed;
mod triangle;

use std::fmt;

pub use crate::math::Transform;
pub use axis_box::AxisBox;
pub use blob::Blob;
pub use csg::Csg;
pub use cylinder::Cone;
pub use disc::Disc;
pub use gated::{Gate, GatedShape, GridMember, PlacedGate};
pub use group::Group;
pub use heightfield::Heightfield;
pub use mesh::{Mesh, MeshData};
pub use moving::{MovingShape, MOTION_SEGMENTS};
pub use plane::Plane;
pub use polygon::Polygon;
pub use sphere::Sphere;
pub use torus::Torus;
pub use transformed::TransformedShape;
pub use triangle::Triangle;

use std::sync::Arc;

use crate::math::{Aabb, Ray, RayPacket, Vec2, Vec3, PACKET_LANES};
use crate::scene::description::{Metaball, ShapeDesc};

/// A render-ready primitive.
#[derive(Clone, Debug)]
pub enum Shape {
    Sphere(Sphere),
    Triangle(Triangle),
    Polygon(Polygon),
    Plane(Plane),
    Disc(Disc),
    Box(AxisBox),
    /// A shape whose transform could not be baked into it (see [`place`]).
    Transformed(Arc<TransformedShape>),
    /// A shape whose transform changes while the shutter is open.
    Moving(Arc<MovingShape>),
    /// Shapes with their own BVH and per-part materials (instances, CSG operands).
    Group(Arc<Group>),
    /// Union, intersection or difference of two shapes.
    Csg(Arc<Csg>),
    /// An unbounded shape only rays through some boxes can hit (a plane in
    /// a Rayshade list of bounded objects).
    Gated(Arc<GatedShape>),
    /// Open cylinders and cones (a cylinder is a cone with equal radii).
    Cone(Box<Cone>),
    Torus(Box<Torus>),
    /// Metaballs.
    Blob(Box<Blob>),
    /// A height field over the unit square (shared: its heights may be large).
    Heightfield(Arc<Heightfield>),
    /// An indexed triangle mesh with its own BVH.
    Mesh(Arc<Mesh>),
}

/// Which of two surfaces at the same distance Rayshade shows follows from
/// how each kind's test compares a hit with the nearest found so far, and
/// from the order of the tests: a list tests its unbounded objects (planes)
/// first, then the others from the last written to the first. Discs,
/// polygons, triangles and CSG objects take a hit at the same distance (the
/// one tested last wins), planes, boxes and the quadrics do not (the one tested first
/// stays). Measured on Rayshade 4.0.6, pairs of every kind at the top
/// level, in lists and instances, moved and turned alike: a disc, polygon or
/// triangle shows over a box or plane in either order, the first written of
/// two of them shows, a plane shows over a box.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum TieClass {
    /// Spheres, cylinders, cones, tori, metaballs, height fields: curved
    /// surfaces meet others in lines and points, where the nearer hit is
    /// the one to see, however small the difference.
    Curved,
    /// Boxes: the last written wins a tie among them.
    KeepsFirst,
    /// Planes: tested before the bounded objects, so they win ties against
    /// those that keep the first.
    Unbounded,
    /// Discs, polygons, triangles, CSG objects: win ties against the other
    /// kinds; the first written wins among them.
    TakesTies,
}

/// Where a ray meets a shape: the distance, and whatever the shape needs to
/// finish the job in [`Shape::hit_geometry`] without intersecting again.
///
/// `param` is shape-specific: the barycentric coordinates `(b1, b2)` of vertices 1
/// and 2 for a triangle; the face that was hit for a box (see [`AxisBox`]); unused
/// (zero) otherwise. An aggregate passes on the `param` of the primitive hit
/// inside it.
///
/// `path` says which part of each aggregate on the way down was hit, so that
/// [`Shape::hit_surface`] goes straight to it without searching again (see
/// [`HitPath`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShapeHit {
    pub t: f32,
    pub param: Vec2,
    pub path: HitPath,
}

impl ShapeHit {
    /// The hit of a primitive: nothing inside it to name.
    #[inline(always)]
    pub const fn new(t: f32, param: Vec2) -> ShapeHit {
        ShapeHit {
            t,
            param,
            path: HitPath::LEAF,
        }
    }
}

/// The parts hit in nested aggregates, outermost in the low bits: each group
/// (or CSG node) on the way up shifts the path left by the bits its part
/// numbers need and puts the part it hit below them; on the way down each takes
/// its own bits off the bottom. A 1 bit above the used bits marks where the
/// path ends, so a primitive's path is 1. A path that would not fit in 32 bits
/// becomes [`HitPath::LOST`], and the aggregates below then find their part by
/// searching near the hit instead (a nesting 31 binary levels deep, or a few
/// levels of groups of millions of parts).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct HitPath(u32);

impl HitPath {
    pub const LEAF: HitPath = HitPath(1);
    pub const LOST: HitPath = HitPath(0);

    /// This path with `part` (< 2^`bits`) of an enclosing aggregate added.
    #[inline]
    pub fn push(self, part: u32, bits: u32) -> HitPath {
        if self.0 == 0 || self.0.leading_zeros() <= bits {
            return HitPath::LOST;
        }
        HitPath((self.0 << bits) | part)
    }

    /// The part of the outermost aggregate (of `bits` bits) and the path below
    /// it; `None` for a lost path.
    #[inline]
    pub fn pop(self, bits: u32) -> Option<(u32, HitPath)> {
        if self.0 == 0 {
            return None;
        }
        let mask = (1u32 << bits) - 1;
        Some((self.0 & mask, HitPath(self.0 >> bits)))
    }
}

/// Bits that number `parts` parts (0 for one part).
pub(crate) fn part_bits(parts: usize) -> u32 {
    usize::BITS - parts.saturating_sub(1).leading_zeros()
}

/// The surface at a hit point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HitGeometry {
    pub point: Vec3,
    /// Unit. Spheres and boxes: outward. Triangles, polygons, discs and planes:
    /// the normal they were defined with (right-handed vertex order for triangles
    /// and polygons; for Phong triangles, turned to agree with the first vertex
    /// normal, as Rayshade does). Never flipped toward the ray.
    pub geometric_normal: Vec3,
    /// Unit. Interpolated vertex normals for Phong triangles, else the geometric normal.
    pub shading_normal: Vec3,
    /// Texture coordinates, as each primitive's documentation defines them.
    pub uv: Vec2,
    /// dP/du and dP/dv: true derivatives (not unit vectors), so texture footprints
    /// can be measured with them; non-zero wherever the parameterisation allows.
    pub dpdu: Vec3,
    pub dpdv: Vec3,
}

impl HitGeometry {
    /// A surface facing the ray at distance `t`, with no parameterisation:
    /// the answer for a hit whose part cannot be found again, so that shading
    /// goes on (such a hit is a rounding accident, not a user error).
    pub fn facing(ray: &Ray, t: f32) -> HitGeometry {
        HitGeometry {
            point: ray.at(t),
            geometric_normal: -ray.dir,
            shading_normal: -ray.dir,
            uv: Vec2::default(),
            dpdu: Vec3::ZERO,
            dpdv: Vec3::ZERO,
        }
    }
}

/// Why a shape description cannot become a shape.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GeometryError {
    NegativeRadius,
    ZeroRadius,
    /// Zero area, zero thickness, a zero normal, …; the text says which.
    Degenerate(&'static str),
    /// A coordinate is infinite or NaN (or so large that the shape's bounds are).
    NonFinite,
    /// An aggregate (list, CSG, instance) given where a primitive was expected:
    /// the builder places aggregates itself.
    NotPrimitive,
}

impl fmt::Display for GeometryError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            GeometryError::NegativeRadius => f.write_str("negative radius"),
            GeometryError::ZeroRadius => f.write_str("zero radius"),
            GeometryError::Degenerate(what) => f.write_str(what),
            GeometryError::NonFinite => f.write_str(
                "a coordinate or size is not a finite number, or too large to compute with",
            ),
            GeometryError::NotPrimitive => f.write_str("an aggregate is not a primitive"),
        }
    }
}

impl std::error::Error for GeometryError {}

impl Shape {
    /// Validates a description and precomputes what intersection needs.
    pub fn from_desc(desc: &ShapeDesc) -> Result<Shape, GeometryError> {
        Ok(match desc {
            ShapeDesc::Sphere { center, radius } => Shape::Sphere(Sphere::new(*center, *radius)?),
            ShapeDesc::Triangle {
                vertices,
                normals,
                uvs,
            } => Shape::Triangle(Triangle::new(*vertices, *normals, *uvs)?),
            ShapeDesc::Polygon { vertices } => Shape::Polygon(Polygon::new(vertices)?),
            ShapeDesc::Plane { point, normal } => Shape::Plane(Plane::new(*point, *normal)?),
            ShapeDesc::Disc {
                center,
                normal,
                radius,
            } => Shape::Disc(Disc::new(*center, *normal, *radius)?),
            ShapeDesc::Box { corner_a, corner_b } => {
                Shape::Box(AxisBox::new(*corner_a, *corner_b)?)
            }
            ShapeDesc::Cylinder {
                radius,
                bottom,
                top,
            } => Shape::Cone(Box::new(Cone::cylinder(*radius, *bottom, *top)?)),
            ShapeDesc::Cone {
                base_radius,
                base,
                apex_radius,
                apex,
            } => Shape::Cone(Box::new(Cone::new(
                *base_radius,
                *base,
                *apex_radius,
                *apex,
            )?)),
            ShapeDesc::Torus {
                swept_radius,
                tube_radius,
                center,
                up,
            } => Shape::Torus(Box::new(Torus::new(
                *swept_radius,
                *tube_radius,
                *center,
                *up,
            )?)),
            ShapeDesc::Blob {
                threshold,
                metaballs,
            } => Shape::Blob(Box::new(Blob::new(*threshold, metaballs)?)),
            // The builder loads height fields itself, to report why a file is
            // unusable; this path serves other callers.
            ShapeDesc::Heightfield { path } => {
                Shape::Heightfield(Arc::new(Heightfield::load(path).map_err(|_| {
                    GeometryError::Degenerate("height field file cannot be read")
                })?))
            }
            ShapeDesc::Mesh { .. }
            | ShapeDesc::TriangleList(_)
            | ShapeDesc::List { .. }
            | ShapeDesc::Csg { .. }
            | ShapeDesc::Instance { .. } => return Err(GeometryError::NotPrimitive),
        })
    }

    /// The nearest hit with `t_min < t < t_max`, if any.
    ///
    /// Always inlined into the traversal loops: the common primitives (spheres,
    /// planes, triangles) are tested in place, without a call that returns the
    /// hit through memory; everything else goes through one out-of-line call.
    #[inline(always)]
    pub fn intersect(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<ShapeHit> {
        match self {
            Shape::Sphere(s) => s.intersect(ray, t_min, t_max),
            Shape::Triangle(s) => s.intersect(ray, t_min, t_max),
            Shape::Plane(s) => s.intersect(ray, t_min, t_max),
            _ => self.intersect_other(ray, t_min, t_max),
        }
    }

    /// [`Shape::intersect`] for the rays of a packet (`rays` and `packet` the
    /// same four), for the lanes in `active` (bit `i` for lane `i`), lane `i`
    /// bounded by `t_max[i]`: the lanes hit, and their hits (the others'
    /// entries mean nothing). Each lane's hit is the one `intersect` finds for
    /// that ray: spheres, planes, discs and boxes test the four lanes at
    /// once (cylinders and cones too, when two or more lanes ask), the other
    /// shapes one lane after another.
    #[inline]
    pub fn intersect_packet(
        &self,
        rays: &[Ray; PACKET_LANES],
        packet: &RayPacket,
        t_min: f32,
        t_max: &[f32; PACKET_LANES],
        active: u32,
    ) -> (u32, [ShapeHit; PACKET_LANES]) {
        let primitive = |(mask, t): (u32, [f32; PACKET_LANES])| {
            (mask & active, t.map(|t| ShapeHit::new(t, Vec2::default())))
        };
        match self {
            Shape::Sphere(s) => primitive(s.intersect_packet(packet, t_min, t_max)),
            Shape::Plane(s) => primitive(s.intersect_packet(packet, t_min, t_max)),
            Shape::Disc(s) => primitive(s.intersect_packet(packet, t_min, t_max)),
            Shape::Box(s) => {
                let (mask, hits) = s.intersect_packet(packet, t_min, t_max);
                (mask & active, hits)
            }
            // A lone lane takes the single test: the packet's does four lanes' work.
            Shape::Cone(s) if active.count_ones() > 1 => {
                let (mask, hits) = s.intersect_packet(rays, packet, t_min, t_max);
                (mask & active, hits)
            }
            _ => self.intersect_lane_by_lane(rays, t_min, t_max, active),
        }
    }

    /// [`Shape::intersect_packet`] one lane at a time.
    #[inline(never)]
    fn intersect_lane_by_lane(
        &self,
        rays: &[Ray; PACKET_LANES],
        t_min: f32,
        t_max: &[f32; PACKET_LANES],
        active: u32,
    ) -> (u32, [ShapeHit; PACKET_LANES]) {
        let mut hits = [ShapeHit::new(0.0, Vec2::default()); PACKET_LANES];
        let mut mask = 0;
        let mut lanes = active;
        while lanes != 0 {
            let lane = lanes.trailing_zeros() as usize;
            lanes &= lanes - 1;
            if let Some(hit) = self.intersect(&rays[lane], t_min, t_max[lane]) {
                hits[lane] = hit;
                mask |= 1 << lane;
            }
        }
        (mask, hits)
    }

    /// [`Shape::intersect`] for the shapes not tested inline there.
    #[inline(never)]
    fn intersect_other(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<ShapeHit> {
        match self {
            Shape::Sphere(s) => s.intersect(ray, t_min, t_max),
            Shape::Triangle(s) => s.intersect(ray, t_min, t_max),
            Shape::Polygon(s) => s.intersect(ray, t_min, t_max),
            Shape::Plane(s) => s.intersect(ray, t_min, t_max),
            Shape::Disc(s) => s.intersect(ray, t_min, t_max),
            Shape::Box(s) => s.intersect(ray, t_min, t_max),
            Shape::Transformed(s) => s.intersect(ray, t_min, t_max),
            Shape::Moving(s) => s.intersect(ray, t_min, t_max),
            Shape::Group(s) => s.intersect(ray, t_min, t_max),
            Shape::Csg(s) => s.intersect(ray, t_min, t_max),
            Shape::Gated(s) => s.intersect(ray, t_min, t_max),
            Shape::Cone(s) => s.intersect(ray, t_min, t_max),
            Shape::Torus(s) => s.intersect(ray, t_min, t_max),
            Shape::Blob(s) => s.intersect(ray, t_min, t_max),
            Shape::Heightfield(s) => s.intersect(ray, t_min, t_max),
            Shape::Mesh(s) => s.intersect(ray, t_min, t_max),
        }
    }

    /// How the primitive hit takes a hit at the distance found so far, the
    /// way Rayshade's own test for that kind does (see [`TieClass`]): the
    /// primitive inside a transform, an animation or a group (found by the
    /// hit's path).
    pub fn tie_class(&self, hit: &ShapeHit) -> TieClass {
        match self {
            Shape::Disc(_)
            | Shape::Polygon(_)
            | Shape::Triangle(_)
            | Shape::Mesh(_)
            | Shape::Csg(_) => TieClass::TakesTies,
            Shape::Plane(_) => TieClass::Unbounded,
            Shape::Transformed(s) => s.shape().tie_class(hit),
            Shape::Moving(s) => s.shape().tie_class(hit),
            Shape::Gated(s) => s.shape().tie_class(hit),
            Shape::Group(s) => s.tie_class(hit),
            Shape::Box(_) => TieClass::KeepsFirst,
            Shape::Sphere(_)
            | Shape::Cone(_)
            | Shape::Torus(_)
            | Shape::Blob(_)
            | Shape::Heightfield(_) => TieClass::Curved,
        }
    }

    /// The surface at a hit that [`Shape::intersect`] returned for the same ray.
    pub fn hit_geometry(&self, ray: &Ray, hit: &ShapeHit) -> HitGeometry {
        self.hit_surface(ray, hit).0
    }

    /// [`Shape::hit_geometry`], and for aggregates (groups, CSG) the material of
    /// the part that was hit, as the builder numbered it; `None` for a primitive,
    /// whose material is the one the scene gave the shape.
    pub fn hit_surface(&self, ray: &Ray, hit: &ShapeHit) -> (HitGeometry, Option<u32>) {
        match self {
            Shape::Sphere(s) => (s.hit_geometry(ray, hit), None),
            Shape::Triangle(s) => (s.hit_geometry(ray, hit), None),
            Shape::Polygon(s) => (s.hit_geometry(ray, hit), None),
            Shape::Plane(s) => (s.hit_geometry(ray, hit), None),
            Shape::Disc(s) => (s.hit_geometry(ray, hit), None),
            Shape::Box(s) => (s.hit_geometry(ray, hit), None),
            Shape::Transformed(s) => s.hit_surface(ray, hit),
            Shape::Moving(s) => s.hit_surface(ray, hit),
            Shape::Group(s) => s.hit_surface(ray, hit),
            Shape::Csg(s) => s.hit_surface(ray, hit),
            Shape::Gated(s) => s.hit_surface(ray, hit),
            Shape::Cone(s) => (s.hit_geometry(ray, hit), None),
            Shape::Torus(s) => (s.hit_geometry(ray, hit), None),
            Shape::Blob(s) => (s.hit_geometry(ray, hit), None),
            Shape::Heightfield(s) => (s.hit_geometry(ray, hit), None),
            Shape::Mesh(s) => (s.hit_geometry(ray, hit), None),
        }
    }

    /// [`Shape::hit_surface`] for a hit untextured or textured by solid
    /// textures only: the point and normals are the same, but spheres,
    /// planes, cones and discs skip their (u, v) and dP/du, dP/dv
    /// (trigonometry that neither such textures nor the shading read), which
    /// are then zero. Other shapes answer in full.
    #[inline]
    pub fn hit_surface_untextured(&self, ray: &Ray, hit: &ShapeHit) -> (HitGeometry, Option<u32>) {
        match self {
            Shape::Sphere(s) => (s.hit_point_normal(ray, hit), None),
            Shape::Plane(s) => (s.hit_point_normal(ray, hit), None),
            Shape::Cone(s) => (s.hit_point_normal(ray, hit), None),
            Shape::Disc(s) => (s.hit_point_normal(ray, hit), None),
            // A box's (u, v) are constant already: its full geometry is cheap.
            Shape::Box(s) => (s.hit_geometry(ray, hit), None),
            _ => self.hit_surface(ray, hit),
        }
    }

    /// The point and the normal (geometric and shading alike) of a hit on a
    /// plain primitive — sphere, plane, box, cylinder or cone, disc — as
    /// [`Shape::hit_surface_untextured`] gives them; `None` for every other
    /// shape. Always inlined, so that an untextured hit's few values stay in
    /// registers.
    #[inline(always)]
    pub fn plain_point_normal(&self, ray: &Ray, hit: &ShapeHit) -> Option<(Vec3, Vec3)> {
        let geom = match self {
            Shape::Sphere(s) => s.hit_point_normal(ray, hit),
            Shape::Plane(s) => s.hit_point_normal(ray, hit),
            Shape::Cone(s) => s.hit_point_normal(ray, hit),
            Shape::Disc(s) => s.hit_point_normal(ray, hit),
            Shape::Box(s) => s.hit_geometry(ray, hit),
            _ => return None,
        };
        Some((geom.point, geom.geometric_normal))
    }

    /// The geometric normal and the part's material of [`Shape::hit_surface`],
    /// computed the same way but without the rest of the surface (point,
    /// shading normal, texture coordinates): all that a CSG walk needs to tell
    /// whether the ray enters an operand, and a shadow ray whether it may pass.
    #[inline]
    pub fn normal_and_material(&self, ray: &Ray, hit: &ShapeHit) -> (Vec3, Option<u32>) {
        let normal = match self {
            Shape::Sphere(s) => s.hit_point_normal(ray, hit).geometric_normal,
            Shape::Plane(s) => s.normal(),
            Shape::Disc(s) => s.normal(),
            Shape::Polygon(s) => s.normal(),
            Shape::Box(_) => AxisBox::normal(hit),
            Shape::Cone(s) => s.normal(ray, hit),
            Shape::Torus(s) => s.normal(ray, hit),
            Shape::Transformed(s) => return s.normal_and_material(ray, hit),
            Shape::Moving(s) => return s.normal_and_material(ray, hit),
            Shape::Group(s) => return s.normal_and_material(ray, hit),
            Shape::Csg(s) => return s.normal_and_material(ray, hit),
            Shape::Gated(s) => return s.normal_and_material(ray, hit),
            Shape::Triangle(_) | Shape::Mesh(_) | Shape::Blob(_) | Shape::Heightfield(_) => {
                self.hit_surface(ray, hit).0.geometric_normal
            }
        };
        (normal, None)
    }

    /// True if the shape bounds a volume a ray is inside of exactly when
    /// its next crossing leaves it: spheres, boxes, tori, blobs, and what
    /// CSG, groups and transforms make of them, and a group of a cone or
    /// cylinder capped by a disc facing out over each end (the closed "cone"
    /// real files write as a list: [`Group`]'s `is_capped_cone`). Other open
    /// surfaces (planes, discs, polygons, triangles, meshes, height fields,
    /// open cylinders and cones) and groups holding them are not, even where
    /// they close a volume together in some other way: this does not look.
    pub fn is_closed_solid(&self) -> bool {
        match self {
            Shape::Sphere(_) | Shape::Box(_) | Shape::Torus(_) | Shape::Blob(_) => true,
            Shape::Transformed(s) => s.shape().is_closed_solid(),
            Shape::Moving(s) => s.shape().is_closed_solid(),
            Shape::Gated(s) => s.shape().is_closed_solid(),
            Shape::Csg(s) => s.operands_closed(),
            Shape::Group(s) => s.parts_closed(),
            _ => false,
        }
    }

    /// A box containing every point the shape can be hit at; `None` if unbounded.
    pub fn bounds(&self) -> Option<Aabb> {
        match self {
            Shape::Sphere(s) => Some(s.bounds()),
            Shape::Triangle(s) => Some(s.bounds()),
            Shape::Polygon(s) => Some(s.bounds()),
            Shape::Plane(_) => None,
            Shape::Disc(s) => Some(s.bounds()),
            Shape::Box(s) => Some(s.bounds()),
            Shape::Transformed(s) => s.bounds(),
            Shape::Moving(s) => s.bounds(),
            Shape::Group(s) => s.bounds(),
            Shape::Csg(s) => s.bounds(),
            Shape::Gated(s) => s.bounds(),
            Shape::Cone(s) => Some(s.bounds()),
            Shape::Torus(s) => Some(s.bounds()),
            Shape::Blob(s) => Some(s.bounds()),
            Shape::Heightfield(s) => Some(s.bounds()),
            Shape::Mesh(s) => Some(s.bounds()),
        }
    }
}

/// A primitive description placed by a transform (object to world): the
/// transform is baked into the primitive where that is exact — triangles and
/// polygons (their vertices move), and shapes whose parameterisation only moves
/// with them (spheres, boxes, discs, cylinders, cones and tori under
/// translation and uniform scale, planes under translation) — and otherwise the shape is wrapped in a
/// [`TransformedShape`] that carries rays into its own space.
pub fn place(desc: &ShapeDesc, transform: &Transform) -> Result<Shape, GeometryError> {
    if transform.is_identity() {
        return Shape::from_desc(desc);
    }
    place_keeping_textures(desc, transform)
}

/// [`place`] for a primitive no texture is applied to: spheres, discs,
/// cylinders, cones and tori also take turns and mirrors into their
/// parameters (any transform that keeps angles), as their surfaces are the
/// same; only their texture coordinates' frames would differ from the
/// transformed ones, and nothing reads those.
pub fn place_untextured(desc: &ShapeDesc, transform: &Transform) -> Result<Shape, GeometryError> {
    if transform.is_identity() {
        return Shape::from_desc(desc);
    }
    match place_round_untextured(desc, transform) {
        Some(desc) => Shape::from_desc(&desc),
        None => place_keeping_textures(desc, transform),
    }
}

/// The description of a sphere, disc, cylinder, cone or torus moved by a
/// similarity `transform` (a turn, mirror, uniform scale and translation),
/// if it is one of those and `transform` is one.
fn place_round_untextured(desc: &ShapeDesc, transform: &Transform) -> Option<ShapeDesc> {
    let s = similarity_scale(transform)?;
    // A direction turned (and mirrored) as normals are: the linear part
    // over its scale is orthogonal, so this is its own inverse transpose.
    let turned = |n: Vec3| transform.apply_vector(n) / s;
    place_round(desc, s, |p| transform.apply_point(p), turned)
}

/// A sphere, disc, cylinder, cone or torus scaled by `s` and moved: its
/// points through `point`, its normal or axis direction through `turned`;
/// `None` for any other primitive.
fn place_round(
    desc: &ShapeDesc,
    s: f32,
    point: impl Fn(Vec3) -> Vec3,
    turned: impl Fn(Vec3) -> Vec3,
) -> Option<ShapeDesc> {
    Some(match desc {
        ShapeDesc::Sphere { center, radius } => ShapeDesc::Sphere {
            center: point(*center),
            radius: radius * s,
        },
        ShapeDesc::Disc {
            center,
            normal,
            radius,
        } => ShapeDesc::Disc {
            center: point(*center),
            normal: turned(*normal),
            radius: radius * s,
        },
        ShapeDesc::Cylinder {
            radius,
            bottom,
            top,
        } => ShapeDesc::Cylinder {
            radius: radius * s,
            bottom: point(*bottom),
            top: point(*top),
        },
        ShapeDesc::Cone {
            base_radius,
            base,
            apex_radius,
            apex,
        } => ShapeDesc::Cone {
            base_radius: base_radius * s,
            base: point(*base),
            apex_radius: apex_radius * s,
            apex: point(*apex),
        },
        ShapeDesc::Torus {
            swept_radius,
            tube_radius,
            center,
            up,
        } => ShapeDesc::Torus {
            swept_radius: swept_radius * s,
            tube_radius: tube_radius * s,
            center: point(*center),
            up: turned(*up),
        },
        _ => return None,
    })
}

/// `Some(s)` if `transform`'s linear part is `s` times an orthogonal matrix
/// (to rounding: its rows are orthogonal and of length `s`, to a few parts
/// in 10⁶, as a product of written rotations is).
fn similarity_scale(transform: &Transform) -> Option<f32> {
    let [a, b, c] = transform.rows;
    let lengths_sq = [a.length_squared(), b.length_squared(), c.length_squared()];
    let s_sq = lengths_sq[0];
    if !(s_sq.is_finite() && s_sq > 0.0) {
        return None;
    }
    let tolerance = 4e-6 * s_sq;
    let equal = lengths_sq.iter().all(|l| (l - s_sq).abs() <= tolerance);
    let orthogonal = [a.dot(b), b.dot(c), c.dot(a)]
        .iter()
        .all(|d| d.abs() <= tolerance);
    (equal && orthogonal).then(|| s_sq.sqrt())
}

/// [`place`] where textures may apply: only transforms that keep each
/// primitive's texture frame are baked.
fn place_keeping_textures(desc: &ShapeDesc, transform: &Transform) -> Result<Shape, GeometryError> {
    let inverse = transform.inverse().ok_or(GeometryError::Degenerate(
        "singular transform (a scale of zero?)",
    ))?;
    let point = |p: Vec3| transform.apply_point(p);
    let normal = |n: Vec3| inverse.apply_transpose(n);
    // A mirroring transform reverses vertex order; swapping two vertices keeps
    // the geometric normal equal to the transformed normal.
    let mirrored = transform.determinant() < 0.0;
    let baked = match desc {
        ShapeDesc::Triangle {
            vertices,
            normals,
            uvs,
        } => {
            let mut vertices = vertices.map(point);
            let mut normals = normals.map(|ns| ns.map(normal));
            let mut uvs = *uvs;
            if mirrored {
                vertices.swap(1, 2);
                if let Some(ns) = normals.as_mut() {
                    ns.swap(1, 2);
                }
                if let Some(uvs) = uvs.as_mut() {
                    uvs.swap(1, 2);
                }
            }
            Some(ShapeDesc::Triangle {
                vertices,
                normals,
                uvs,
            })
        }
        // Moved vertices, or for a warped one Rayshade's own-space outline.
        ShapeDesc::Polygon { vertices } => {
            return Ok(Shape::Polygon(Polygon::placed(vertices, transform)?));
        }
        ShapeDesc::Box { corner_a, corner_b } => {
            transform.uniform_scale().map(|_| ShapeDesc::Box {
                corner_a: point(*corner_a),
                corner_b: point(*corner_b),
            })
        }
        // A translation and a uniform scale keep their texture frames, which
        // follow the centre and the axis; directions stay as they are.
        ShapeDesc::Sphere { .. }
        | ShapeDesc::Disc { .. }
        | ShapeDesc::Cylinder { .. }
        | ShapeDesc::Cone { .. }
        | ShapeDesc::Torus { .. } => transform
            .uniform_scale()
            .and_then(|s| place_round(desc, s, point, |n| n)),
        ShapeDesc::Plane { point: p, normal } if transform.is_translation() => {
            Some(ShapeDesc::Plane {
                point: point(*p),
                normal: *normal,
            })
        }
        // Moved, not wrapped: a wrapper would carry each ray back to where
        // the shape was written, which is far from the scene's origin for a
        // scene placed far away (see the builder's `world_origin`).
        ShapeDesc::Blob {
            threshold,
            metaballs,
        } if transform.is_translation() => Some(ShapeDesc::Blob {
            threshold: *threshold,
            metaballs: metaballs
                .iter()
                .map(|ball| Metaball {
                    center: point(ball.center),
                    ..*ball
                })
                .collect(),
        }),
        _ => None,
    };
    match baked {
        // Rayshade measures a disc's `u` from the origin of its own space.
        Some(desc) => Ok(match Shape::from_desc(&desc)? {
            Shape::Disc(disc) => Shape::Disc(disc.with_space_origin(point(Vec3::ZERO))),
            shape => shape,
        }),
        None => wrap(Shape::from_desc(desc)?, transform),
    }
}

/// `shape` seen through `transform` (object to world), unless that is the identity.
pub fn wrap(shape: Shape, transform: &Transform) -> Result<Shape, GeometryError> {
    if transform.is_identity() {
        return Ok(shape);
    }
    let placed = TransformedShape::new(shape, *transform).ok_or(GeometryError::Degenerate(
        "singular transform (a scale of zero?)",
    ))?;
    if let Some(b) = placed.bounds() {
        check_bounds(b)?;
    }
    Ok(Shape::Transformed(Arc::new(placed)))
}

/// Rejects NaN and infinite coordinates.
fn check_finite(v: Vec3) -> Result<(), GeometryError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(GeometryError::NonFinite)
    }
}

fn check_radius(radius: f32) -> Result<(), GeometryError> {
    if radius.is_nan() || radius.is_infinite() {
        Err(GeometryError::NonFinite)
    } else if radius < 0.0 {
        Err(GeometryError::NegativeRadius)
    } else if radius == 0.0 {
        Err(GeometryError::ZeroRadius)
    } else {
        Ok(())
    }
}

/// r² must neither overflow nor underflow to zero.
fn check_radius_squared(radius_sq: f32) -> Result<(), GeometryError> {
    if !radius_sq.is_finite() {
        Err(GeometryError::NonFinite)
    } else if radius_sq == 0.0 {
        Err(GeometryError::ZeroRadius)
    } else {
        Ok(())
    }
}

/// Bounds must be finite for the BVH's surface areas to mean anything.
fn check_bounds(b: Aabb) -> Result<Aabb, GeometryError> {
    if b.min.is_finite() && b.max.is_finite() {
        Ok(b)
    } else {
        Err(GeometryError::NonFinite)
    }
}

/// Grows a box computed with rounding (centre ± radius) by a few ulps, so that it
/// surely contains every point the shape's own intersection test can report.
fn pad_bounds(b: Aabb) -> Aabb {
    let scale = b.min.abs().max(b.max.abs()).max_component();
    let pad = Vec3::splat(scale * 4.0 * f32::EPSILON);
    Aabb {
        min: b.min - pad,
        max: b.max + pad,
    }
}

/// The offset `d` of the plane `n·p = d` through `point`, in double precision so that
/// a plane far from its defining point (a huge ground triangle's vertex at 1e4) is
/// still accurate where rays actually meet it.
fn plane_offset(normal: Vec3, point: Vec3) -> f32 {
    (normal.x as f64 * point.x as f64
        + normal.y as f64 * point.y as f64
        + normal.z as f64 * point.z as f64) as f32
}

/// Moves a point computed as `origin + t * dir` onto the plane `n·p = d` (unit `n`):
/// removes the rounding error of `t` along the normal, which is what self-shadowing
/// offsets care about.
#[inline]
fn project_onto_plane(p: Vec3, normal: Vec3, d: f32) -> Vec3 {
    p - normal * (normal.dot(p) - d)
}

/// Rayshade's `VecCoordSys`: two unit axes `u`, `v` with `u × v = n` (unit `n`),
/// `u` horizontal (perpendicular to z) when it can be. Planes and discs measure
/// their texture coordinates along these.
fn rayshade_coord_sys(n: Vec3) -> (Vec3, Vec3) {
    let u = Vec3::new(-n.y, n.x, 0.0)
        .try_normalize()
        .or_else(|| Vec3::new(n.z, 0.0, -n.x).try_normalize())
        .unwrap_or(Vec3::X);
    let v = n.cross(u).normalize();
    (u, v)
}

/// The images of x and y under Rayshade's `CoordSysTransform` (cylinders,
/// cones, tori): the rotation that takes z to the unit `up`, by acos(up.z)
/// about (up.y, −up.x, 0), or about x when `up` is within Rayshade's EPSILON
/// of ±z (`RotationMatrix`'s right-handed rotation by −acos(up.z), rows 0 and
/// 1). Their `u` turns from the first toward the second; the two with `up`
/// are right-handed.
pub(crate) fn rayshade_axis_frame(up: Vec3) -> (Vec3, Vec3) {
    let (x, y, z) = (up.x as f64, up.y as f64, up.z as f64);
    let (n1, n2) = if 1.0 - z.abs() < 1e-5 {
        (1.0, 0.0)
    } else {
        let w = (x * x + y * y).sqrt();
        (y / w, -x / w)
    };
    let cos = z.clamp(-1.0, 1.0);
    let sin = -(1.0 - cos * cos).sqrt();
    let first = Vec3::new(
        (n1 * n1 + (1.0 - n1 * n1) * cos) as f32,
        (n1 * n2 * (1.0 - cos)) as f32,
        (-n2 * sin) as f32,
    );
    let second = Vec3::new(
        (n1 * n2 * (1.0 - cos)) as f32,
        (n2 * n2 + (1.0 - n2 * n2) * cos) as f32,
        (n1 * sin) as f32,
    );
    (first.normalize(), second.normalize())
}

/// `atan2(y, x) / 2π` in `[0, 1)`: the fraction of a turn from the +x axis toward +y.
fn turn_fraction(y: f32, x: f32) -> f32 {
    let u = y.atan2(x) * (0.5 / std::f32::consts::PI);
    // `+ 0.0` turns -0.0 into 0.0.
    if u < 0.0 {
        u + 1.0
    } else {
        u + 0.0
    }
}

#[cfg(test)]
pub(crate) mod test_util {
    use super::*;

    pub fn ray(origin: [f32; 3], dir: [f32; 3]) -> Ray {
        Ray::new(
            Vec3::new(origin[0], origin[1], origin[2]),
            Vec3::new(dir[0], dir[1], dir[2]).normalize(),
        )
    }

    pub fn v(x: f32, y: f32, z: f32) -> Vec3 {
        Vec3::new(x, y, z)
    }

    pub fn assert_close(a: f32, b: f32, tol: f32) {
        assert!((a - b).abs() <= tol, "{a} vs {b} (tolerance {tol})");
    }

    pub fn assert_vec_close(a: Vec3, b: Vec3, tol: f32) {
        assert!((a - b).length() <= tol, "{a:?} vs {b:?} (tolerance {tol})");
    }

    /// dP/du and dP/dv checked against finite differences of `point_at(u, v)`.
    pub fn assert_derivatives(
        geometry: &HitGeometry,
        point_at: impl Fn(f32, f32) -> Vec3,
        tol: f32,
    ) {
        let h = 1e-3;
        let (u, v) = (geometry.uv.x, geometry.uv.y);
        let du = (point_at(u + h, v) - point_at(u - h, v)) / (2.0 * h);
        let dv = (point_at(u, v + h) - point_at(u, v - h)) / (2.0 * h);
        assert_vec_close(geometry.dpdu, du, tol);
        assert_vec_close(geometry.dpdv, dv, tol);
    }
}

#[cfg(test)]
mod tests {
    use super::test_util::*;
    use super::*;

    /// Point `i` of `n` spread evenly over the unit sphere (a Fibonacci
    /// spiral: the golden angle around, equal steps in z).
    fn sphere_point(i: usize, n: usize) -> Vec3 {
        let a = i as f32 * 2.399_963;
        let z = 1.0 - 2.0 * (i as f32 + 0.5) / n as f32;
        let ring = (1.0 - z * z).sqrt();
        v(a.cos() * ring, a.sin() * ring, z)
    }

    #[test]
    fn from_desc_builds_each_kind_and_dispatches() {
        let descs = [
            ShapeDesc::Sphere {
                center: v(0.0, 0.0, 0.0),
                radius: 1.0,
            },
            ShapeDesc::Triangle {
                vertices: [v(-1.0, -1.0, 0.0), v(1.0, -1.0, 0.0), v(0.0, 1.0, 0.0)],
                normals: None,
                uvs: None,
            },
            ShapeDesc::Polygon {
                vertices: vec![
                    v(-1.0, -1.0, 0.0),
                    v(1.0, -1.0, 0.0),
                    v(1.0, 1.0, 0.0),
                    v(-1.0, 1.0, 0.0),
                ],
            },
            ShapeDesc::Plane {
                point: v(0.0, 0.0, 0.0),
                normal: v(0.0, 0.0, 2.0),
            },
            ShapeDesc::Disc {
                center: v(0.0, 0.0, 0.0),
                normal: v(0.0, 0.0, 1.0),
                radius: 1.0,
            },
            ShapeDesc::Box {
                corner_a: v(-1.0, -1.0, -1.0),
                corner_b: v(1.0, 1.0, 0.0),
            },
        ];
        // Every shape above has a surface at z = 0 over the origin, facing +z.
        let down = ray([0.1, 0.2, 5.0], [0.0, 0.0, -1.0]);
        for desc in &descs {
            let shape = Shape::from_desc(desc).unwrap();
            let hit = shape.intersect(&down, 0.0, f32::INFINITY).unwrap();
            let expected_t = if matches!(desc, ShapeDesc::Sphere { .. }) {
                5.0 - (1.0f32 - 0.05).sqrt()
            } else {
                5.0
            };
            assert_close(hit.t, expected_t, 1e-5);
            let g = shape.hit_geometry(&down, &hit);
            assert!(g.geometric_normal.z > 0.0, "{desc:?}");
            assert_close(g.geometric_normal.length(), 1.0, 1e-5);
            assert_eq!(shape.bounds().is_none(), matches!(shape, Shape::Plane(_)));
        }
    }

    #[test]
    fn degenerate_descriptions_are_rejected() {
        let cases = [
            (
                ShapeDesc::Sphere {
                    center: Vec3::ZERO,
                    radius: -1.0,
                },
                GeometryError::NegativeRadius,
            ),
            (
                ShapeDesc::Disc {
                    center: Vec3::ZERO,
                    normal: Vec3::Z,
                    radius: 0.0,
                },
                GeometryError::ZeroRadius,
            ),
            (
                ShapeDesc::Sphere {
                    center: v(f32::NAN, 0.0, 0.0),
                    radius: 1.0,
                },
                GeometryError::NonFinite,
            ),
        ];
        for (desc, err) in cases {
            assert_eq!(Shape::from_desc(&desc).unwrap_err(), err);
        }
        let flat_triangle = ShapeDesc::Triangle {
            vertices: [v(0.0, 0.0, 0.0), v(1.0, 1.0, 1.0), v(2.0, 2.0, 2.0)],
            normals: None,
            uvs: None,
        };
        assert!(matches!(
            Shape::from_desc(&flat_triangle),
            Err(GeometryError::Degenerate(_))
        ));
    }

    #[test]
    fn error_messages_are_short_phrases() {
        assert_eq!(GeometryError::NegativeRadius.to_string(), "negative radius");
        assert_eq!(GeometryError::ZeroRadius.to_string(), "zero radius");
        assert_eq!(
            GeometryError::Degenerate("zero-area triangle").to_string(),
            "zero-area triangle"
        );
    }

    #[test]
    fn coord_sys_is_right_handed_and_matches_rayshade_for_z() {
        let (u, v) = rayshade_coord_sys(Vec3::Z);
        assert_vec_close(u, Vec3::X, 1e-6);
        assert_vec_close(v, Vec3::Y, 1e-6);
        for n in [
            Vec3::new(1.0, 2.0, 3.0).normalize(),
            -Vec3::Z,
            Vec3::X,
            Vec3::new(0.0, -1.0, 0.0),
        ] {
            let (u, v) = rayshade_coord_sys(n);
            assert_vec_close(u.cross(v), n, 1e-5);
            assert_close(u.dot(n), 0.0, 1e-6);
        }
    }

    #[test]
    fn axis_frame_is_rayshades_coord_sys_transform() {
        // Worked by hand from CoordSysTransform and RotationMatrix (row-vector
        // matrices: x's image is row 0): along +z the identity; along -z a
        // half turn about x, so x stays and y flips; along +x the rotation by
        // -90° about -y, which takes x to -z and keeps y.
        for (up, first, second) in [
            (Vec3::Z, Vec3::X, Vec3::Y),
            (-Vec3::Z, Vec3::X, -Vec3::Y),
            (Vec3::X, -Vec3::Z, Vec3::Y),
            (Vec3::Y, Vec3::X, -Vec3::Z),
        ] {
            let (a, b) = rayshade_axis_frame(up);
            assert_vec_close(a, first, 1e-6);
            assert_vec_close(b, second, 1e-6);
        }
        for up in [
            Vec3::new(1.0, 2.0, 3.0).normalize(),
            Vec3::new(-0.3, 0.1, -0.9).normalize(),
            Vec3::new(1e-6, 0.0, 1.0).normalize(),
        ] {
            let (a, b) = rayshade_axis_frame(up);
            assert_vec_close(a.cross(b), up, 1e-5);
            assert_close(a.dot(b), 0.0, 1e-6);
        }
    }

    #[test]
    fn turn_fraction_covers_unit_interval() {
        assert_eq!(turn_fraction(0.0, 1.0), 0.0);
        assert_eq!(turn_fraction(-0.0, 1.0).to_bits(), 0.0f32.to_bits());
        assert_close(turn_fraction(1.0, 0.0), 0.25, 1e-6);
        assert_close(turn_fraction(0.0, -1.0), 0.5, 1e-6);
        assert_close(turn_fraction(-1.0, 0.0), 0.75, 1e-6);
    }

    #[test]
    fn shape_is_compact() {
        // The BVH streams shapes through the cache; keep the enum to one line.
        assert!(
            std::mem::size_of::<Shape>() <= 64,
            "{}",
            std::mem::size_of::<Shape>()
        );
    }

    #[test]
    fn untextured_round_primitives_take_turns_into_their_parameters() {
        // Turned, mirrored, scaled and moved: baked into the primitive, the
        // same surface the transform wrapper carries rays to (distances and
        // normals to rounding); stretched, still wrapped.
        let descs = [
            ShapeDesc::Sphere {
                center: v(0.2, 0.1, 0.0),
                radius: 0.9,
            },
            ShapeDesc::Disc {
                center: v(0.0, 0.0, 0.3),
                normal: v(0.2, 0.3, 1.0),
                radius: 1.2,
            },
            ShapeDesc::Cone {
                base_radius: 0.8,
                base: v(0.0, 0.0, -1.0),
                apex_radius: 0.2,
                apex: v(0.1, 0.2, 1.0),
            },
            ShapeDesc::Torus {
                swept_radius: 1.0,
                tube_radius: 0.3,
                center: v(0.1, 0.0, 0.2),
                up: v(0.3, 1.0, 0.5),
            },
        ];
        let similar = Transform::rotate(v(1.0, 2.0, 0.5), 70.0)
            .unwrap()
            .then(&Transform::scale(v(-1.5, 1.5, 1.5)))
            .then(&Transform::translate(v(0.3, -0.2, 0.4)));
        let stretched = Transform::rotate(Vec3::X, 30.0)
            .unwrap()
            .then(&Transform::scale(v(1.0, 2.0, 1.0)));
        let mut hits = 0;
        for desc in &descs {
            let baked = place_untextured(desc, &similar).unwrap();
            assert!(!matches!(baked, Shape::Transformed(_)), "{desc:?}");
            assert!(matches!(
                place_untextured(desc, &stretched).unwrap(),
                Shape::Transformed(_)
            ));
            assert!(matches!(
                place(desc, &similar).unwrap(),
                Shape::Transformed(_)
            ));
            let wrapped = wrap(Shape::from_desc(desc).unwrap(), &similar).unwrap();
            for i in 0..300 {
                let origin = sphere_point(i, 300) * 7.0;
                let target = v((i % 7) as f32 * 0.3 - 0.9, (i % 5) as f32 * 0.3 - 0.6, 0.4);
                let r = Ray::new(origin, (target - origin).normalize());
                let (x, y) = (
                    baked.intersect(&r, 0.0, f32::INFINITY),
                    wrapped.intersect(&r, 0.0, f32::INFINITY),
                );
                assert_eq!(x.is_some(), y.is_some(), "{desc:?}, ray {i}");
                if let (Some(x), Some(y)) = (x, y) {
                    assert_close(x.t, y.t, 1e-4);
                    let (nx, ny) = (
                        baked.normal_and_material(&r, &x).0,
                        wrapped.normal_and_material(&r, &y).0,
                    );
                    assert_vec_close(nx, ny, 1e-3);
                    hits += 1;
                }
            }
        }
        assert!(hits > 300, "{hits} hits");
    }

    #[test]
    fn normal_and_material_agree_with_hit_surface() {
        // The cheap query must give exactly the full one's geometric normal and
        // material, for every primitive it answers itself and through groups,
        // transforms and a difference (whose subtracted normal is flipped).
        let cone = Shape::Cone(Box::new(
            Cone::new(1.0, v(0.0, 0.0, -1.0), 0.3, v(0.2, 0.1, 1.0)).unwrap(),
        ));
        let torus = Shape::Torus(Box::new(
            Torus::new(1.0, 0.3, v(0.1, 0.0, 0.2), v(0.3, 1.0, 0.5)).unwrap(),
        ));
        let disc = Shape::Disc(Disc::new(v(0.0, 0.0, 0.5), v(0.2, 0.3, 1.0), 1.5).unwrap());
        let cube = Shape::Box(AxisBox::new(v(-0.8, -0.7, -0.6), v(0.9, 0.8, 0.7)).unwrap());
        let sphere = Shape::Sphere(Sphere::new(v(0.3, 0.0, 0.0), 1.1).unwrap());
        let group = Shape::Group(Arc::new(Group::new(
            vec![cone.clone(), disc.clone(), torus.clone()],
            vec![3, 4, 5],
        )));
        let turned = Transform::rotate(v(1.0, 2.0, 0.5), 40.0)
            .unwrap()
            .then(&Transform::scale(v(1.0, 2.0, 0.7)));
        let transformed = wrap(group.clone(), &turned).unwrap();
        let difference = Shape::Csg(Arc::new(Csg::new(
            crate::scene::description::CsgOperation::Difference,
            (cube.clone(), 6),
            (transformed.clone(), 7),
        )));
        let shapes = [
            cone,
            torus,
            disc,
            cube,
            sphere,
            group,
            transformed,
            difference,
        ];
        let mut hits = 0;
        for (k, shape) in shapes.iter().enumerate() {
            for i in 0..400 {
                // Rays from a sphere of origins towards points near the middle.
                let origin = sphere_point(i, 400) * 6.0;
                let target = v((i % 7) as f32 * 0.2 - 0.6, (i % 5) as f32 * 0.2 - 0.4, 0.1);
                let r = Ray::new(origin, (target - origin).normalize());
                let mut t_min = 0.0;
                // Every crossing along the ray, as a CSG walk sees them.
                while let Some(hit) = shape.intersect(&r, t_min, f32::INFINITY) {
                    let (geometry, material) = shape.hit_surface(&r, &hit);
                    let (normal, cheap_material) = shape.normal_and_material(&r, &hit);
                    assert_eq!(normal, geometry.geometric_normal, "shape {k}, ray {i}");
                    assert_eq!(cheap_material, material, "shape {k}, ray {i}");
                    hits += 1;
                    t_min = hit.t + 1e-4;
                }
            }
        }
        assert!(hits > 2000, "{hits} hits");
    }
}
