//! Triangles: flat, Phong-shaded (vertex normals) and textured (`triangleuv`).
//!
//! Intersection is watertight: Woop, Benthin & Wald, "Watertight Ray/Triangle
//! Intersection", JCGT 2(1), 2013 (pbrt-v4 §6.5.3 describes the same test). Each call
//! turns the ray into a shear that maps its direction onto its dominant axis; the
//! vertices, translated by the ray origin and sheared, become 2D points, the ray
//! becomes the 2D origin, and three 2D edge functions decide inside or outside. Two
//! triangles sharing an edge compute bit-identical sheared vertices and exactly
//! negated edge functions for it, and an edge function that rounds to zero is
//! recomputed exactly in double precision; so every sign is exact for the rounded 2D
//! points, and a ray that crosses a closed mesh through an edge or a vertex meets at
//! least one of the triangles around it.
//!
//! `t` is not read off the sheared coordinates (translating a vertex 1e4 away by the
//! ray origin in f32 loses 1e-3 of absolute precision, which would put hits on a
//! tilted ground triangle off its plane by more than the renderer's self-intersection
//! offset). It is the distance to the vertices' plane, computed in double precision
//! from the f32 vertices, with a bound on its rounding error: a hit is reported only
//! when that whole error interval lies in `(t_min, t_max)`. So a huge ground triangle
//! (vertices at ±1e4) is as accurate near the origin as a small one, and the double
//! precision work is only done for rays that pass the 2D test.
//!
//! Conventions:
//! - Edges and vertices belong to the triangle (a zero edge function is inside), so
//!   a ray crossing a shared edge hits both neighbours; the closest-hit search keeps
//!   one.
//! - A ray lying in the triangle's plane (for example along an edge) misses: it has
//!   no single point of intersection.
//! - `ShapeHit::param` = `(b1, b2)`, the weights of vertices 1 and 2.
//! - Geometric normal: `(v1 - v0) × (v2 - v0)`, normalised; for a Phong triangle it
//!   is turned around if it points away from the first vertex normal (Rayshade trusts
//!   the vertex normals over the vertex order). Shading normal: the normalised
//!   barycentric blend of the (normalised) vertex normals.
//! - `uv`: with `triangleuv` coordinates, their barycentric blend; otherwise
//!   Rayshade's `TriangleUV` mapping `u = b1 / (b0 + b1)`, `v = b2`, which spreads the
//!   triangle over the unit square with vertex 2 along `v = 1` (`u` is 0 there).

use std::sync::Arc;

use super::{check_finite, project_onto_plane, GeometryError, HitGeometry, ShapeHit};
use crate::math::{Aabb, Ray, Vec2, Vec3};

#[derive(Clone, Debug)]
pub struct Triangle {
    /// All that `intersect` reads: 36 bytes, 48 with the pointer below, so a `Shape`
    /// stays within one 64-byte cache line.
    vertices: [[f32; 3]; 3],
    /// What only `hit_geometry` needs, out of the way of the cache lines the BVH
    /// streams through. Shared, so the BVH's reordered copy is cheap.
    attributes: Arc<TriangleAttributes>,
}

#[derive(Debug)]
pub(super) struct TriangleAttributes {
    /// The plane `normal·p = plane_offset`: the unit normal, oriented as documented
    /// above, and the offset, both computed in double precision.
    normal: Vec3,
    plane_offset: f32,
    /// Unit vertex normals of a Phong triangle.
    vertex_normals: Option<[Vec3; 3]>,
    uvs: Option<[Vec2; 3]>,
    /// dP/du and dP/dv of the `triangleuv` mapping (constant over the triangle);
    /// `None` when the (u, v) triangle is degenerate.
    uv_derivatives: Option<(Vec3, Vec3)>,
}

type DVec = [f64; 3];

fn to_dvec(v: Vec3) -> DVec {
    [v.x as f64, v.y as f64, v.z as f64]
}

#[inline(always)]
fn array_to_dvec(v: [f32; 3]) -> DVec {
    [v[0] as f64, v[1] as f64, v[2] as f64]
}

fn array_to_vec3(v: [f32; 3]) -> Vec3 {
    Vec3::new(v[0], v[1], v[2])
}

fn to_vec3(v: DVec) -> Vec3 {
    Vec3::new(v[0] as f32, v[1] as f32, v[2] as f32)
}

#[inline(always)]
fn sub(a: DVec, b: DVec) -> DVec {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

#[inline(always)]
fn dot(a: DVec, b: DVec) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

#[inline(always)]
fn cross(a: DVec, b: DVec) -> DVec {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// `|a_y b_z| + |a_z b_y|`, …: a component-wise bound on `a × b` that its rounding
/// errors are proportional to.
#[inline(always)]
fn cross_magnitude(a: DVec, b: DVec) -> DVec {
    [
        (a[1] * b[2]).abs() + (a[2] * b[1]).abs(),
        (a[2] * b[0]).abs() + (a[0] * b[2]).abs(),
        (a[0] * b[1]).abs() + (a[1] * b[0]).abs(),
    ]
}

#[inline(always)]
fn abs(a: DVec) -> DVec {
    [a[0].abs(), a[1].abs(), a[2].abs()]
}

fn scale(a: DVec, s: f64) -> DVec {
    [a[0] * s, a[1] * s, a[2] * s]
}

/// Relative rounding error bound of [`Triangle::plane_distance`]'s two dot products:
/// γ₁₀ = 10u / (1 − 10u) with u = 2⁻⁵³ (Higham's notation, as in pbrt-v4 §6.8.1).
/// The edges and the origin offset carry one rounding each, a cross product component
/// four, a dot product of it with a rounded vector three more (so γ₈); two more
/// cover the rounding of the bounds themselves.
const PLANE_ROUNDING: f64 = 10.0 * (f64::EPSILON / 2.0) / (1.0 - 10.0 * (f64::EPSILON / 2.0));

/// The ray as a shear (Woop et al. 2013, §3): the axis along which the direction is
/// largest, `kz`, becomes depth and the other two, `kx` and `ky`, the image plane. A
/// point `q` relative to the origin maps to `(q[kx] - sx q[kz], q[ky] - sy q[kz])`,
/// which sends the ray's direction to (0, 0). (Woop also swaps `kx` and `ky` to keep
/// the winding; triangles here are two-sided, so the sign does not matter.)
pub(super) struct RayShear {
    origin: [f32; 3],
    kx: usize,
    ky: usize,
    kz: usize,
    sx: f32,
    sy: f32,
}

impl RayShear {
    #[inline(always)]
    pub(super) fn new(ray: &Ray) -> RayShear {
        let size = ray.dir.abs();
        let (kx, ky, kz) = if size.x >= size.y && size.x >= size.z {
            (1, 2, 0)
        } else if size.y >= size.z {
            (2, 0, 1)
        } else {
            (0, 1, 2)
        };
        let dir = [ray.dir.x, ray.dir.y, ray.dir.z];
        let inv_depth = 1.0 / dir[kz];
        RayShear {
            origin: [ray.origin.x, ray.origin.y, ray.origin.z],
            kx,
            ky,
            kz,
            sx: dir[kx] * inv_depth,
            sy: dir[ky] * inv_depth,
        }
    }

    /// The vertex in the sheared image plane. The same vertex gives the same bits in
    /// every triangle that shares it: this is what makes the test watertight.
    #[inline(always)]
    fn project(&self, vertex: [f32; 3]) -> [f32; 2] {
        let q = [
            vertex[0] - self.origin[0],
            vertex[1] - self.origin[1],
            vertex[2] - self.origin[2],
        ];
        [
            q[self.kx] - self.sx * q[self.kz],
            q[self.ky] - self.sy * q[self.kz],
        ]
    }
}

/// Twice the signed area of the 2D triangle (origin, p, q): the unnormalised
/// barycentric weight, at the origin, of the triangle's third vertex. Swapping `p` and
/// `q` negates it exactly (Rust never fuses the multiply and subtract), so the two
/// triangles of a shared edge agree on which side of it the ray passes.
#[inline(always)]
fn edge_function(p: [f32; 2], q: [f32; 2]) -> f32 {
    p[0] * q[1] - p[1] * q[0]
}

/// [`edge_function`] without rounding: products of two f32 are exact in f64, and the
/// difference of two f64 is zero only when they are equal, so its sign is exact.
fn exact_edge_function(p: [f32; 2], q: [f32; 2]) -> f64 {
    p[0] as f64 * q[1] as f64 - p[1] as f64 * q[0] as f64
}

/// Whether the weights have opposite strict signs: the origin is outside. Zeros go
/// with either sign (edges and vertices are inside).
#[inline(always)]
fn mixed_signs<T: PartialOrd + Default>(weights: [T; 3]) -> bool {
    let zero = T::default();
    weights.iter().any(|w| *w < zero) && weights.iter().any(|w| *w > zero)
}

impl TriangleAttributes {
    /// Validates a triangle (finite, not degenerate, non-zero vertex normals)
    /// and computes what its hit geometry needs.
    pub(super) fn new(
        vertices: [Vec3; 3],
        normals: Option<[Vec3; 3]>,
        uvs: Option<[Vec2; 3]>,
    ) -> Result<TriangleAttributes, GeometryError> {
        for v in vertices {
            check_finite(v)?;
        }
        let vertex_normals = match normals {
            None => None,
            Some(ns) => {
                let mut unit = [Vec3::ZERO; 3];
                for (u, n) in unit.iter_mut().zip(ns) {
                    check_finite(n)?;
                    *u = n
                        .try_normalize()
                        .ok_or(GeometryError::Degenerate("zero vertex normal"))?;
                }
                Some(unit)
            }
        };
        if let Some(uvs) = uvs {
            if uvs.iter().any(|uv| !uv.x.is_finite() || !uv.y.is_finite()) {
                return Err(GeometryError::NonFinite);
            }
        }

        let [p0, p1, p2] = vertices.map(to_dvec);
        let e1 = sub(p1, p0);
        let e2 = sub(p2, p0);
        let n = cross(e1, e2);
        let n_len_sq = dot(n, n);
        let longest_edge_sq = dot(e1, e1)
            .max(dot(e2, e2))
            .max(dot(sub(p2, p1), sub(p2, p1)));
        // Twice the area against the longest edge squared: the sine of the flattest
        // angle, roughly. Only (numerically) collinear vertices fall below this.
        if n_len_sq.sqrt() <= 1e-9 * longest_edge_sq {
            return Err(GeometryError::Degenerate("zero-area triangle"));
        }
        let mut unit_normal = scale(n, 1.0 / n_len_sq.sqrt());
        if let Some(ns) = vertex_normals {
            if dot(to_dvec(ns[0]), unit_normal) < 0.0 {
                unit_normal = scale(unit_normal, -1.0);
            }
        }
        let normal = to_vec3(unit_normal);
        let plane_offset = dot(unit_normal, p0) as f32;
        if !(normal.is_finite() && plane_offset.is_finite()) {
            return Err(GeometryError::NonFinite);
        }
        Ok(TriangleAttributes {
            normal,
            plane_offset,
            vertex_normals,
            uvs,
            uv_derivatives: uvs.and_then(|uvs| uv_derivatives(vertices, uvs)),
        })
    }
}

impl Triangle {
    /// `normals`: Phong vertex normals (any length but zero). `uvs`: `triangleuv`
    /// texture coordinates.
    pub fn new(
        vertices: [Vec3; 3],
        normals: Option<[Vec3; 3]>,
        uvs: Option<[Vec2; 3]>,
    ) -> Result<Triangle, GeometryError> {
        Ok(Triangle {
            vertices: vertices.map(|v| [v.x, v.y, v.z]),
            attributes: Arc::new(TriangleAttributes::new(vertices, normals, uvs)?),
        })
    }

    pub fn vertices(&self) -> [Vec3; 3] {
        self.vertices.map(array_to_vec3)
    }

    #[inline]
    pub fn intersect(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<ShapeHit> {
        intersect_vertices(&self.vertices, &RayShear::new(ray), ray, t_min, t_max)
    }

    pub fn hit_geometry(&self, ray: &Ray, hit: &ShapeHit) -> HitGeometry {
        vertices_hit_geometry(&self.vertices, &self.attributes, ray, hit)
    }

    pub fn bounds(&self) -> Aabb {
        let [a, b, c] = self.vertices();
        Aabb::new(a, b).grow(c)
    }
}

/// The watertight test of a triangle given by its vertices, for a ray already
/// turned into `shear`: what [`Triangle::intersect`] does, and what a mesh does
/// with its shared vertices (one shear for all the triangles a ray meets).
#[inline(always)]
pub(super) fn intersect_vertices(
    vertices: &[[f32; 3]; 3],
    shear: &RayShear,
    ray: &Ray,
    t_min: f32,
    t_max: f32,
) -> Option<ShapeHit> {
    let [a, b, c] = vertices.map(|v| shear.project(v));
    let weights = [
        edge_function(b, c),
        edge_function(c, a),
        edge_function(a, b),
    ];
    let (b1, b2) = if weights.iter().all(|w| *w != 0.0) {
        if mixed_signs(weights) {
            return None;
        }
        // All of one strict sign, so the sum is not zero.
        let inv_det = 1.0 / (weights[0] + weights[1] + weights[2]);
        (weights[1] * inv_det, weights[2] * inv_det)
    } else {
        // A zero may be rounding (or underflow) of a tiny weight of either sign:
        // decide exactly (Woop et al. §3.3).
        let weights = [
            exact_edge_function(b, c),
            exact_edge_function(c, a),
            exact_edge_function(a, b),
        ];
        if mixed_signs(weights) {
            return None;
        }
        let det = weights[0] + weights[1] + weights[2];
        if det == 0.0 {
            // Seen edge on: the ray lies in the plane, or the triangle has no area
            // in the image plane.
            return None;
        }
        ((weights[1] / det) as f32, (weights[2] / det) as f32)
    };
    let t = plane_distance(vertices, ray, t_min, t_max)?;
    Some(ShapeHit::new(t, Vec2::new(b1, b2)))
}

/// Triangles' vertices four to a packet, lane by lane, in the order the caller
/// gives them (a mesh: its BVH's leaf order, with gaps so that each leaf
/// lies in one packet, see [`crate::accel::Leaves::Packets`]). A leaf's
/// triangles then sit in one packet of 144 bytes, read without going through
/// vertex indices, and the watertight test's 2D part runs on them at once.
///
/// The four-lane test is a filter in front of [`intersect_vertices`]: it drops
/// a triangle only where the scalar test returns at its first exit (three
/// non-zero edge functions of mixed signs, computed by the same operations in
/// the same order, so with the same bits), and every other triangle goes
/// through [`intersect_vertices`] itself. So the hits are those of the scalar
/// test, bit for bit.
#[derive(Debug, Default)]
pub(super) struct TrianglePackets {
    packets: Vec<Packet>,
}

/// `rows[3 * vertex + axis][lane]`.
#[derive(Clone, Copy, Debug, Default)]
#[repr(C, align(16))]
struct Packet {
    rows: [[f32; 4]; 9],
}

impl TrianglePackets {
    /// The packets of these triangles' vertices; `None`, a lane no range
    /// will name (left zero).
    pub(super) fn new(
        triangles: impl ExactSizeIterator<Item = Option<[[f32; 3]; 3]>>,
    ) -> TrianglePackets {
        let len = triangles.len();
        let mut packets = vec![Packet::default(); len.div_ceil(4)];
        for (k, vertices) in triangles.enumerate() {
            let Some(vertices) = vertices else { continue };
            let packet = &mut packets[k / 4];
            for (vertex, position) in vertices.iter().enumerate() {
                for (axis, &coordinate) in position.iter().enumerate() {
                    packet.rows[3 * vertex + axis][k % 4] = coordinate;
                }
            }
        }
        crate::accel::advise_huge_pages(&packets);
        TrianglePackets { packets }
    }

    /// The bytes the packets take.
    pub(super) fn memory(&self) -> usize {
        self.packets.capacity() * std::mem::size_of::<Packet>()
    }

    /// Triangle `k`'s vertices.
    #[inline(always)]
    pub(super) fn vertices(&self, k: usize) -> [[f32; 3]; 3] {
        let rows = &self.packets[k / 4].rows;
        let lane = k % 4;
        std::array::from_fn(|vertex| std::array::from_fn(|axis| rows[3 * vertex + axis][lane]))
    }

    /// The packet that holds triangles `range` (one to four that lie in one
    /// packet, a mesh's leaf), and their lanes in it.
    #[inline(always)]
    fn packet_of(&self, range: std::ops::Range<usize>) -> (&Packet, u32) {
        debug_assert!((1..=4).contains(&range.len()) && range.start / 4 == (range.end - 1) / 4);
        let lanes = ((1u32 << range.len()) - 1) << (range.start % 4);
        (&self.packets[range.start / 4], lanes & 0b1111)
    }

    /// Asks the CPU to start loading the packet of triangles `range` (as
    /// for [`TrianglePackets::closest`]).
    #[inline(always)]
    pub(super) fn prefetch(&self, range: std::ops::Range<usize>) {
        #[cfg(target_arch = "x86_64")]
        if let Some(packet) = self.packets.get(range.start / 4) {
            let start = packet as *const Packet as usize;
            let end = start + std::mem::size_of::<Packet>();
            // The packet's cache lines (two or three).
            let mut line = start & !63;
            while line < end {
                // SAFETY: a prefetch is a hint; it reads nothing the program
                // sees, and the lines lie within the packets.
                unsafe {
                    use std::arch::x86_64::*;
                    _mm_prefetch::<_MM_HINT_T0>(line as *const i8);
                }
                line += 64;
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        let _ = range;
    }

    /// The nearest hit with `t_min < t < closest` among triangles `range` (one
    /// to four in one packet: a mesh's leaf), and which: the first of
    /// equals, as testing them one by one in order.
    #[inline(always)]
    pub(super) fn closest(
        &self,
        range: std::ops::Range<usize>,
        shear: &RayShear,
        ray: &Ray,
        t_min: f32,
        mut closest: f32,
    ) -> Option<(usize, ShapeHit)> {
        let mut best = None;
        self.for_each_candidate(range, shear, |k| {
            let vertices = self.vertices(k);
            if let Some(hit) = intersect_vertices(&vertices, shear, ray, t_min, closest) {
                closest = hit.t;
                best = Some((k, hit));
            }
            false
        });
        best
    }

    /// Whether some triangle of `range` (as for [`TrianglePackets::closest`])
    /// is hit with `t_min < t < t_max`.
    #[inline(always)]
    pub(super) fn any(
        &self,
        range: std::ops::Range<usize>,
        shear: &RayShear,
        ray: &Ray,
        t_min: f32,
        t_max: f32,
    ) -> bool {
        self.for_each_candidate(range, shear, |k| {
            intersect_vertices(&self.vertices(k), shear, ray, t_min, t_max).is_some()
        })
    }

    /// Calls `visit(k)` in order for each triangle `k` of `range` (as for
    /// [`TrianglePackets::closest`]) that the four-lane filter keeps, until
    /// `visit` returns true; returns whether it did. One packet is loaded
    /// and filtered, and the lanes outside `range` (other leaves' triangles,
    /// gaps) are dropped with those the filter drops.
    #[inline(always)]
    fn for_each_candidate(
        &self,
        range: std::ops::Range<usize>,
        shear: &RayShear,
        mut visit: impl FnMut(usize) -> bool,
    ) -> bool {
        let first = range.start & !3;
        let (packet, lanes) = self.packet_of(range);
        let mut kept = shear.not_separated(packet) & lanes;
        while kept != 0 {
            let lane = kept.trailing_zeros() as usize;
            kept &= kept - 1;
            if visit(first + lane) {
                return true;
            }
        }
        false
    }
}

impl RayShear {
    /// Bit `lane` clear where [`intersect_vertices`] surely misses that
    /// lane's triangle: its three edge functions are non-zero and of mixed
    /// signs. Lane for lane what [`RayShear::project`] and [`edge_function`]
    /// compute.
    #[inline(always)]
    fn not_separated(&self, packet: &Packet) -> u32 {
        #[cfg(target_arch = "x86_64")]
        {
            // SAFETY: SSE2 is part of x86_64; the loads read whole rows of
            // the packet, which is aligned to 16 bytes.
            unsafe { self.not_separated_sse(packet) }
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            self.not_separated_portable(packet)
        }
    }

    /// [`RayShear::not_separated`] in plain Rust.
    #[cfg_attr(target_arch = "x86_64", allow(dead_code))]
    #[inline(always)]
    fn not_separated_portable(&self, packet: &Packet) -> u32 {
        let mut kept = 0;
        for lane in 0..4 {
            let vertex = |v: usize| std::array::from_fn(|axis| packet.rows[3 * v + axis][lane]);
            let [a, b, c] = [0, 1, 2].map(|v| self.project(vertex(v)));
            let weights = [
                edge_function(b, c),
                edge_function(c, a),
                edge_function(a, b),
            ];
            let separated = weights.iter().all(|w| *w != 0.0) && mixed_signs(weights);
            kept |= (!separated as u32) << lane;
        }
        kept
    }

    /// [`RayShear::not_separated_portable`] in SSE instructions, operation
    /// for operation (IEEE single precision, nothing fused), so with the same
    /// bits.
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    unsafe fn not_separated_sse(&self, packet: &Packet) -> u32 {
        use std::arch::x86_64::*;
        let rows = &packet.rows;
        let origin = self.origin.map(|o| _mm_set1_ps(o));
        let (sx, sy) = (_mm_set1_ps(self.sx), _mm_set1_ps(self.sy));
        let project = |v: usize| {
            let q =
                |axis: usize| _mm_sub_ps(_mm_load_ps(rows[3 * v + axis].as_ptr()), origin[axis]);
            let depth = q(self.kz);
            (
                _mm_sub_ps(q(self.kx), _mm_mul_ps(sx, depth)),
                _mm_sub_ps(q(self.ky), _mm_mul_ps(sy, depth)),
            )
        };
        let (a, b, c) = (project(0), project(1), project(2));
        let edge = |p: (__m128, __m128), q: (__m128, __m128)| {
            _mm_sub_ps(_mm_mul_ps(p.0, q.1), _mm_mul_ps(p.1, q.0))
        };
        let weights = [edge(b, c), edge(c, a), edge(a, b)];
        let zero = _mm_setzero_ps();
        let negative = weights.map(|w| _mm_cmplt_ps(w, zero));
        let positive = weights.map(|w| _mm_cmpgt_ps(w, zero));
        let is_zero = weights.map(|w| _mm_cmpeq_ps(w, zero));
        let any = |m: [__m128; 3]| _mm_or_ps(_mm_or_ps(m[0], m[1]), m[2]);
        let separated = _mm_andnot_ps(any(is_zero), _mm_and_ps(any(negative), any(positive)));
        !(_mm_movemask_ps(separated) as u32) & 0b1111
    }
}

/// The distance along the ray to the vertices' plane, if it surely lies in
/// `(t_min, t_max)`. Computed in double precision from the f32 vertices, so its
/// error is some 1e-16 of the triangle's size over the cosine of the incidence;
/// the bound below makes the range test conservative all the same, and rejects
/// rays parallel to the plane within rounding (they lie in it: no single hit).
#[inline]
fn plane_distance(vertices: &[[f32; 3]; 3], ray: &Ray, t_min: f32, t_max: f32) -> Option<f32> {
    let [p0, p1, p2] = vertices.map(array_to_dvec);
    let (e1, e2) = (sub(p1, p0), sub(p2, p0));
    let normal = cross(e1, e2);
    let normal_magnitude = cross_magnitude(e1, e2);
    let dir = to_dvec(ray.dir);
    let to_vertex = sub(p0, to_dvec(ray.origin));
    // t = n·(p0 - o) / n·d, each dot product with an absolute error bound.
    let approach = dot(normal, dir);
    let approach_error = PLANE_ROUNDING * dot(normal_magnitude, abs(dir));
    // False for NaN too (a NaN direction).
    let crosses_the_plane = approach.abs() > approach_error;
    if !crosses_the_plane {
        return None;
    }
    let offset = dot(normal, to_vertex);
    let offset_error = PLANE_ROUNDING * dot(normal_magnitude, abs(to_vertex));
    let t = offset / approach;
    // |N/D - (N + δN)/(D + δD)| ≤ (|δN| + |t| |δD|) / (|D| - |δD|), plus the
    // rounding of the division itself.
    let t_error = (offset_error + t.abs() * approach_error) / (approach.abs() - approach_error)
        + f64::EPSILON * t.abs();
    let t_rounded = t as f32;
    (t - t_error > t_min as f64
        && t + t_error < t_max as f64
        && t_rounded > t_min
        && t_rounded < t_max)
        .then_some(t_rounded)
}

/// The surface at a hit of the triangle with these vertices and attributes.
pub(super) fn vertices_hit_geometry(
    vertices: &[[f32; 3]; 3],
    attributes: &TriangleAttributes,
    ray: &Ray,
    hit: &ShapeHit,
) -> HitGeometry {
    let (b1, b2) = (hit.param.x, hit.param.y);
    let b0 = 1.0 - b1 - b2;
    let normal = attributes.normal;
    let point = project_onto_plane(ray.at(hit.t), normal, attributes.plane_offset);

    let shading_normal = attributes
        .vertex_normals
        .and_then(|[n0, n1, n2]| (n0 * b0 + n1 * b1 + n2 * b2).try_normalize())
        .unwrap_or(normal);

    let [p0, p1, p2] = vertices.map(array_to_vec3);
    let (e1, e2) = (p1 - p0, p2 - p0);
    let (uv, dpdu, dpdv) = match attributes.uvs {
        Some([uv0, uv1, uv2]) => {
            let uv = uv0 * b0 + uv1 * b1 + uv2 * b2;
            let (dpdu, dpdv) = attributes
                .uv_derivatives
                .unwrap_or_else(|| rayshade_derivatives(e1, e2, b0, b1, b2));
            (uv, dpdu, dpdv)
        }
        None => {
            let uv = rayshade_uv(b0, b1, b2);
            let (dpdu, dpdv) = rayshade_derivatives(e1, e2, b0, b1, b2);
            (uv, dpdu, dpdv)
        }
    };
    HitGeometry {
        point,
        geometric_normal: normal,
        shading_normal,
        uv,
        dpdu,
        dpdv,
    }
}

/// Rayshade's (u, v) for a triangle without texture coordinates.
fn rayshade_uv(b0: f32, b1: f32, b2: f32) -> Vec2 {
    let rest = b0 + b1;
    let u = if rest > 1e-6 {
        (b1 / rest).clamp(0.0, 1.0)
    } else {
        0.0
    };
    Vec2::new(u, b2)
}

/// Derivatives of `P(u, v) = p0 + u (1 - v) e1 + v e2`, the inverse of
/// [`rayshade_uv`]. Along `v = 1` (vertex 2) dP/du vanishes; a floor on `1 - v`
/// keeps its direction.
fn rayshade_derivatives(e1: Vec3, e2: Vec3, b0: f32, b1: f32, b2: f32) -> (Vec3, Vec3) {
    let u = rayshade_uv(b0, b1, b2).x;
    let dpdu = e1 * (1.0 - b2).max(1e-6);
    let dpdv = e2 - e1 * u;
    (dpdu, dpdv)
}

/// dP/du and dP/dv of the affine map from (u, v) to the triangle: the solution of
/// `e1 = Δu1 dP/du + Δv1 dP/dv`, `e2 = Δu2 dP/du + Δv2 dP/dv`.
fn uv_derivatives(vertices: [Vec3; 3], uvs: [Vec2; 3]) -> Option<(Vec3, Vec3)> {
    let [p0, p1, p2] = vertices.map(to_dvec);
    let (e1, e2) = (sub(p1, p0), sub(p2, p0));
    let (du1, dv1) = ((uvs[1].x - uvs[0].x) as f64, (uvs[1].y - uvs[0].y) as f64);
    let (du2, dv2) = ((uvs[2].x - uvs[0].x) as f64, (uvs[2].y - uvs[0].y) as f64);
    let det = du1 * dv2 - dv1 * du2;
    let uv_scale = du1.abs().max(dv1.abs()).max(du2.abs()).max(dv2.abs());
    if det.abs() <= 1e-9 * uv_scale * uv_scale {
        return None;
    }
    let dpdu = to_vec3(scale(sub(scale(e1, dv2), scale(e2, dv1)), 1.0 / det));
    let dpdv = to_vec3(scale(sub(scale(e2, du1), scale(e1, du2)), 1.0 / det));
    (dpdu.is_finite() && dpdv.is_finite() && dpdu.cross(dpdv).length_squared() > 0.0)
        .then_some((dpdu, dpdv))
}

#[cfg(test)]
mod tests {
    use super::super::test_util::*;
    use super::*;

    fn flat(a: Vec3, b: Vec3, c: Vec3) -> Triangle {
        Triangle::new([a, b, c], None, None).unwrap()
    }

    /// The triangle (0,0,0), (2,0,0), (0,2,0) in the z = 0 plane, normal +z.
    fn xy_triangle() -> Triangle {
        flat(v(0.0, 0.0, 0.0), v(2.0, 0.0, 0.0), v(0.0, 2.0, 0.0))
    }

    fn down_at(x: f32, y: f32) -> Ray {
        ray([x, y, 3.0], [0.0, 0.0, -1.0])
    }

    #[test]
    fn hit_at_analytic_distance_with_barycentrics() {
        let tri = xy_triangle();
        let hit = tri
            .intersect(&down_at(0.5, 0.25), 0.0, f32::INFINITY)
            .unwrap();
        assert_close(hit.t, 3.0, 1e-6);
        assert_close(hit.param.x, 0.25, 1e-6);
        assert_close(hit.param.y, 0.125, 1e-6);
        // Oblique ray from (1, 1, 1) toward (0.25, 0.25, 0): t = |(0.75, 0.75, 1)|.
        let r = ray([1.0, 1.0, 1.0], [-0.75, -0.75, -1.0]);
        let t = tri.intersect(&r, 0.0, f32::INFINITY).unwrap().t;
        assert_close(t, (0.75f32 * 0.75 * 2.0 + 1.0).sqrt(), 1e-6);
    }

    #[test]
    fn misses_outside_and_behind() {
        let tri = xy_triangle();
        assert!(tri
            .intersect(&down_at(1.5, 1.5), 0.0, f32::INFINITY)
            .is_none());
        assert!(tri
            .intersect(&down_at(-0.1, 0.5), 0.0, f32::INFINITY)
            .is_none());
        assert!(tri
            .intersect(&down_at(0.5, -0.1), 0.0, f32::INFINITY)
            .is_none());
        let away = ray([0.5, 0.5, 3.0], [0.0, 0.0, 1.0]);
        assert!(tri.intersect(&away, 0.0, f32::INFINITY).is_none());
        // From below, facing it: triangles are hit from both sides.
        let from_below = ray([0.5, 0.5, -3.0], [0.0, 0.0, 1.0]);
        assert!(tri.intersect(&from_below, 0.0, f32::INFINITY).is_some());
    }

    #[test]
    fn edges_and_vertices_are_inside_but_rays_in_the_plane_miss() {
        let tri = xy_triangle();
        // Crossing the edges and a vertex transversally: inclusive, so hits.
        for (x, y) in [(1.0, 0.0), (0.0, 1.0), (1.0, 1.0), (0.0, 0.0), (2.0, 0.0)] {
            assert!(
                tri.intersect(&down_at(x, y), 0.0, f32::INFINITY).is_some(),
                "({x}, {y})"
            );
        }
        // Lying in the plane, along the edge v0 → v1, and across the interior.
        let along_edge = ray([-1.0, 0.0, 0.0], [1.0, 0.0, 0.0]);
        assert!(tri.intersect(&along_edge, 0.0, f32::INFINITY).is_none());
        let in_plane = ray([-1.0, 0.5, 0.0], [1.0, 0.0, 0.0]);
        assert!(tri.intersect(&in_plane, 0.0, f32::INFINITY).is_none());
    }

    #[test]
    fn t_limits() {
        let tri = xy_triangle();
        let r = down_at(0.5, 0.5);
        assert!(tri.intersect(&r, 0.0, 2.9).is_none());
        assert!(tri.intersect(&r, 0.0, 3.0).is_none(), "t_max is exclusive");
        assert!(tri.intersect(&r, 3.0, 10.0).is_none(), "t_min is exclusive");
        assert!(tri.intersect(&r, 2.9, 3.1).is_some());
    }

    #[test]
    fn huge_ground_triangle_is_accurate_near_the_origin() {
        let flat_ground = flat(v(-1e4, -1e4, 0.0), v(1e4, -1e4, 0.0), v(0.0, 1e4, 0.0));
        // A tilted one through the origin: z = 0.3 x + 0.2 y.
        let plane_z = |x: f64, y: f64| 0.3 * x + 0.2 * y;
        let tilt = |x: f32, y: f32| v(x, y, plane_z(x as f64, y as f64) as f32);
        let tilted = flat(tilt(-1e4, -1e4), tilt(1e4, -1e4), tilt(0.0, 1e4));
        let origins = [v(0.3, 0.7, 1.3), v(-2.1, 1.9, 0.05), v(5.0, -3.0, 2.0)];
        for o in origins {
            for d in [v(0.1, 0.2, -1.0), v(-0.7, 0.3, -0.2), v(0.0, 0.0, -1.0)] {
                let r = Ray::new(o, d.normalize());
                let hit = flat_ground.intersect(&r, 0.0, f32::INFINITY).unwrap();
                let g = flat_ground.hit_geometry(&r, &hit);
                assert!(r.at(hit.t).z.abs() < 1e-6, "{:?}", r.at(hit.t));
                assert!(g.point.z.abs() < 1e-6);

                let hit = tilted.intersect(&r, 0.0, f32::INFINITY).unwrap();
                let p = r.at(hit.t);
                let off_plane = p.z as f64 - plane_z(p.x as f64, p.y as f64);
                assert!(off_plane.abs() < 1e-5, "{off_plane} at {p:?}");
            }
        }
    }

    #[test]
    fn flat_normal_follows_vertex_order() {
        let g = |tri: &Triangle| {
            let r = down_at(0.5, 0.5);
            tri.hit_geometry(&r, &tri.intersect(&r, 0.0, f32::INFINITY).unwrap())
        };
        let ccw = g(&xy_triangle());
        assert_vec_close(ccw.geometric_normal, Vec3::Z, 1e-6);
        assert_vec_close(ccw.shading_normal, Vec3::Z, 1e-6);
        let cw = g(&flat(v(0.0, 0.0, 0.0), v(0.0, 2.0, 0.0), v(2.0, 0.0, 0.0)));
        assert_vec_close(cw.geometric_normal, -Vec3::Z, 1e-6);
        assert_vec_close(cw.point, v(0.5, 0.5, 0.0), 1e-6);
    }

    #[test]
    fn phong_normals_interpolate_and_orient_the_geometric_normal() {
        let vertices = [v(0.0, 0.0, 0.0), v(2.0, 0.0, 0.0), v(0.0, 2.0, 0.0)];
        let normals = [v(0.0, 0.0, 1.0), v(1.0, 0.0, 1.0), v(0.0, 1.0, 1.0)];
        let tri = Triangle::new(vertices, Some(normals), None).unwrap();
        let at = |x: f32, y: f32| {
            let r = down_at(x, y);
            tri.hit_geometry(&r, &tri.intersect(&r, 0.0, f32::INFINITY).unwrap())
        };
        // At a vertex: that vertex's normal.
        assert_vec_close(
            at(2.0, 0.0).shading_normal,
            v(1.0, 0.0, 1.0).normalize(),
            1e-5,
        );
        // Midway between v1 and v2: the normalised blend of their unit normals.
        let mid = at(1.0, 1.0).shading_normal;
        let expected = (v(1.0, 0.0, 1.0).normalize() + v(0.0, 1.0, 1.0).normalize()).normalize();
        assert_vec_close(mid, expected, 1e-5);
        assert_vec_close(at(0.5, 0.5).geometric_normal, Vec3::Z, 1e-6);

        // Clockwise vertices with normals pointing up: the geometric normal is
        // turned to agree with the first vertex normal, as in Rayshade.
        let cw = [vertices[0], vertices[2], vertices[1]];
        let tri = Triangle::new(cw, Some([Vec3::Z; 3]), None).unwrap();
        let r = down_at(0.5, 0.5);
        let g = tri.hit_geometry(&r, &tri.intersect(&r, 0.0, f32::INFINITY).unwrap());
        assert_vec_close(g.geometric_normal, Vec3::Z, 1e-6);
        // And vertex normals pointing down turn a counter-clockwise one down.
        let tri = Triangle::new(vertices, Some([-Vec3::Z; 3]), None).unwrap();
        let g = tri.hit_geometry(&r, &tri.intersect(&r, 0.0, f32::INFINITY).unwrap());
        assert_vec_close(g.geometric_normal, -Vec3::Z, 1e-6);
        assert_vec_close(g.shading_normal, -Vec3::Z, 1e-6);
    }

    #[test]
    fn uv_without_texture_coordinates_is_rayshades_mapping() {
        let tri = xy_triangle();
        let uv_at = |x: f32, y: f32| {
            let r = down_at(x, y);
            tri.hit_geometry(&r, &tri.intersect(&r, 0.0, f32::INFINITY).unwrap())
        };
        // Centroid: b = (1/3, 1/3, 1/3) → u = 1/2, v = 1/3.
        let g = uv_at(2.0 / 3.0, 2.0 / 3.0);
        assert_close(g.uv.x, 0.5, 1e-5);
        assert_close(g.uv.y, 1.0 / 3.0, 1e-5);
        // Vertex 1 → (1, 0); vertex 2 → (0, 1); midpoint of v0 v1 → (1/2, 0).
        let g1 = uv_at(2.0, 0.0);
        assert_close(g1.uv.x, 1.0, 1e-6);
        assert_close(g1.uv.y, 0.0, 1e-6);
        let g2 = uv_at(0.0, 2.0);
        assert_eq!(g2.uv, Vec2::new(0.0, 1.0));
        assert!(g2.dpdu.length() > 0.0);
        let gm = uv_at(1.0, 0.0);
        assert_close(gm.uv.x, 0.5, 1e-6);
        // P(u, v) = p0 + u (1 - v) e1 + v e2.
        let p_at = |u: f32, vv: f32| v(2.0 * u * (1.0 - vv), 2.0 * vv, 0.0);
        assert_derivatives(&uv_at(0.5, 0.7), p_at, 1e-3);
    }

    #[test]
    fn triangleuv_interpolates_and_has_consistent_derivatives() {
        let vertices = [v(1.0, 0.0, 0.0), v(3.0, 0.0, 1.0), v(1.0, 2.0, 0.0)];
        let uvs = [
            Vec2::new(0.0, 0.0),
            Vec2::new(4.0, 0.0),
            Vec2::new(0.0, 8.0),
        ];
        let tri = Triangle::new(vertices, Some([Vec3::Z; 3]), Some(uvs)).unwrap();
        // Aim at b = (0.5, 0.25, 0.25): p = (1.5, 0.5, 0.25).
        let target = v(1.5, 0.5, 0.25);
        let origin = v(0.0, 0.0, 5.0);
        let r = Ray::new(origin, (target - origin).normalize());
        let hit = tri.intersect(&r, 0.0, f32::INFINITY).unwrap();
        assert_close(hit.param.x, 0.25, 1e-5);
        assert_close(hit.param.y, 0.25, 1e-5);
        let g = tri.hit_geometry(&r, &hit);
        assert_close(g.uv.x, 1.0, 1e-5);
        assert_close(g.uv.y, 2.0, 1e-5);
        assert_vec_close(g.point, target, 1e-5);
        // The mapping is affine: P(u, v) = p0 + u dP/du + v dP/dv must reach the vertices.
        assert_vec_close(vertices[0] + g.dpdu * 4.0, vertices[1], 1e-5);
        assert_vec_close(vertices[0] + g.dpdv * 8.0, vertices[2], 1e-5);
    }

    #[test]
    fn degenerate_triangles_are_rejected() {
        let collinear = Triangle::new(
            [v(0.0, 0.0, 0.0), v(1.0, 1.0, 1.0), v(2.0, 2.0, 2.0)],
            None,
            None,
        );
        assert_eq!(
            collinear.unwrap_err(),
            GeometryError::Degenerate("zero-area triangle")
        );
        let repeated = Triangle::new(
            [v(0.0, 0.0, 0.0), v(1.0, 0.0, 0.0), v(1.0, 0.0, 0.0)],
            None,
            None,
        );
        assert!(matches!(repeated, Err(GeometryError::Degenerate(_))));
        let vertices = [v(0.0, 0.0, 0.0), v(1.0, 0.0, 0.0), v(0.0, 1.0, 0.0)];
        let zero_normal = Triangle::new(vertices, Some([Vec3::Z, Vec3::ZERO, Vec3::Z]), None);
        assert_eq!(
            zero_normal.unwrap_err(),
            GeometryError::Degenerate("zero vertex normal")
        );
        let nan = Triangle::new(
            [v(f32::NAN, 0.0, 0.0), vertices[1], vertices[2]],
            None,
            None,
        );
        assert_eq!(nan.unwrap_err(), GeometryError::NonFinite);
        let bad_uv = Triangle::new(vertices, None, Some([Vec2::new(f32::INFINITY, 0.0); 3]));
        assert_eq!(bad_uv.unwrap_err(), GeometryError::NonFinite);
        // A long thin sliver is not degenerate.
        assert!(Triangle::new(
            [v(0.0, 0.0, 0.0), v(1000.0, 0.0, 0.0), v(0.0, 0.001, 0.0)],
            None,
            None
        )
        .is_ok());
    }

    #[test]
    fn bounds_are_the_vertices_box() {
        let tri = flat(v(1.0, -2.0, 3.0), v(-1.0, 5.0, 0.0), v(2.0, 0.0, -4.0));
        assert_eq!(
            tri.bounds(),
            Aabb {
                min: v(-1.0, -2.0, -4.0),
                max: v(2.0, 5.0, 3.0)
            }
        );
    }

    /// SplitMix64: the same rays on every run.
    struct Rng(u64);

    impl Rng {
        fn uniform(&mut self) -> f32 {
            self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^= z >> 31;
            (z >> 40) as f32 / (1u64 << 24) as f32
        }

        fn in_ball(&mut self, radius: f32) -> Vec3 {
            loop {
                let p = v(self.uniform(), self.uniform(), self.uniform()) * 2.0 - Vec3::ONE;
                if p.length_squared() <= 1.0 {
                    return p * radius;
                }
            }
        }
    }

    /// A unit icosphere: the icosahedron with each face split into 4^`levels`,
    /// vertices pushed out to the sphere. Closed, every edge shared by two faces.
    fn icosphere(levels: u32) -> (Vec<Vec3>, Vec<[usize; 3]>) {
        let g = (1.0 + 5f32.sqrt()) / 2.0;
        let mut points: Vec<Vec3> = [
            (-1.0, g, 0.0),
            (1.0, g, 0.0),
            (-1.0, -g, 0.0),
            (1.0, -g, 0.0),
            (0.0, -1.0, g),
            (0.0, 1.0, g),
            (0.0, -1.0, -g),
            (0.0, 1.0, -g),
            (g, 0.0, -1.0),
            (g, 0.0, 1.0),
            (-g, 0.0, -1.0),
            (-g, 0.0, 1.0),
        ]
        .iter()
        .map(|&(x, y, z)| v(x, y, z).normalize())
        .collect();
        let mut faces = vec![
            [0, 11, 5],
            [0, 5, 1],
            [0, 1, 7],
            [0, 7, 10],
            [0, 10, 11],
            [1, 5, 9],
            [5, 11, 4],
            [11, 10, 2],
            [10, 7, 6],
            [7, 1, 8],
            [3, 9, 4],
            [3, 4, 2],
            [3, 2, 6],
            [3, 6, 8],
            [3, 8, 9],
            [4, 9, 5],
            [2, 4, 11],
            [6, 2, 10],
            [8, 6, 7],
            [9, 8, 1],
        ];
        for _ in 0..levels {
            let mut midpoints = std::collections::HashMap::new();
            let mut midpoint = |a: usize, b: usize, points: &mut Vec<Vec3>| {
                *midpoints.entry((a.min(b), a.max(b))).or_insert_with(|| {
                    points.push(((points[a] + points[b]) * 0.5).normalize());
                    points.len() - 1
                })
            };
            let mut finer = Vec::with_capacity(faces.len() * 4);
            for [a, b, c] in faces {
                let ab = midpoint(a, b, &mut points);
                let bc = midpoint(b, c, &mut points);
                let ca = midpoint(c, a, &mut points);
                finer.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
            }
            faces = finer;
        }
        (points, faces)
    }

    /// Rays from inside and outside a closed mesh of 5120 triangles, aimed exactly at
    /// its vertices, edge midpoints and random points along its edges: each must hit
    /// one of the triangles around the point it is aimed at.
    #[test]
    fn closed_mesh_has_no_holes_at_edges_and_vertices() {
        let (points, faces) = icosphere(4);
        assert_eq!(faces.len(), 5120);
        let triangles: Vec<Triangle> = faces
            .iter()
            .map(|f| flat(points[f[0]], points[f[1]], points[f[2]]))
            .collect();
        let mut faces_at_vertex = vec![Vec::new(); points.len()];
        let mut faces_at_edge = std::collections::HashMap::new();
        for (i, f) in faces.iter().enumerate() {
            for k in 0..3 {
                faces_at_vertex[f[k]].push(i);
                let (a, b) = (f[k], f[(k + 1) % 3]);
                faces_at_edge
                    .entry((a.min(b), a.max(b)))
                    .or_insert_with(Vec::new)
                    .push(i);
            }
        }
        assert!(faces_at_edge.values().all(|fs| fs.len() == 2), "closed");

        let mut rng = Rng(7);
        let mut targets: Vec<(Vec3, &[usize])> = Vec::new();
        for (p, fs) in points.iter().zip(&faces_at_vertex) {
            targets.push((*p, fs));
        }
        for (&(a, b), fs) in &faces_at_edge {
            let (pa, pb) = (points[a], points[b]);
            targets.push(((pa + pb) * 0.5, fs));
            for _ in 0..6 {
                targets.push((pa.lerp(pb, rng.uniform()), fs));
            }
        }
        let mut rays = 0;
        for (target, fs) in targets {
            // Inside: anywhere in the inner half ball. Outside: in front of the
            // target, so the ray crosses the surface there and not at a grazing angle.
            let origins = [
                rng.in_ball(0.5),
                target * (2.0 + 2.0 * rng.uniform()) + rng.in_ball(1.0),
            ];
            for origin in origins {
                let r = Ray::new(origin, (target - origin).normalize());
                rays += 1;
                assert!(
                    fs.iter()
                        .any(|&i| triangles[i].intersect(&r, 0.0, f32::INFINITY).is_some()),
                    "ray {r:?} aimed at {target:?} slips through"
                );
            }
        }
        assert!(rays > 100_000, "{rays}");
    }

    /// Two coplanar triangles sharing the diagonal of a planar quad, in random
    /// orientations: rays through points exactly on the diagonal hit one or both.
    #[test]
    fn shared_edge_of_coplanar_triangles_is_never_missed() {
        let mut rng = Rng(11);
        for _ in 0..2000 {
            let corner = rng.in_ball(10.0);
            let (side1, side2) = (rng.in_ball(3.0), rng.in_ball(3.0));
            let (a, b, c, d) = (
                corner,
                corner + side1,
                corner + side1 + side2,
                corner + side2,
            );
            let (Ok(first), Ok(second)) = (
                Triangle::new([a, b, c], None, None),
                Triangle::new([a, c, d], None, None),
            ) else {
                continue;
            };
            let normal = side1.cross(side2).normalize();
            for _ in 0..50 {
                let target = a.lerp(c, rng.uniform());
                let side = if rng.uniform() < 0.5 { 1.0 } else { -1.0 };
                let origin =
                    target + (normal * (0.2 + rng.uniform()) * side + rng.in_ball(1.0)) * 5.0;
                let r = Ray::new(origin, (target - origin).normalize());
                if r.dir.dot(normal).abs() < 0.05 {
                    continue; // grazing: may be taken for a ray in the plane
                }
                let hits = [&first, &second]
                    .iter()
                    .filter(|t| t.intersect(&r, 0.0, f32::INFINITY).is_some())
                    .count();
                assert!(hits >= 1, "ray {r:?} through the shared edge at {target:?}");
            }
        }
    }

    /// Away from the edges the test agrees with exact geometry: points at known
    /// barycentrics are hit there, at the right distance; points outside are missed.
    #[test]
    fn random_rays_agree_with_analytic_barycentrics() {
        let mut rng = Rng(3);
        let mut checked = 0;
        while checked < 5000 {
            let [p0, p1, p2] = [rng.in_ball(5.0), rng.in_ball(5.0), rng.in_ball(5.0)];
            let Ok(tri) = Triangle::new([p0, p1, p2], None, None) else {
                continue;
            };
            let normal = (p1 - p0).cross(p2 - p0).normalize();
            let (b1, b2) = (rng.uniform() * 1.4 - 0.2, rng.uniform() * 1.4 - 0.2);
            let b0 = 1.0 - b1 - b2;
            let target = p0 * b0 + p1 * b1 + p2 * b2;
            let origin = target + normal * 3.0 + rng.in_ball(2.0);
            let r = Ray::new(origin, (target - origin).normalize());
            // Skip grazing rays and thin triangles, whose margins are too small to
            // call; the margin is in barycentric units.
            let margin = 1e-3;
            if r.dir.dot(normal).abs() < 0.2 || (p1 - p0).cross(p2 - p0).length() < 1.0 {
                continue;
            }
            checked += 1;
            let hit = tri.intersect(&r, 0.0, f32::INFINITY);
            if b0.min(b1).min(b2) > margin {
                let hit = hit.expect("inside");
                assert_close(hit.t, (target - origin).length(), 1e-4);
                assert_close(hit.param.x, b1, 1e-4);
                assert_close(hit.param.y, b2, 1e-4);
            } else if b0.min(b1).min(b2) < -margin {
                assert!(hit.is_none(), "outside: b = ({b0}, {b1}, {b2})");
            }
        }
    }

    #[test]
    fn a_zero_edge_function_is_recomputed_exactly() {
        // (1 + 2⁻¹²)² = 1 + 2⁻¹¹ + 2⁻²⁴ rounds (to even) to 1 + 2⁻¹¹ = (1 + 2⁻¹¹) · 1.
        let s = 1.0 + 2f32.powi(-12);
        let (p, q) = ([s, 1.0 + 2f32.powi(-11)], [1.0, s]);
        assert_eq!(edge_function(p, q), 0.0);
        assert_eq!(exact_edge_function(p, q), 2f64.powi(-24));
        assert_eq!(exact_edge_function(q, p), -2f64.powi(-24));
        assert!(mixed_signs([1.0, 0.0, -1.0]));
        assert!(!mixed_signs([0.0, 0.0, -1.0]));
        assert!(!mixed_signs([2.0, 0.0, 1.0]));
    }

    /// Triangles and rays of every awkward kind: shared edges and vertices,
    /// zero-area and sliver triangles, rays in or parallel to a face and along
    /// an edge, axis-aligned rays, coordinates from 1e-30 to 1e30.
    fn awkward_case(
        rng: &mut crate::sampling::rng::SplitMix64,
    ) -> ([[f32; 3]; 3], [f32; 3], [f32; 3]) {
        let mut uniform = || (rng.next() >> 40) as f32 / (1u64 << 24) as f32 * 2.0 - 1.0;
        let scale = [1e-30f32, 1e-6, 1.0, 1.0, 1.0, 1e4, 1e30][(uniform().abs() * 6.99) as usize];
        let mut point = || [uniform() * scale, uniform() * scale, uniform() * scale];
        let mut vertices = [point(), point(), point()];
        let mut origin = point();
        let mut dir = point();
        match (uniform().abs() * 8.0) as u32 {
            // A zero-area triangle: a repeated vertex, or three on a line.
            0 => vertices[2] = vertices[1],
            1 => vertices[2] = std::array::from_fn(|i| vertices[0][i] * 0.5 + vertices[1][i] * 0.5),
            // A ray along an edge, and one in the triangle's plane.
            2 => {
                origin = vertices[0];
                dir = std::array::from_fn(|i| vertices[1][i] - vertices[0][i]);
            }
            3 => {
                origin = std::array::from_fn(|i| 2.0 * vertices[0][i] - vertices[1][i]);
                dir = std::array::from_fn(|i| vertices[2][i] - vertices[1][i]);
            }
            // Axis-aligned rays through a vertex.
            4 => {
                dir = [0.0, 0.0, -1.0];
                origin = [vertices[1][0], vertices[1][1], vertices[1][2] + scale];
            }
            5 => dir = [1.0, -0.0, 0.0],
            _ => {}
        }
        (vertices, origin, dir)
    }

    #[test]
    fn packets_find_what_the_triangles_alone_find_bit_for_bit() {
        let mut rng = crate::sampling::rng::SplitMix64::new(15);
        let mut hits = 0;
        for case in 0..3000 {
            let count = 1 + case % 11;
            let mut triangles = Vec::new();
            let mut rays = Vec::new();
            for _ in 0..count {
                let (vertices, origin, dir) = awkward_case(&mut rng);
                triangles.push(vertices);
                rays.push((origin, dir));
            }
            // Neighbours sharing an edge, as in a mesh.
            if count > 2 {
                triangles[1] = [triangles[0][0], triangles[0][2], triangles[1][2]];
            }
            let packets = TrianglePackets::new(triangles.iter().map(|&t| Some(t)));
            for &(origin, dir) in &rays {
                let r = Ray::new(array_to_vec3(origin), array_to_vec3(dir));
                let shear = RayShear::new(&r);
                for packet in &packets.packets {
                    // The SSE filter against the plain one, lane for lane.
                    assert_eq!(
                        shear.not_separated(packet),
                        shear.not_separated_portable(packet)
                    );
                }
                // Every range within one packet, as a mesh's leaves are.
                for start in 0..count {
                    for end in start + 1..=count.min(start / 4 * 4 + 4) {
                        let (t_min, t_max) = (0.0, if end % 2 == 0 { f32::INFINITY } else { 1e3 });
                        let mut expected = None;
                        let mut closest = t_max;
                        for (k, vertices) in triangles.iter().enumerate().take(end).skip(start) {
                            if let Some(hit) =
                                intersect_vertices(vertices, &shear, &r, t_min, closest)
                            {
                                closest = hit.t;
                                expected = Some((k, hit));
                            }
                        }
                        let got = packets.closest(start..end, &shear, &r, t_min, t_max);
                        assert_eq!(
                            got.map(|(k, h)| (
                                k,
                                h.t.to_bits(),
                                h.param.x.to_bits(),
                                h.param.y.to_bits()
                            )),
                            expected.map(|(k, h)| (
                                k,
                                h.t.to_bits(),
                                h.param.x.to_bits(),
                                h.param.y.to_bits()
                            )),
                            "case {case}, triangles {start}..{end}"
                        );
                        assert_eq!(
                            packets.any(start..end, &shear, &r, t_min, t_max),
                            expected.is_some()
                        );
                        hits += expected.is_some() as usize;
                    }
                }
            }
            for (k, vertices) in triangles.iter().enumerate() {
                assert_eq!(
                    packets.vertices(k).map(|v| v.map(f32::to_bits)),
                    vertices.map(|v| v.map(f32::to_bits))
                );
            }
        }
        // Enough hits that the test says something.
        assert!(hits > 1000, "{hits}");
    }

    #[test]
    fn hot_part_is_small() {
        assert!(std::mem::size_of::<Triangle>() <= 56);
    }
}
