//! Rays and axis-aligned bounding boxes.

use super::{Vec3, F4};

/// A ray `origin + t * dir`. `dir` is unit length for every ray the renderer
/// traces, so `t` is a distance (Rayshade's extinction and fog need distances).
#[derive(Clone, Copy, Debug)]
pub struct Ray {
    pub origin: Vec3,
    pub dir: Vec3,
    /// The time in the shutter interval at which this ray is traced (motion blur).
    pub time: f32,
}

impl Ray {
    #[inline]
    pub fn new(origin: Vec3, dir: Vec3) -> Ray {
        Ray {
            origin,
            dir,
            time: 0.0,
        }
    }

    #[inline]
    pub fn at(&self, t: f32) -> Vec3 {
        self.origin + self.dir * t
    }
}

/// Rays traced together: the camera rays of a pixel, four at a time.
pub const PACKET_LANES: usize = 4;

/// [`PACKET_LANES`] rays with their components side by side (lane `i` is
/// ray `i`), so that a primitive's test runs on all of them in one set of
/// SSE instructions. Each lane does exactly the floating-point operations the
/// single-ray test does, in the same order, so it finds the same bits.
#[derive(Clone, Copy, Debug)]
pub struct RayPacket {
    pub origin: [F4; 3],
    pub dir: [F4; 3],
}

impl RayPacket {
    /// The packet of `rays` (component `axis` of ray `i` at `[axis][i]`).
    #[inline]
    pub fn new(rays: &[Ray; PACKET_LANES]) -> RayPacket {
        RayPacket {
            origin: [0, 1, 2].map(|axis| F4(rays.map(|r| r.origin[axis]))),
            dir: [0, 1, 2].map(|axis| F4(rays.map(|r| r.dir[axis]))),
        }
    }
}

/// An axis-aligned box, `min <= max` component-wise unless empty.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    pub min: Vec3,
    pub max: Vec3,
}

impl Aabb {
    /// The empty box: the identity of `union`.
    pub const EMPTY: Aabb = Aabb {
        min: Vec3::splat(f32::INFINITY),
        max: Vec3::splat(f32::NEG_INFINITY),
    };

    #[inline]
    pub fn new(a: Vec3, b: Vec3) -> Aabb {
        Aabb {
            min: a.min(b),
            max: a.max(b),
        }
    }

    #[inline]
    pub fn union(self, o: Aabb) -> Aabb {
        Aabb {
            min: self.min.min(o.min),
            max: self.max.max(o.max),
        }
    }

    #[inline]
    pub fn grow(self, p: Vec3) -> Aabb {
        Aabb {
            min: self.min.min(p),
            max: self.max.max(p),
        }
    }

    #[inline]
    pub fn is_empty(&self) -> bool {
        self.min.x > self.max.x || self.min.y > self.max.y || self.min.z > self.max.z
    }

    #[inline]
    pub fn diagonal(&self) -> Vec3 {
        self.max - self.min
    }

    #[inline]
    pub fn centroid(&self) -> Vec3 {
        (self.min + self.max) * 0.5
    }

    /// Surface area; 0 for an empty box (used by the SAH).
    #[inline]
    pub fn surface_area(&self) -> f32 {
        if self.is_empty() {
            return 0.0;
        }
        let d = self.diagonal();
        2.0 * (d.x * d.y + d.y * d.z + d.z * d.x)
    }

    /// Slab test against a ray given by its origin and reciprocal direction.
    /// Returns the entry distance if the box is hit within `(t_min, t_max)`.
    #[inline]
    pub fn hit(&self, origin: Vec3, inv_dir: Vec3, t_min: f32, t_max: f32) -> Option<f32> {
        let t0 = (self.min - origin).mul_elem(inv_dir);
        let t1 = (self.max - origin).mul_elem(inv_dir);
        let near = t0.min(t1).max_component().max(t_min);
        let far = t0.max(t1).min_component().min(t_max);
        // `near <= far` is false when either is NaN (0 * inf on a slab boundary), which
        // we treat as a miss; the primitives' own tests are exact on such rays.
        (near <= far).then_some(near)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn box_hit_and_miss() {
        let b = Aabb::new(Vec3::splat(-1.0), Vec3::splat(1.0));
        let o = Vec3::new(0.0, 0.0, -5.0);
        let d = Vec3::Z;
        let inv = Vec3::new(1.0 / d.x, 1.0 / d.y, 1.0 / d.z);
        assert_eq!(b.hit(o, inv, 0.0, f32::INFINITY), Some(4.0));
        assert_eq!(b.hit(o, inv, 0.0, 3.0), None);
        let o2 = Vec3::new(2.0, 0.0, -5.0);
        assert_eq!(b.hit(o2, inv, 0.0, f32::INFINITY), None);
    }

    #[test]
    fn surface_area_of_unit_cube() {
        let b = Aabb::new(Vec3::ZERO, Vec3::ONE);
        assert_eq!(b.surface_area(), 6.0);
        assert_eq!(Aabb::EMPTY.surface_area(), 0.0);
    }
}
