//! Rayshade's illumination model (its shade.c semantics), traced the Cook way:
//! each pixel sample follows one camera ray; at every hit one shadow ray per light
//! (to one point of an extended or area light), one reflected and one refracted
//! ray, each perturbed by its own stratified sample dimension (`glossy`,
//! `frosted`). Recursion is bounded by `maxdepth` and the `cutoff` contribution,
//! and nothing here allocates.
//!
//! Sample dimensions: 0 pixel position, 1 lens, 2 time, then for every depth of
//! the ray tree `dims_per_vertex` more (one per light — or, when K lights are
//! drawn by contribution (`light::select`), one for the draw and one per draw —
//! then gloss, then frosting),
//! so every decision at every depth has its own stratified pattern. (The
//! reflected and refracted subtrees of one hit share the patterns of their
//! depth; each is still stratified, only the two estimates are correlated.)

use crate::geometry::{HitGeometry, Shape, ShapeHit};
use crate::light::select::{
    draw_lights_in_blocks, LightSelectionTable, SelectionLobe, SelectionPoint,
};
use crate::light::{selection_weight, Light, LightSample, LightSamples};
use crate::math::{ray_epsilon_parts, Color, Ray, Vec2, Vec3, PACKET_LANES};
use crate::sampling::{sample_lobe_about, PatternCache, PixelSampler};
use crate::scene::{Material, Scene, TRANSPARENCY_EPSILON};
use crate::shading::{MediumStack, Surface, FAR_AWAY};
use crate::texture::{MotionFrame, SampleStratum, Texture, TextureContext};

/// First sample dimension used by ray-tree vertices (0–2: pixel, lens, time).
pub const PATH_DIMS_START: u32 = 3;

/// The dimension of a sample's [`SampleStratum`]: one for the whole ray tree
/// (Rayshade keys `gloss` to the sample number at every depth), far above the
/// vertices' dimensions.
const SAMPLE_STRATUM_DIM: u32 = 0xFFFF_FF00;

/// Rayshade's EPSILON for "is this colour channel non-zero".
const EPSILON: f32 = 1e-5;

/// At most this many rays are followed through perfect mirrors and clear
/// refractions for one camera ray's denoiser guides (a glass sphere needs
/// two a level: its reflection and its refraction).
const MAX_GUIDE_RAYS: u32 = 8;

/// Counts of rays traced, by kind.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RayStats {
    pub camera: u64,
    pub shadow: u64,
    pub reflected: u64,
    pub refracted: u64,
}

impl RayStats {
    pub fn total(&self) -> u64 {
        self.camera + self.shadow + self.reflected + self.refracted
    }

    pub fn add(&mut self, o: &RayStats) {
        self.camera += o.camera;
        self.shadow += o.shadow;
        self.reflected += o.reflected;
        self.refracted += o.refracted;
    }
}

/// A ray cone (Akenine-Möller et al., "Texture Level of Detail Strategies for
/// Real-Time Ray Tracing", 2019): footprint width at the origin and its growth per
/// unit distance. Surfaces are treated as flat, so reflection keeps the spread.
/// Refraction does not: a curved body of glass magnifies what is behind it (a
/// ball shows a few squares of a checker floor across its whole disc), so the
/// flat cone is far too wide there and blurs what Rayshade, which point-samples
/// every texture, draws sharp. Rays behind a refraction point-sample
/// ([`RayCone::POINT`]); their pixel's own samples antialias them.
#[derive(Clone, Copy, Debug)]
struct RayCone {
    width: f32,
    spread: f32,
}

impl RayCone {
    /// No footprint: textures are point-sampled.
    const POINT: RayCone = RayCone {
        width: 0.0,
        spread: 0.0,
    };
}

/// Where a ray sits in the ray tree of one sample.
#[derive(Clone, Copy, Debug)]
struct TreeState {
    depth: u32,
    /// This ray's weight in the pixel (Rayshade's `contrib`).
    contrib: Color,
    media: MediumStack,
    cone: RayCone,
}

/// The sample a ray tree draws its numbers from.
pub struct SampleRef<'a> {
    pub sampler: &'a PixelSampler,
    pub cache: &'a mut PatternCache,
    pub index: u32,
}

impl SampleRef<'_> {
    #[inline]
    fn get_2d(&mut self, dim: u32) -> crate::math::Vec2 {
        self.sampler.sample_2d_cached(self.cache, self.index, dim)
    }
}

pub struct Integrator<'a> {
    scene: &'a Scene,
    shadows: bool,
    /// Lights drawn per hit by contribution; `None`: every light is traced.
    light_draws: Option<u32>,
    /// The lights' selection data, built once when lights are drawn.
    selection_table: LightSelectionTable,
    dims_per_vertex: u32,
    /// Camera packets trace shadow rays together ([`Integrator::camera_packet`]):
    /// some light among the first [`KnownShadows::LIGHTS`] is hard and casts
    /// shadows, the scene is opaque, and every light is traced.
    packet_shadows: bool,
}

/// An area light that might light a point although its centre does not gets
/// this fraction of a crude bound (intensity × the surface's colours) as its
/// selection weight, so it can still be drawn (unbiased) but rarely is.
const AREA_FALLBACK_FRACTION: f32 = 0.05;

/// A hit's surface, textured, with its normals facing the ray.
struct SurfacePoint<'s> {
    /// The material's own surface, or a textured copy of it (in the scratch
    /// [`Integrator::surface_at`] was given: moving a ~160-byte surface
    /// with every point cost more than the shading it serves).
    surf: &'s Surface,
    n: Vec3,
    gn: Vec3,
    /// The primitive's own normal differs from the true one (before textures).
    smooth: bool,
    /// The ray enters the body (it hit the outside).
    enter: bool,
    point: Vec3,
}

/// What a camera ray shows the denoiser's guide images: the albedo and
/// normal of its first non-specular surface (seen through perfect mirrors
/// and clear refractions) and the distance to its first hit.
#[derive(Clone, Copy, Debug)]
pub struct FirstHit {
    pub albedo: Color,
    pub normal: Vec3,
    pub distance: f32,
}

/// What shading one light sample at a hit needs (Rayshade's `Lighting`).
struct ShadingFrame<'s> {
    p: Vec3,
    /// Shading and geometric normals, both facing the incoming ray.
    n: Vec3,
    gn: Vec3,
    smooth: bool,
    /// The cosine of the incoming ray to the shading normal, and the mirror
    /// direction.
    k: f32,
    mirror: Vec3,
    surf: &'s Surface,
}

/// The side of the surface a light shines on, with its cosine to the normal.
#[derive(Clone, Copy)]
enum Facing {
    Front(f32),
    /// Behind: only translucency lets it through (the cosine is ≤ 0).
    Behind(f32),
}

/// Which side light from unit `dir` arrives on at a point of shading normal
/// `n` and geometric normal `gn` (both facing the ray); `None` if it cannot
/// light the point at all (behind an untranslucent surface).
#[inline]
fn facing(dir: Vec3, n: Vec3, gn: Vec3, smooth: bool, translucency: f32) -> Option<Facing> {
    let mut cos_theta = dir.dot(n);
    if smooth {
        // Where the shading normal says "self-shadowed" but the true
        // surface faces the light, trust the true surface (Rayshade).
        let cos_geometric = dir.dot(gn);
        if cos_theta <= 0.0 && cos_geometric > 0.0 {
            cos_theta = cos_geometric;
        }
    }
    if cos_theta > 0.0 {
        Some(Facing::Front(cos_theta))
    } else if translucency < EPSILON {
        None
    } else {
        Some(Facing::Behind(cos_theta))
    }
}

/// A camera packet's lane at its hit, ready to be shaded.
struct LaneHit<'s> {
    frame: ShadingFrame<'s>,
    /// The ray enters the body (it hit the outside).
    enter: bool,
    /// The ray cone's width at the hit.
    width: f32,
}

impl<'s> LaneHit<'s> {
    #[inline]
    fn new(ray: &Ray, point: &SurfacePoint<'s>, width: f32) -> LaneHit<'s> {
        LaneHit {
            frame: ShadingFrame::new(ray, point),
            enter: point.enter,
            width,
        }
    }
}

/// What a hit's first lights add, for those a packet has answered (bit
/// `slot` of `traced`: the shadow ray traced with the packet's, or no ray
/// needed — the light behind the point, or unshadowed): `light[slot]` if bit
/// `slot` of `lit` is set (the light shades the point), else nothing.
#[derive(Clone, Copy, Debug)]
struct KnownShadows {
    traced: u8,
    lit: u8,
    light: [Color; KnownShadows::LIGHTS],
}

impl KnownShadows {
    /// Lights past the first this many are always traced in the shading.
    const LIGHTS: usize = 4;
    const NONE: KnownShadows = KnownShadows {
        traced: 0,
        lit: 0,
        light: [Color::ZERO; KnownShadows::LIGHTS],
    };

    /// What light `slot` adds, if its shadow ray has been traced.
    #[inline]
    fn get(&self, slot: usize) -> Option<Option<Color>> {
        if slot >= Self::LIGHTS || self.traced >> slot & 1 == 0 {
            return None;
        }
        Some((self.lit >> slot & 1 == 1).then(|| self.light[slot]))
    }
}

impl<'s> ShadingFrame<'s> {
    #[inline]
    fn new(ray: &Ray, point: &SurfacePoint<'s>) -> ShadingFrame<'s> {
        let n = point.n;
        let k = -ray.dir.dot(n);
        ShadingFrame {
            p: point.point,
            n,
            gn: point.gn,
            smooth: point.smooth,
            k,
            mirror: ray.dir + n * (2.0 * k),
            surf: point.surf,
        }
    }

    /// [`facing`] at this point.
    #[inline]
    fn facing(&self, dir: Vec3) -> Option<Facing> {
        facing(dir, self.n, self.gn, self.smooth, self.surf.translucency)
    }

    /// The colour light `lcolor` from unit `dir` adds to the point.
    #[inline(always)]
    fn shade(&self, facing: Facing, dir: Vec3, lcolor: Color) -> Color {
        let surf = self.surf;
        match facing {
            Facing::Front(cos_theta) => phong(
                cos_theta,
                self.mirror.dot(dir),
                lcolor,
                surf.diffuse,
                surf.specular,
                surf.specpow,
            ),
            Facing::Behind(cos_theta) => self.through(cos_theta, dir, lcolor) * surf.translucency,
        }
    }

    /// The translucent lobe of a light reaching the point from behind
    /// (`cos_theta` of [`Facing::Behind`]), before the translucency scales it.
    #[inline(always)]
    fn through(&self, cos_theta: f32, dir: Vec3, lcolor: Color) -> Color {
        let surf = self.surf;
        phong(
            -cos_theta,
            -self.mirror.dot(dir),
            lcolor,
            surf.translu_color,
            surf.body,
            surf.translu_exponent,
        )
    }
}

enum Transmission {
    Traced(Color),
    TotalInternalReflection,
}

impl<'a> Integrator<'a> {
    /// `shadows: false` is Rayshade's `-n`: no shadow rays at all.
    /// Lights are chosen as [`LightSamples::Automatic`] does.
    pub fn new(scene: &'a Scene, shadows: bool) -> Integrator<'a> {
        Integrator::with_light_samples(scene, shadows, LightSamples::Automatic)
    }

    /// As [`Self::new`], with `light_samples` deciding how many lights each hit
    /// traces shadow rays to (`--light-samples`). Without shadow rays every
    /// light is shaded: there is nothing to save.
    pub fn with_light_samples(
        scene: &'a Scene,
        shadows: bool,
        light_samples: LightSamples,
    ) -> Integrator<'a> {
        // Drawing lights in proportion to their contribution needs every
        // contribution positive; a scene with a subtracting light traces all.
        let any_subtracts = scene.lights.iter().any(Light::subtracts);
        let light_draws = if shadows && !any_subtracts {
            light_samples.draws_for(scene.lights.len())
        } else {
            None
        };
        // Per vertex: one dimension per light, or, when drawing, one for the
        // draw and one per draw for its point on the light; then gloss, frost.
        let light_dims = match light_draws {
            Some(k) => 1 + k,
            None => scene.lights.len() as u32,
        };
        let selection_table = match light_draws {
            Some(_) => LightSelectionTable::new(&scene.lights),
            None => LightSelectionTable::default(),
        };
        let packet_shadows = shadows
            && light_draws.is_none()
            && !scene.has_transparency
            && (scene.lights.iter().take(KnownShadows::LIGHTS))
                .any(|light| !light.is_soft() && light.casts_shadows);
        Integrator {
            scene,
            shadows,
            light_draws,
            selection_table,
            dims_per_vertex: light_dims + 2,
            packet_shadows,
        }
    }

    /// Lights drawn per hit, or `None` when every light is traced.
    pub fn light_draws(&self) -> Option<u32> {
        self.light_draws
    }

    /// The colour seen along a camera ray whose footprint spreads by
    /// `cone_spread` radians.
    pub fn camera_ray(
        &self,
        ray: &Ray,
        cone_spread: f32,
        s: &mut SampleRef,
        stats: &mut RayStats,
    ) -> Color {
        stats.camera += 1;
        self.trace(ray, &self.camera_state(cone_spread), s, stats).0
    }

    /// [`Integrator::camera_ray`] once the ray's closest hit is known (from
    /// [`crate::accel::Accelerator::closest_hit_packet`]).
    #[inline]
    pub fn camera_ray_from_hit(
        &self,
        ray: &Ray,
        hit: Option<(u32, ShapeHit)>,
        cone_spread: f32,
        s: &mut SampleRef,
        stats: &mut RayStats,
    ) -> Color {
        stats.camera += 1;
        self.trace_from(ray, hit, &self.camera_state(cone_spread), s, stats)
            .0
    }

    /// Whether camera packets should go through [`Integrator::camera_packet`]:
    /// some light among the first four is hard and casts shadows, the scene
    /// is opaque, and every light is traced. Otherwise there are no shadow
    /// rays to trace together, and each lane is best shaded alone
    /// ([`Integrator::camera_ray_from_hit`]).
    pub fn packs_shadow_rays(&self) -> bool {
        self.packet_shadows
    }

    /// [`Integrator::camera_ray`] for the lanes of a camera packet (lane `i`
    /// is sample `first + i` of `sampler`), their closest hits known (from
    /// [`crate::accel::Accelerator::closest_hit_packet`]): each lane's
    /// surface is found, then the lanes' shadow rays to each hard light go
    /// through the scene together
    /// ([`crate::accel::Accelerator::any_hit_packet`]), then each lane is
    /// shaded as a single ray is. The colours of four `camera_ray`s.
    #[allow(clippy::too_many_arguments)]
    pub fn camera_packet(
        &self,
        rays: &[Ray; PACKET_LANES],
        hits: [Option<(u32, ShapeHit)>; PACKET_LANES],
        cone_spread: f32,
        sampler: &PixelSampler,
        cache: &mut PatternCache,
        first: u32,
        stats: &mut RayStats,
    ) -> [Color; PACKET_LANES] {
        let state = self.camera_state(cone_spread);
        let hits = hits.map(within_far_away);
        if hits.iter().all(Option::is_none) {
            // Nothing to shade (a packet of background): as `trace_from` on a miss.
            stats.camera += PACKET_LANES as u64;
            let background = self.scene.settings.background;
            return [0, 1, 2, 3].map(|i| {
                let ray = &rays[i];
                (self.scene.atmosphere).apply(ray, &state.media, f32::INFINITY, background)
            });
        }
        let mut scratch: [Option<Surface>; PACKET_LANES] = [None, None, None, None];
        let mut lanes: [Option<LaneHit>; PACKET_LANES] = [None, None, None, None];
        for (i, (lane, scratch)) in lanes.iter_mut().zip(&mut scratch).enumerate() {
            if let Some((shape, hit)) = &hits[i] {
                let width = state.cone.width + state.cone.spread * hit.t;
                let mut s = SampleRef {
                    sampler,
                    cache,
                    index: first + i as u32,
                };
                let at = self.surface_at(&rays[i], *shape, hit, width, Some(&mut s), scratch);
                *lane = Some(LaneHit::new(&rays[i], &at, width));
            }
        }
        let mut known = [KnownShadows::NONE; PACKET_LANES];
        self.packet_shadows(rays, &lanes, &mut known, stats);
        let mut colors = [Color::ZERO; PACKET_LANES];
        for i in 0..PACKET_LANES {
            stats.camera += 1;
            let ray = &rays[i];
            let (color, t) = match (&lanes[i], hits[i]) {
                (Some(lane), Some((_, hit))) => {
                    let c = match self.known_shading(&lane.frame, state.depth, &known[i]) {
                        Some(c) => c,
                        None => {
                            let mut s = SampleRef {
                                sampler,
                                cache,
                                index: first + i as u32,
                            };
                            self.shade_point(ray, lane, &state, &mut s, stats, &known[i])
                        }
                    };
                    (c, hit.t)
                }
                _ => (self.scene.settings.background, f32::INFINITY),
            };
            // As `trace_from` ends.
            colors[i] = self.scene.atmosphere.apply(ray, &state.media, t, color);
        }
        colors
    }

    /// [`Integrator::shade_point`]'s colour where it is known already: every
    /// light's share is in `known` and the surface starts no reflected or
    /// transmitted ray. The same sums in the same order (the ambient term,
    /// then each light that gets through, by slot); `None` otherwise.
    #[inline(always)]
    fn known_shading(
        &self,
        frame: &ShadingFrame,
        depth: u32,
        known: &KnownShadows,
    ) -> Option<Color> {
        let scene = self.scene;
        let lights = scene.lights.len();
        if self.light_draws.is_some()
            || lights > KnownShadows::LIGHTS
            || u32::from(known.traced) != (1 << lights) - 1
        {
            return None;
        }
        let surf = frame.surf;
        let spawns_rays =
            surf.transp > TRANSPARENCY_EPSILON || any_above(surf.specular * surf.reflect, EPSILON);
        if spawns_rays && depth < scene.settings.max_depth {
            return None;
        }
        let mut color = surf.ambient * scene.ambient;
        for (slot, c) in known.light.iter().enumerate().take(lights) {
            if known.lit >> slot & 1 == 1 {
                color += *c;
            }
        }
        Some(color)
    }

    /// The shadow rays that [`Integrator::light_reaching`] would trace, one
    /// by one, for the packet's surfaces `points` to each hard light among
    /// the first [`KnownShadows::LIGHTS`], traced together a light at a
    /// time, and what each light adds where its ray gets through (as
    /// [`Integrator::one_light`] finds it); where `one_light` would trace no
    /// ray (the light behind the point, `noshadow`, a light casting no
    /// shadows), its answer is recorded as well. Soft lights, lights drawn by
    /// contribution and scenes with transparent surfaces (whose shadow rays
    /// walk through them) are left to each lane's shading.
    fn packet_shadows(
        &self,
        rays: &[Ray; PACKET_LANES],
        lanes: &[Option<LaneHit>; PACKET_LANES],
        known: &mut [KnownShadows; PACKET_LANES],
        stats: &mut RayStats,
    ) {
        let scene = self.scene;
        if !self.packet_shadows {
            return;
        }
        let lights = scene.lights.iter().take(KnownShadows::LIGHTS);
        for (slot, light) in lights.enumerate() {
            if light.is_soft() {
                continue;
            }
            let mut shadow_rays = [Ray::new(Vec3::ZERO, Vec3::ZERO); PACKET_LANES];
            let mut t_max = [0.0f32; PACKET_LANES];
            // Lanes whose ray is traced below (`active`), and lanes whose
            // answer is known without one (`decided`: lit where `unshadowed`).
            let mut active = 0u32;
            let mut decided = 0u32;
            let mut unshadowed = 0u32;
            for (i, lane) in lanes.iter().enumerate() {
                // What `one_light` and `light_reaching` check before the ray.
                let Some(LaneHit { frame, .. }) = lane else {
                    continue;
                };
                // A light behind the point (or outside its reach) adds
                // nothing: `one_light` returns before any ray.
                let Some(ls) = light.sample(frame.p, Vec2::default()) else {
                    decided |= 1 << i;
                    continue;
                };
                let Some(facing) = frame.facing(ls.direction) else {
                    decided |= 1 << i;
                    continue;
                };
                if !light.casts_shadows || frame.surf.noshadow {
                    // `light_reaching` gives the light unshadowed.
                    known[i].light[slot] = frame.shade(facing, ls.direction, ls.intensity);
                    decided |= 1 << i;
                    unshadowed |= 1 << i;
                    continue;
                }
                let dir = ls.shadow_direction;
                shadow_rays[i] = Ray {
                    origin: offset_origin(
                        frame.p,
                        frame.gn,
                        dir,
                        scene.offset_scale,
                        RAYSHADE_SHADOW_MIN_DIST,
                    ),
                    dir,
                    time: rays[i].time,
                };
                t_max[i] = shadow_reach(frame.p, ls.shadow_distance, scene.offset_scale);
                // Shaded ahead: most shadow rays get through.
                known[i].light[slot] = frame.shade(facing, ls.direction, ls.intensity);
                active |= 1 << i;
            }
            let blocked = if active == 0 {
                0
            } else if active.is_power_of_two() {
                // A lone ray is cheaper alone.
                let lane = active.trailing_zeros() as usize;
                let ray = &shadow_rays[lane];
                if scene.geometry.any_hit(ray, 0.0, t_max[lane], |_| true) {
                    active
                } else {
                    0
                }
            } else {
                scene.geometry.any_hit_packet(&shadow_rays, &t_max, active)
            };
            stats.shadow += u64::from(active.count_ones());
            let lit = (active & !blocked) | unshadowed;
            for (i, known) in known.iter_mut().enumerate() {
                let bit = |lanes: u32| (((lanes >> i) & 1) as u8) << slot;
                known.traced |= bit(active | decided);
                known.lit |= bit(lit);
            }
        }
    }

    /// [`Integrator::camera_ray`]'s colour and, from the same closest hit,
    /// what the denoiser's guides see along the ray ([`FirstHit`]; `None` on
    /// a miss). The guides draw no sample numbers, so the colour is the one
    /// `camera_ray` gives.
    pub fn camera_ray_with_guides(
        &self,
        ray: &Ray,
        cone_spread: f32,
        s: &mut SampleRef,
        stats: &mut RayStats,
    ) -> (Color, Option<FirstHit>) {
        stats.camera += 1;
        let state = self.camera_state(cone_spread);
        let hit = within_far_away(self.scene.geometry.closest_hit(ray, 0.0, f32::INFINITY));
        let guides = hit.map(|(shape, hit)| {
            let mut budget = MAX_GUIDE_RAYS;
            let (albedo, normal) = self.guides_at(ray, shape, &hit, &state, &mut budget);
            FirstHit {
                albedo: albedo.max(Color::ZERO).min(Color::ONE),
                normal,
                distance: hit.t,
            }
        });
        (self.trace_from(ray, hit, &state, s, stats).0, guides)
    }

    fn camera_state(&self, cone_spread: f32) -> TreeState {
        TreeState {
            depth: 0,
            contrib: Color::ONE,
            media: MediumStack::with_top_index(self.scene.atmosphere.index),
            cone: RayCone {
                width: 0.0,
                spread: cone_spread,
            },
        }
    }

    #[inline]
    fn dim(&self, depth: u32, slot: u32) -> u32 {
        PATH_DIMS_START
            .wrapping_add(depth.wrapping_mul(self.dims_per_vertex))
            .wrapping_add(slot)
    }

    /// Colour along `ray` and the distance to what it hit (infinite on a miss).
    fn trace(
        &self,
        ray: &Ray,
        state: &TreeState,
        s: &mut SampleRef,
        stats: &mut RayStats,
    ) -> (Color, f32) {
        let hit = self.scene.geometry.closest_hit(ray, 0.0, f32::INFINITY);
        self.trace_from(ray, hit, state, s, stats)
    }

    /// [`Integrator::trace`] once the closest hit along `ray` is known.
    #[inline]
    fn trace_from(
        &self,
        ray: &Ray,
        hit: Option<(u32, crate::geometry::ShapeHit)>,
        state: &TreeState,
        s: &mut SampleRef,
        stats: &mut RayStats,
    ) -> (Color, f32) {
        let (color, t) = match within_far_away(hit) {
            None => (self.scene.settings.background, f32::INFINITY),
            Some((shape, hit)) => {
                let color = self.shade(ray, shape, &hit, state, s, stats);
                (color, hit.t)
            }
        };
        // Rayshade's `Atmospherics` over the ray's length (FAR_AWAY on a miss).
        (self.scene.atmosphere.apply(ray, &state.media, t, color), t)
    }

    /// The surface at `hit` as textured there, with its normals facing the
    /// incoming ray; `width` is the ray cone's width at the hit.
    /// A textured surface is made in `scratch`. An untextured plain primitive
    /// is answered inline (a few vector operations; as a call it returned its
    /// point through memory), everything else by [`Self::surface_in_full`].
    #[inline(always)]
    fn surface_at<'s>(
        &self,
        ray: &Ray,
        shape_index: u32,
        hit: &crate::geometry::ShapeHit,
        width: f32,
        sample: Option<&mut SampleRef>,
        scratch: &'s mut Option<Surface>,
    ) -> SurfacePoint<'s>
    where
        'a: 's,
    {
        let scene = self.scene;
        let shape_material = scene.material_of(shape_index);
        if shape_material.textures.is_empty() {
            let shape = &scene.geometry.shapes()[shape_index as usize];
            if let Some((point, normal)) = shape.plain_point_normal(ray, hit) {
                // As `surface_in_full` does with equal normals (`smooth` is
                // false unless the normal is NaN).
                #[allow(clippy::eq_op)]
                let smooth = normal != normal;
                let enter = ray.dir.dot(normal) <= 0.0;
                let normal = if enter { normal } else { -normal };
                return SurfacePoint {
                    surf: &shape_material.surface,
                    n: normal,
                    gn: normal,
                    smooth,
                    enter,
                    point,
                };
            }
        }
        self.surface_in_full(ray, shape_index, hit, width, sample, scratch)
    }

    /// [`Self::surface_at`] for every shape and material.
    #[inline(never)]
    fn surface_in_full<'s>(
        &self,
        ray: &Ray,
        shape_index: u32,
        hit: &crate::geometry::ShapeHit,
        width: f32,
        sample: Option<&mut SampleRef>,
        scratch: &'s mut Option<Surface>,
    ) -> SurfacePoint<'s>
    where
        'a: 's,
    {
        let scene = self.scene;
        let shape = &scene.geometry.shapes()[shape_index as usize];
        // Aggregates (instances, CSG) report the material of the part hit
        // (and answer in full either way). Primitives untextured or textured
        // by solid textures alone need no texture coordinates.
        let shape_material = scene.material_of(shape_index);
        let (geom, part_material) = if !shape_material.textures.iter().any(Texture::reads_uv) {
            shape.hit_surface_untextured(ray, hit)
        } else {
            shape.hit_surface(ray, hit)
        };
        let material = match part_material {
            Some(m) => &scene.materials[m as usize],
            None => shape_material,
        };

        // Normals face the incoming ray; `enter` says whether the ray enters the
        // body (only transparent surfaces care which way their normal points).
        let mut gn = geom.geometric_normal;
        let mut n = geom.shading_normal;
        // Rayshade's "smooth" comes from the primitive's normal alone
        // (`PrimNormal`, before any texture): a normal tilted by a bump
        // texture that turns away from a light leaves the point unlit there.
        let smooth = n != gn;
        let enter = ray.dir.dot(gn) <= 0.0;
        if !enter {
            gn = -gn;
            n = -n;
        }
        // Textures vary a copy of the surface; an untextured one is used as it is.
        let surf = if material.textures.is_empty() {
            &material.surface
        } else {
            self.textured_surface(
                ray, shape, &geom, material, gn, &mut n, width, sample, scratch,
            )
        };
        SurfacePoint {
            surf,
            n,
            gn,
            smooth,
            enter,
            point: geom.point,
        }
    }

    /// [`Integrator::surface_at`]'s textured surface, made in `scratch`, and
    /// its shading normal `n` as the textures bend it.
    #[allow(clippy::too_many_arguments)]
    #[inline(never)]
    fn textured_surface<'s>(
        &self,
        ray: &Ray,
        shape: &Shape,
        geom: &HitGeometry,
        material: &'s Material,
        gn: Vec3,
        n: &mut Vec3,
        width: f32,
        sample: Option<&mut SampleRef>,
        scratch: &'s mut Option<Surface>,
    ) -> &'s Surface {
        let scene = self.scene;
        // The footprint stretches by 1/cos on a tilted surface; clamp the
        // stretch so a grazing hit does not blur to the whole texture.
        let cos = ray.dir.dot(gn).abs().max(0.05);
        let ctx = TextureContext {
            point: geom.point,
            normal: *n,
            uv: geom.uv,
            dpdu: geom.dpdu,
            dpdv: geom.dpdv,
            footprint: width / cos,
            // The anisotropic footprint: textures stretch it along the ray only.
            ray_dir: ray.dir,
            cone_width: width,
            ray_origin: ray.origin,
            footprint_axes: None,
            time: ray.time,
            stratum: match sample {
                Some(s) if material.textures.iter().any(|t| t.reads_stratum()) => {
                    Some(SampleStratum {
                        point: s.get_2d(SAMPLE_STRATUM_DIM),
                        per_axis: scene.settings.samples,
                    })
                }
                _ => None,
            },
        };
        // Textures inside a moving object follow it; a still shape pays
        // for nothing but this match.
        let motion = match shape {
            Shape::Moving(moving) => moving
                .rest_placement(ray.time)
                .map(|(to_rest, from_rest)| MotionFrame::new(to_rest, from_rest)),
            _ => None,
        };
        let textured = scratch.insert(material.surface.clone());
        for texture in &material.textures {
            texture.apply_moving(&ctx, motion.as_ref(), textured, n);
        }
        textured
    }

    /// The guides' albedo and normal at a hit (Open Image Denoise's
    /// definitions): what the surface reflects and transmits diffusely or
    /// glossily (its diffuse colour, and its reflected and transmitted
    /// weights where those are glossy or frosted), plus, through each perfect
    /// mirror or clear refraction, that lobe's weight times the albedo of
    /// what it shows — so a mirror or a window shows the first non-specular
    /// surface behind it. The normal is the hit's own, unless the surface is
    /// nothing but perfect specular lobes: then the normal of what its larger
    /// lobe shows. At most `budget` rays are followed in all (and `maxdepth`
    /// levels); a lobe beyond them counts with its weight alone.
    fn guides_at(
        &self,
        ray: &Ray,
        shape: u32,
        hit: &crate::geometry::ShapeHit,
        state: &TreeState,
        budget: &mut u32,
    ) -> (Color, Vec3) {
        let width = state.cone.width + state.cone.spread * hit.t;
        let mut scratch = None;
        let point = self.surface_at(ray, shape, hit, width, None, &mut scratch);
        let surf = point.surf;
        let n = point.n;
        let mut albedo = surf.diffuse;
        let mut reflect = surf.specular * surf.reflect;
        let clear_mirror = surf.gloss_exponent().is_none();
        // Each perfect lobe to follow: its weight, direction and media.
        let mut lobes: [Option<(Color, Vec3, MediumStack)>; 2] = [None, None];
        if surf.transp > TRANSPARENCY_EPSILON {
            let weight = surf.body * surf.transp;
            let k = -ray.dir.dot(n);
            match self.refraction(ray.dir, n, k, surf, point.enter, &state.media) {
                None => reflect += weight,
                Some((dir, media)) if surf.frosted.is_none() => {
                    lobes[1] = Some((weight, dir, media));
                }
                Some(_) => albedo += weight,
            }
        }
        if reflect.max_component() > EPSILON {
            if clear_mirror {
                let mirror = ray.dir + n * (2.0 * -ray.dir.dot(n));
                lobes[0] = Some((reflect, mirror, state.media));
            } else {
                albedo += reflect;
            }
        }
        let only_specular = albedo.max_component() <= EPSILON && surf.translucency <= EPSILON;
        let mut normal = n;
        let mut largest = 0.0;
        for (weight, dir, media) in lobes.into_iter().flatten() {
            if *budget == 0 || state.depth >= self.scene.settings.max_depth {
                albedo += weight;
                continue;
            }
            *budget -= 1;
            let r = Ray {
                origin: offset_origin(
                    point.point,
                    point.gn,
                    dir,
                    self.scene.offset_scale,
                    RAYSHADE_MIN_DIST,
                ),
                dir,
                time: ray.time,
            };
            let child = TreeState {
                depth: state.depth + 1,
                contrib: state.contrib * weight,
                media,
                cone: RayCone {
                    width,
                    spread: state.cone.spread,
                },
            };
            let (seen, seen_normal) =
                match within_far_away(self.scene.geometry.closest_hit(&r, 0.0, f32::INFINITY)) {
                    Some((shape, hit)) => self.guides_at(&r, shape, &hit, &child, budget),
                    None => (
                        self.scene
                            .settings
                            .background
                            .max(Color::ZERO)
                            .min(Color::ONE),
                        Vec3::ZERO,
                    ),
                };
            albedo += weight * seen;
            if only_specular && weight.max_component() > largest {
                largest = weight.max_component();
                normal = seen_normal;
            }
        }
        (albedo, normal)
    }

    fn shade(
        &self,
        ray: &Ray,
        shape_index: u32,
        hit: &crate::geometry::ShapeHit,
        state: &TreeState,
        s: &mut SampleRef,
        stats: &mut RayStats,
    ) -> Color {
        let width = state.cone.width + state.cone.spread * hit.t;
        let mut scratch = None;
        let point = self.surface_at(ray, shape_index, hit, width, Some(s), &mut scratch);
        let lane = LaneHit::new(ray, &point, width);
        self.shade_point(ray, &lane, state, s, stats, &KnownShadows::NONE)
    }

    /// [`Integrator::shade`] once the surface at the hit is known, with what
    /// the lights in `known` add already found.
    #[allow(clippy::too_many_arguments)]
    #[inline]
    fn shade_point(
        &self,
        ray: &Ray,
        lane: &LaneHit,
        state: &TreeState,
        s: &mut SampleRef,
        stats: &mut RayStats,
        known: &KnownShadows,
    ) -> Color {
        let scene = self.scene;
        let LaneHit {
            ref frame,
            enter,
            width,
        } = *lane;
        let &ShadingFrame {
            p,
            n,
            gn,
            k,
            mirror,
            surf,
            ..
        } = frame;

        let mut color = surf.ambient * scene.ambient;
        self.direct_light(frame, ray.time, state.depth, s, stats, known, &mut color);

        if state.depth >= scene.settings.max_depth {
            return color;
        }
        let cutoff = scene.settings.cutoff;
        let mut reflectivity = surf.specular * surf.reflect;

        if surf.transp > TRANSPARENCY_EPSILON {
            let intens = surf.body * surf.transp;
            let contrib = intens * state.contrib;
            if exceeds(contrib, cutoff) {
                let child = TreeState {
                    depth: state.depth + 1,
                    contrib,
                    media: state.media,
                    cone: RayCone::POINT,
                };
                match self.transmit(ray, p, n, gn, k, surf, enter, state, child, s, stats) {
                    Transmission::Traced(c) => color += c * intens,
                    // Rayshade adds the transmitted weight to the reflected one.
                    Transmission::TotalInternalReflection => reflectivity += intens,
                }
            }
        }

        if any_above(reflectivity, EPSILON) {
            let contrib = reflectivity * state.contrib;
            if exceeds(contrib, cutoff) {
                let dir = match surf.gloss_exponent() {
                    Some(exponent) => {
                        let u = s.get_2d(self.dim(state.depth, self.dims_per_vertex - 2));
                        sample_lobe_about(mirror, gn, exponent, u)
                    }
                    // Rayshade traces the mirror direction as it is, also
                    // where a bumped or interpolated normal sends it into the
                    // surface (it then meets the body's inside, or passes
                    // below a plane into the background).
                    None => mirror,
                };
                stats.reflected += 1;
                let child = TreeState {
                    depth: state.depth + 1,
                    contrib,
                    media: state.media,
                    cone: RayCone {
                        width,
                        spread: state.cone.spread,
                    },
                };
                let r = Ray {
                    origin: offset_origin(p, gn, dir, self.scene.offset_scale, RAYSHADE_MIN_DIST),
                    dir,
                    time: ray.time,
                };
                color += self.trace(&r, &child, s, stats).0 * reflectivity;
            }
        }
        color
    }

    /// Adds the light of every light source that reaches the hit to `color`:
    /// one shadow ray per light, or per drawn light when there are many.
    #[allow(clippy::too_many_arguments)]
    fn direct_light(
        &self,
        frame: &ShadingFrame,
        time: f32,
        depth: u32,
        s: &mut SampleRef,
        stats: &mut RayStats,
        known: &KnownShadows,
        color: &mut Color,
    ) {
        let lights = &self.scene.lights;
        if frame.surf.translucency >= EPSILON {
            self.direct_light_through_translucency(frame, time, depth, s, stats, color);
            return;
        }
        let Some(draws) = self.light_draws else {
            for (slot, light) in lights.iter().enumerate() {
                if let Some(seen) = known.get(slot) {
                    // Its shadow ray went with the packet's (a hard light).
                    if let Some(c) = seen {
                        *color += c;
                    }
                    continue;
                }
                let u = if light.is_soft() {
                    s.get_2d(self.dim(depth, slot as u32))
                } else {
                    Default::default()
                };
                if let Some(c) = self.one_light(frame, time, light, u, stats) {
                    *color += c;
                }
            }
            return;
        };
        // One stratified number draws all K lights (systematic sampling).
        let u_draw = s.get_2d(self.dim(depth, 0)).x;
        let surf = frame.surf;
        let at = SelectionPoint::new(
            frame.p,
            frame.n,
            frame.gn,
            frame.mirror,
            SelectionLobe {
                diffuse: surf.diffuse,
                specular: surf.specular,
                exponent: surf.specpow,
            },
            SelectionLobe {
                diffuse: surf.translu_color,
                specular: surf.body,
                exponent: surf.translu_exponent,
            },
            surf.translucency,
        );
        let table = &self.selection_table;
        let picks = draw_lights_in_blocks(
            lights.len(),
            draws,
            u_draw,
            |start, weights| {
                // Point, extended and directional lights in one vectorised
                // loop; spot and area lights exactly, one by one.
                table.fill_weights(&at, start, weights);
                let end = start + weights.len();
                let exact = table.exact_lights();
                let first = exact.partition_point(|&i| (i as usize) < start);
                for &i in exact[first..].iter().take_while(|&&i| (i as usize) < end) {
                    let i = i as usize;
                    weights[i - start] = self.selection_estimate(frame, &lights[i]);
                }
            },
            // A hard light's shadow ray is the same for every draw.
            |i| !lights[i].is_soft(),
        );
        if picks.overflowed {
            // Intensities too large to normalise: shade them all, sharing the
            // draws' dimensions.
            for (i, light) in lights.iter().enumerate() {
                let u = s.get_2d(self.dim(depth, 1 + i as u32 % draws));
                if let Some(c) = self.one_light(frame, time, light, u, stats) {
                    *color += c;
                }
            }
            return;
        }
        for pick in picks.as_slice() {
            let light = &lights[pick.light as usize];
            let u = if light.is_soft() {
                s.get_2d(self.dim(depth, 1 + pick.draw))
            } else {
                Default::default()
            };
            if let Some(c) = self.one_light(frame, time, light, u, stats) {
                *color += c * pick.weight;
            }
        }
    }

    /// [`Integrator::direct_light`] on a translucent surface, as Rayshade's
    /// `LightRay` shades it: every light in turn, last written first (its
    /// list of lights is built by prepending), and a light that reaches the
    /// point from behind adds its translucent term and then scales the
    /// **whole colour so far** by the translucency — the ambient term and the
    /// lights already added too, not its own term alone (`shade.c`:
    /// `ColorScale(surf->translucency, *color, color)`). A light wholly in
    /// shadow scales nothing. Rayshade's `area` light is usamp × vsamp lights,
    /// each scaling in turn; stochray's one sample of it stands for all of
    /// them (so all are lit or shadowed together).
    fn direct_light_through_translucency(
        &self,
        frame: &ShadingFrame,
        time: f32,
        depth: u32,
        s: &mut SampleRef,
        stats: &mut RayStats,
        color: &mut Color,
    ) {
        let surf = frame.surf;
        for (slot, light) in self.scene.lights.iter().enumerate().rev() {
            // The dimensions `direct_light` gives the light (shared by the
            // draws' when lights are drawn).
            let dim = match self.light_draws {
                Some(draws) => 1 + slot as u32 % draws,
                None => slot as u32,
            };
            let u = if light.is_soft() {
                s.get_2d(self.dim(depth, dim))
            } else {
                Default::default()
            };
            let Some(ls) = light.sample(frame.p, u) else {
                continue;
            };
            let Some(facing) = frame.facing(ls.direction) else {
                continue;
            };
            let Some(lcolor) =
                self.light_reaching(frame.p, frame.gn, time, &ls, light, surf, stats)
            else {
                continue;
            };
            match facing {
                Facing::Front(_) => *color += frame.shade(facing, ls.direction, lcolor),
                Facing::Behind(cos_theta) => {
                    let through = frame.through(cos_theta, ls.direction, lcolor);
                    // An area light is Rayshade's n lights of 1/n of it, each
                    // scaling in turn: C·tᵏ … after n, C·tⁿ + (T/n)·(t + … + tⁿ),
                    // all taken as seen from the one point sampled here.
                    let t = surf.translucency;
                    let n = light.rayshade_lights();
                    if n == 1 {
                        *color = (*color + through) * t;
                    } else {
                        let n_t = t.powi(n.min(i32::MAX as u32) as i32);
                        // t + t² + … + tⁿ
                        let sum = if t == 1.0 {
                            n as f32
                        } else {
                            t * (1.0 - n_t) / (1.0 - t)
                        };
                        *color = *color * n_t + through * (sum / n as f32);
                    }
                }
            }
        }
    }

    /// What one light sample adds to the hit, after its shadow ray.
    #[inline]
    fn one_light(
        &self,
        frame: &ShadingFrame,
        time: f32,
        light: &Light,
        u: Vec2,
        stats: &mut RayStats,
    ) -> Option<Color> {
        let ls = light.sample(frame.p, u)?;
        let facing = frame.facing(ls.direction)?;
        let lcolor = self.light_reaching(frame.p, frame.gn, time, &ls, light, frame.surf, stats)?;
        Some(frame.shade(facing, ls.direction, lcolor))
    }

    /// The selection weight of a light at the hit: its exact unshadowed
    /// contribution (lights do not fall off; shadows are what the drawn rays
    /// find out), which is 0 exactly where the light cannot contribute. An
    /// `area` light is estimated at its centre; where that is 0 but a corner
    /// could still light the point, it gets a small positive weight so that
    /// no light that can contribute is ever left out (unbiasedness).
    fn selection_estimate(&self, frame: &ShadingFrame, light: &Light) -> f32 {
        let Some(ls) = light.shading_sample(frame.p) else {
            return 0.0; // outside a spot's cone: no light arrives
        };
        let centre = frame.facing(ls.direction).map_or(0.0, |f| {
            selection_weight(frame.shade(f, ls.direction, ls.intensity))
        });
        if centre > 0.0 {
            return centre;
        }
        let Some(corners) = light.area_corners() else {
            return 0.0;
        };
        let surf = frame.surf;
        // The sign of d·n over the parallelogram is decided at its corners.
        let in_front = corners.iter().any(|&q| {
            let d = q - frame.p;
            d.dot(frame.n) > 0.0 || d.dot(frame.gn) > 0.0
        });
        let behind = surf.translucency >= EPSILON;
        if !in_front && !behind {
            return 0.0;
        }
        let colours = selection_weight(surf.diffuse.abs())
            + selection_weight(surf.specular.abs())
            + surf.translucency.abs()
                * (selection_weight(surf.translu_color.abs()) + selection_weight(surf.body.abs()));
        let bound = AREA_FALLBACK_FRACTION * selection_weight(light.intensity) * colours;
        if bound > 0.0 {
            bound
        } else if colours.is_nan() {
            f32::MIN_POSITIVE
        } else {
            0.0
        }
    }

    /// The clear refraction of `dir` at a surface whose normal `n` faces the
    /// ray (`cos_incident` = −dir·n), and the media the refracted ray travels
    /// in; `None` at total internal reflection.
    fn refraction(
        &self,
        dir: Vec3,
        n: Vec3,
        cos_incident: f32,
        surf: &Surface,
        enter: bool,
        media: &MediumStack,
    ) -> Option<(Vec3, MediumStack)> {
        let (from, to, inside) = if enter {
            (
                media.index(),
                surf.index,
                media.pushed(surf.index, surf.statten),
            )
        } else {
            let outer = media.popped();
            (surf.index, outer.index(), outer)
        };
        Some((refract(dir, n, cos_incident, from / to)?, inside))
    }

    /// Traces the refracted ray (Rayshade's TransmitRay): Snell's law between the
    /// current medium and the body entered or left, perturbed by `frosted`, and
    /// attenuated by the new medium's `extinct` over the distance travelled.
    #[allow(clippy::too_many_arguments)]
    fn transmit(
        &self,
        ray: &Ray,
        p: Vec3,
        n: Vec3,
        gn: Vec3,
        cos_incident: f32,
        surf: &Surface,
        enter: bool,
        state: &TreeState,
        mut child: TreeState,
        s: &mut SampleRef,
        stats: &mut RayStats,
    ) -> Transmission {
        let Some((refracted, media)) =
            self.refraction(ray.dir, n, cos_incident, surf, enter, &state.media)
        else {
            return Transmission::TotalInternalReflection;
        };
        let dir = match surf.frosted {
            Some(exponent) => {
                let u = s.get_2d(self.dim(state.depth, self.dims_per_vertex - 1));
                sample_lobe_about(refracted, -gn, exponent, u)
            }
            // As it is, as Rayshade traces it (a tilted normal can send it
            // back out).
            None => refracted,
        };
        child.media = media;
        stats.refracted += 1;
        let r = Ray {
            origin: offset_origin(p, gn, dir, self.scene.offset_scale, RAYSHADE_MIN_DIST),
            dir,
            time: ray.time,
        };
        let (mut c, dist) = self.trace(&r, &child, s, stats);
        let statten = media.statten();
        if statten != 1.0 {
            c *= if dist.is_finite() {
                statten.powf(dist)
            } else {
                0.0
            };
        }
        Transmission::Traced(c)
    }

    /// The light's intensity at `p` after its shadow ray, or `None` if blocked.
    /// Shadow rays pass through transparent surfaces, filtered by `transp × body`
    /// and by `extinct` inside bodies (Rayshade's shadowtransp default).
    #[allow(clippy::too_many_arguments)]
    fn light_reaching(
        &self,
        p: Vec3,
        gn: Vec3,
        time: f32,
        ls: &LightSample,
        light: &Light,
        surf: &Surface,
        stats: &mut RayStats,
    ) -> Option<Color> {
        if !self.shadows || !light.casts_shadows || surf.noshadow {
            return Some(ls.intensity);
        }
        stats.shadow += 1;
        let scene = self.scene;
        let dir = ls.shadow_direction;
        let ray = Ray {
            origin: offset_origin(
                p,
                gn,
                dir,
                self.scene.offset_scale,
                RAYSHADE_SHADOW_MIN_DIST,
            ),
            dir,
            time,
        };
        let t_max = shadow_reach(p, ls.shadow_distance, scene.offset_scale);
        if !scene.has_transparency {
            return (!scene.geometry.any_hit(&ray, 0.0, t_max, |_| true)).then_some(ls.intensity);
        }
        // Transparent surfaces may lie in the way (Rayshade's shadow.c).
        super::shadow::light_through(scene, &ray, t_max, ls.intensity)
    }
}

/// Rayshade's `Lighting`: diffuse `cos θ` plus a Phong highlight `cos^e α`.
#[inline]
fn phong(
    cos_theta: f32,
    cos_alpha: f32,
    light: Color,
    diffuse: Color,
    specular: Color,
    exponent: f32,
) -> Color {
    let mut c = diffuse * light * cos_theta;
    if exponent >= EPSILON && cos_alpha > 0.0 && specular.max_component() > 0.0 {
        c += specular * light * cos_alpha.powf(exponent);
    }
    c
}

/// `c.max_component() > bound` (a NaN channel is passed over either way),
/// without `max`'s NaN handling.
#[inline(always)]
fn any_above(c: Color, bound: f32) -> bool {
    c.x > bound || c.y > bound || c.z > bound
}

/// Whether a ray of this weight is worth tracing (any channel above the cutoff).
#[inline]
fn exceeds(contrib: Color, cutoff: Color) -> bool {
    contrib.x > cutoff.x || contrib.y > cutoff.y || contrib.z > cutoff.z
}

/// Snell's law: the refracted direction of unit `dir` at unit normal `n` facing
/// it (`cos_i = -dir·n`), for relative index `eta = n_from / n_to`; `None` on
/// total internal reflection.
#[inline]
pub fn refract(dir: Vec3, n: Vec3, cos_i: f32, eta: f32) -> Option<Vec3> {
    // A normal tilted away from the ray (cos_i < 0, by a bump or an
    // interpolated normal) is turned round first, as Rayshade's `Refract` does.
    let (n, cos_i) = if cos_i < 0.0 {
        (-n, -cos_i)
    } else {
        (n, cos_i)
    };
    let sin2_t = eta * eta * (1.0 - cos_i * cos_i).max(0.0);
    if sin2_t > 1.0 {
        return None;
    }
    let cos_t = (1.0 - sin2_t).sqrt();
    (dir * eta + n * (eta * cos_i - cos_t)).try_normalize()
}

/// Rayshade's least distances along a secondary ray from the point it leaves
/// (`TraceRay`'s `mindist`): `EPSILON` for reflected and refracted rays,
/// `SHADOW_EPSILON` (4 `EPSILON`, liblight/light.h) for shadow rays. Hits
/// nearer are passed over, whatever the scene's scale.
const RAYSHADE_MIN_DIST: f32 = 1e-5;
const RAYSHADE_SHADOW_MIN_DIST: f32 = 4e-5;

/// How much farther along itself a ray starts so that it passes over what
/// Rayshade's `min_dist` passes over: only where stochray's own offset
/// `eps` is the shorter, in a scene drawn in units of 10⁻⁴ or less (in
/// units of 10⁻⁵ Rayshade's shadow rays pass over the neighbouring atoms
/// that shadow them, and it draws the molecule so). Zero in any scene
/// reaching a unit from the origin, where `eps` is 10⁻⁴ or more.
#[inline]
fn rayshade_min_dist_left(eps: f32, min_dist: f32) -> f32 {
    (min_dist - eps).max(0.0)
}

/// Start a secondary ray just off the surface, on the side it travels to.
#[inline]
fn offset_origin(p: Vec3, gn: Vec3, dir: Vec3, small_scale: f32, min_dist: f32) -> Vec3 {
    let (eps, far_eps) = ray_epsilon_parts(p, small_scale);
    let off_surface = if dir.dot(gn) >= 0.0 {
        p + gn * eps
    } else {
        p - gn * eps
    };
    let along = far_eps + rayshade_min_dist_left(eps, min_dist);
    if along > 0.0 {
        off_surface + dir * along
    } else {
        off_surface
    }
}

/// How far a shadow ray from `p`, started by [`offset_origin`], goes toward a
/// light `distance` away. Beyond 64 units the start moved the far part of the
/// ray epsilon along the ray, and the far end keeps as much short of the
/// light: a light a billion units across a sky sphere lies within f32's
/// rounding (64 units there) of what stands behind it, such as a floor 10
/// units below it (the whole sky was in shadow). A start moved along the ray
/// to Rayshade's least distance ends as much sooner. Near the origin of a
/// scene of unit size: `distance`.
#[inline]
fn shadow_reach(p: Vec3, distance: f32, small_scale: f32) -> f32 {
    let (eps, far_eps) = ray_epsilon_parts(p, small_scale);
    let left = rayshade_min_dist_left(eps, RAYSHADE_SHADOW_MIN_DIST);
    if far_eps > 0.0 || left > 0.0 {
        (distance - 2.0 * far_eps - left).max(0.0)
    } else {
        distance
    }
}

/// Rayshade's `FAR_AWAY` bounds every ray's search (`TraceRay` from
/// `SampleScreen`, `ReflectRay`, `TransmitRay`): what lies farther is a miss.
#[inline]
fn within_far_away(
    hit: Option<(u32, crate::geometry::ShapeHit)>,
) -> Option<(u32, crate::geometry::ShapeHit)> {
    hit.filter(|(_, h)| h.t < FAR_AWAY)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rayshade passes over hits nearer than 4·10⁻⁵ to a shadow ray's start
    /// (10⁻⁵ for reflected and refracted rays) at every scale. In a scene in
    /// units of 10⁻⁵ (scale 3·10⁻⁵) stochray's own offset is far shorter, and
    /// the ray starts that far along itself instead, reaching the light as
    /// before; in a unit scene the offset (10⁻⁴ or more) already covers it and
    /// nothing moves.
    #[test]
    fn secondary_rays_pass_over_what_rayshade_passes_over() {
        let (gn, dir) = (Vec3::Z, Vec3::new(0.6, 0.0, 0.8));
        let tiny = Vec3::new(1e-5, -2e-5, 0.0);
        let small_scale = 3e-5;
        let start = offset_origin(tiny, gn, dir, small_scale, RAYSHADE_SHADOW_MIN_DIST);
        let along = (start - tiny).dot(dir);
        assert!(along >= RAYSHADE_SHADOW_MIN_DIST * 0.999, "{along}");
        assert!(along < RAYSHADE_SHADOW_MIN_DIST * 1.01, "{along}");
        let light = 1e-3;
        let reach = shadow_reach(tiny, light, small_scale);
        assert!((along + reach - light).abs() < 1e-7, "{along} + {reach}");
        let reflected = offset_origin(tiny, gn, dir, small_scale, RAYSHADE_MIN_DIST);
        let along = (reflected - tiny).dot(dir);
        assert!(
            (RAYSHADE_MIN_DIST * 0.999..RAYSHADE_MIN_DIST * 1.01).contains(&along),
            "{along}"
        );

        let unit = Vec3::new(0.3, -0.2, 0.0);
        let (eps, _) = ray_epsilon_parts(unit, 1.0);
        let start = offset_origin(unit, gn, dir, 1.0, RAYSHADE_SHADOW_MIN_DIST);
        assert_eq!(start, unit + gn * eps);
        assert_eq!(shadow_reach(unit, 7.5, 1.0), 7.5);
    }

    /// A floor z = 0 with `stripe` (width 0.1, bump 1, u = x, v = y) seen
    /// straight down around (0.15, 0.5), inside the tile's left bevel (u between
    /// the groove's 0.1 and the flat top's 0.2), lit from
    /// low on the −x side: the bevel's normal (1, 0, 1)/√2 (Rayshade's
    /// `MakeBump`: n + fu·(n × ∂P/∂v) with fu = −1) turns from the light while
    /// the floor itself faces it. Rayshade's `LightRay` trusts the geometric
    /// normal only for primitives with smooth normals, so the bevel is lit by
    /// the ambient light alone: 0.2 here, where trusting the floor would add
    /// 0.8 · cos ≈ 0.16.
    #[test]
    fn a_bump_turned_from_the_light_leaves_a_flat_primitive_unlit() {
        use crate::error::SourceLocation;
        use crate::math::Color;
        use crate::render::{render, RenderConfig};
        use crate::scene::description::*;
        let here = || SourceLocation::new("bevel.ray", 1, 1);
        let mut desc = SceneDescription::default();
        let floor_surface = desc.add_surface(NamedSurface {
            name: None,
            surface: Surface {
                ambient: Color::splat(0.2),
                diffuse: Color::splat(0.8),
                ..Surface::default()
            },
            location: here(),
        });
        let groove = desc.add_surface(NamedSurface {
            name: None,
            surface: Surface::default(),
            location: here(),
        });
        let mut floor = ObjectDesc::new(
            ShapeDesc::Plane {
                point: Vec3::ZERO,
                normal: Vec3::Z,
            },
            Some(floor_surface),
            here(),
        );
        floor.textures.push(TextureDesc {
            kind: TextureKind::Stripe {
                surface: groove,
                width: 0.1,
                bump: 1.0,
                mapping: Mapping::Planar {
                    origin: Vec3::ZERO,
                    v_axis: Vec3::Y,
                    u_axis: Vec3::X,
                },
            },
            location: here(),
        });
        desc.objects.push(floor);
        desc.lights.push(LightDesc {
            color: Color::ONE,
            kind: LightKind::Directional {
                direction: Vec3::new(-1.0, 0.0, 0.2),
            },
            casts_shadows: true,
            location: here(),
        });
        desc.camera = CameraDesc {
            eye: Vec3::new(0.15, 0.5, 5.0),
            look: Vec3::new(0.15, 0.5, 0.0),
            up: Vec3::Y,
            hfov: 0.8,
            ..CameraDesc::default()
        };
        desc.render.width = 8;
        desc.render.height = 8;
        desc.render.samples = 2;
        let (scene, _) = crate::scene::build(&desc).expect("the floor builds");
        let config = RenderConfig {
            threads: 1,
            ..RenderConfig::default()
        };
        let image = render(&scene, &config, &|_| {}).expect("renders").image;
        for pixel in &image.pixels {
            assert!(
                (pixel.x - 0.2).abs() < 0.01,
                "ambient only expected, got {pixel:?}"
            );
        }
    }

    #[test]
    fn refraction_obeys_snell() {
        let n = Vec3::Z;
        let theta_i = 30f32.to_radians();
        let dir = Vec3::new(theta_i.sin(), 0.0, -theta_i.cos());
        let t = refract(dir, n, -dir.dot(n), 1.0 / 1.5).unwrap();
        let sin_t = t.x;
        assert!((sin_t - theta_i.sin() / 1.5).abs() < 1e-5);
        assert!(t.z < 0.0);
    }

    #[test]
    fn total_internal_reflection_past_critical_angle() {
        let n = Vec3::Z;
        let theta_i = 60f32.to_radians(); // critical angle for 1.5 → 1 is 41.8°
        let dir = Vec3::new(theta_i.sin(), 0.0, -theta_i.cos());
        assert!(refract(dir, n, -dir.dot(n), 1.5).is_none());
        assert!(refract(dir, n, -dir.dot(n), 1.0).is_some());
    }
}
