//! Objects (`yacc.y`: `Instance`, `TransTextObj`, `TransObj`, `Object`,
//! `NameObject`, `NamedObject`, the primitives, `Aggregate`, `Transforms`).
//!
//! ```text
//! OBJECT [TRANSFORM...] [texture ... [TRANSFORM...]]...
//!
//! OBJECT is a primitive, an aggregate or an instance:
//! sphere   [SURFACE] RADIUS CENTER
//! triangle [SURFACE] P1 P2 P3                      flat
//! triangle [SURFACE] P1 N1 P2 N2 P3 N3             with vertex normals
//! triangleuv [SURFACE] P1 N1 U1 V1  P2 N2 U2 V2  P3 N3 U3 V3
//! poly[gon] [SURFACE] P1 P2 P3 ...                 three or more vertices
//! plane    [SURFACE] POINT NORMAL
//! disc     [SURFACE] RADIUS CENTER NORMAL
//! box      [SURFACE] CORNER1 CORNER2
//! cylinder [SURFACE] RADIUS BOTTOM TOP             open: no end caps
//! cone     [SURFACE] BASE_RADIUS BASE APEX_RADIUS APEX   open
//! torus    [SURFACE] SWEPT_RADIUS TUBE_RADIUS CENTER UP
//! blob     [SURFACE] THRESHOLD  STRENGTH RADIUS CENTER  [STRENGTH RADIUS CENTER]...
//! heightfield [SURFACE] FILE                      over the unit square, z = height
//! list ... end  |  grid NX NY NZ ... end           groups of objects
//! union ... end  |  intersect ... end  |  difference ... end    CSG
//! object [SURFACE] NAME                            an instance of a named object
//!
//! name NAME OBJECT [TRANSFORM...] [texture...]     defines NAME (not rendered)
//!
//! TRANSFORM: translate X Y Z | scale X Y Z | rotate AX AY AZ DEGREES
//!          | transform X0 Y0 Z0 X1 Y1 Z1 X2 Y2 Z2 [TX TY TZ]
//! ```
//!
//! Transforms apply in the order written (Rayshade composes them so); the
//! `transform` statement's first triple is the image of the x axis. Inside an
//! aggregate, objects, `surface`, `applysurf` and `name` may appear; the
//! aggregate has its own `applysurf` level, and objects that name no surface
//! take the aggregate's (Rayshade's `CurSurf` stack). A primitive that names no
//! surface takes the one set by `applysurf`, if any.
//!
//! Degenerate shapes (zero radius, collinear vertices, zero normals) are left
//! to the builder, which drops them with a warning as Rayshade does; a negative
//! radius is an error here.

use std::sync::Arc;

use super::keywords::{
    did_you_mean, is_rayshade_keyword, suggestion_suffix, AGGREGATES, PRIMITIVES,
    SURFACE_PROPERTIES,
};
use super::parser::Parser;
use super::surfaces::Following;
use super::token::{TokenKind, TokenSource};
use crate::error::{Error, Result, SourceLocation, Warning};
use crate::geometry::Transform;
use crate::math::{Vec2, Vec3};
use crate::scene::animation::{AnimatedTransform, TimeExpr, TransformStep};
use crate::scene::description::{CsgOperation, Metaball, ObjectDesc, ShapeDesc};

/// The most voxels a `grid` may declare: 2^30, which Rayshade would have had
/// to allocate as pointers (8 GiB); no real scene comes near.
const MAX_GRID_VOXELS: u64 = 1 << 30;

const TRANSFORMS: &[&str] = &["translate", "scale", "rotate", "transform"];

/// Aggregates nested deeper than this are refused, so no input overflows the stack.
const MAX_NESTING: usize = 64;

/// Words that start an object statement (or, for transforms, misplace one).
pub(super) fn starts_object_statement(word: &str) -> bool {
    PRIMITIVES.contains(&word)
        || AGGREGATES.contains(&word)
        || TRANSFORMS.contains(&word)
        || word == "object"
        || word == "name"
}

impl<S: TokenSource> Parser<S> {
    /// A top-level object statement: the object joins the world, or, after
    /// `name`, the table of named objects.
    pub(super) fn parse_object(&mut self, keyword: &str, location: SourceLocation) -> Result<()> {
        if let Some(object) = self.parse_object_statement(keyword, location, 0)? {
            self.scene.objects.push(object);
        }
        Ok(())
    }

    /// `Instance` or `NameObject` after its first word; `None` for a definition.
    fn parse_object_statement(
        &mut self,
        keyword: &str,
        location: SourceLocation,
        depth: usize,
    ) -> Result<Option<ObjectDesc>> {
        if TRANSFORMS.contains(&keyword) {
            return Err(Error::scene(
                &location,
                format!("'{keyword}' must follow the object it transforms"),
            ));
        }
        if keyword == "name" {
            self.parse_name_definition(depth)?;
            return Ok(None);
        }
        Ok(Some(
            self.parse_transformed_object(keyword, location, depth)?,
        ))
    }

    /// `name NAME OBJECT ...`: a later definition of the same name replaces the
    /// earlier one for later instances.
    fn parse_name_definition(&mut self, depth: usize) -> Result<()> {
        let token = self.advance()?;
        let name = match token.kind {
            TokenKind::Word(name) if !is_rayshade_keyword(&name) => name,
            other => {
                return Err(Error::scene(
                    &token.location,
                    format!("expected a name for the object, found {other}"),
                ))
            }
        };
        let object_token = self.advance()?;
        let object_location = object_token.location.clone();
        let keyword = match object_token.word() {
            Some(w) if PRIMITIVES.contains(&w) || AGGREGATES.contains(&w) || w == "object" => {
                w.to_string()
            }
            _ => {
                return Err(Error::scene(
                    &object_location,
                    format!(
                        "expected an object to name '{name}', found {}",
                        object_token.kind
                    ),
                ))
            }
        };
        let object = self.parse_transformed_object(&keyword, object_location, depth)?;
        self.named_objects.insert(name, Arc::new(object));
        Ok(())
    }

    /// Rayshade's `TransTextObj`: an object, its transforms, its textures each
    /// with their own transforms.
    fn parse_transformed_object(
        &mut self,
        keyword: &str,
        location: SourceLocation,
        depth: usize,
    ) -> Result<ObjectDesc> {
        let mut object = match keyword {
            "list" | "grid" | "union" | "intersect" | "difference" => {
                self.parse_aggregate(keyword, location, depth)?
            }
            "object" => self.parse_instance(location)?,
            _ => self.parse_primitive(keyword, location)?,
        };
        let (transform, motion) = self.parse_transforms()?;
        object.transform = transform;
        object.motion = motion.map(Arc::new);
        loop {
            let textures = self.parse_textures()?;
            if textures.is_empty() {
                break;
            }
            object.textures.extend(textures);
            // Textures do not use their transforms yet: animated ones are kept
            // at their value at time 0.
            let (transform, _) = self.parse_transforms()?;
            if !transform.is_identity() {
                // The transforms follow the last texture read.
                let last = object.textures.len() - 1;
                object.texture_transforms.resize(last, Transform::IDENTITY);
                object.texture_transforms.push(transform);
            }
        }
        Ok(object)
    }

    /// Rayshade's `Transforms`: zero or more, composed in the order written.
    /// Constant runs are composed as they are read; when some argument varies
    /// with time the chain is also returned whole (see `scene::animation`), and
    /// the transform is its value at time 0, frame 0.
    fn parse_transforms(&mut self) -> Result<(Transform, Option<AnimatedTransform>)> {
        let mut fixed = Transform::IDENTITY;
        let mut steps = Vec::new();
        while let Some(word) = self.peek_word()? {
            if !TRANSFORMS.contains(&word.as_str()) {
                break;
            }
            let location = self.advance()?.location;
            let next = match word.as_str() {
                "translate" => {
                    let (offset, _) = self.animated_vector("the translation")?;
                    match constant_vector(&offset) {
                        Some(offset) => Ok(Transform::translate(offset)),
                        None => Err(TransformStep::Translate(offset)),
                    }
                }
                "scale" => {
                    let (factors, at) = self.animated_vector("the scale factors")?;
                    match constant_vector(&factors) {
                        Some(f) if f.x == 0.0 || f.y == 0.0 || f.z == 0.0 => {
                            return Err(Error::scene(
                                &at,
                                format!(
                                    "a scale factor of zero flattens the object (got {} {} {})",
                                    f.x, f.y, f.z
                                ),
                            ));
                        }
                        Some(f) => Ok(Transform::scale(f)),
                        None => Err(TransformStep::Scale(factors)),
                    }
                }
                "rotate" => {
                    let (axis, at) = self.animated_vector("the rotation axis")?;
                    let (degrees, _) = self.animated_number("the rotation angle in degrees")?;
                    match (constant_vector(&axis), degrees.constant()) {
                        (Some(axis), Some(degrees)) => {
                            Ok(Transform::rotate(axis, degrees as f32).unwrap_or_else(|| {
                                // Rayshade warns ("Degenerate rotation axis") and
                                // leaves the object unrotated.
                                self.scene.warnings.push(Warning {
                                    location: at.clone(),
                                    message: "zero rotation axis; rotation ignored".into(),
                                });
                                Transform::IDENTITY
                            }))
                        }
                        _ => {
                            let [x, y, z] = axis;
                            Err(TransformStep::Rotate([x, y, z, degrees]))
                        }
                    }
                }
                "transform" => {
                    let (x, _) = self.animated_vector("the image of the x axis")?;
                    let (y, _) = self.animated_vector("the image of the y axis")?;
                    let (z, _) = self.animated_vector("the image of the z axis")?;
                    let translation = if self.next_starts_number()? {
                        self.animated_vector("the translation")?.0
                    } else {
                        [0.0; 3].map(TimeExpr::Constant)
                    };
                    match (
                        constant_vector(&x),
                        constant_vector(&y),
                        constant_vector(&z),
                        constant_vector(&translation),
                    ) {
                        (Some(x), Some(y), Some(z), Some(t)) => {
                            Ok(Transform::from_axis_images(x, y, z, t))
                        }
                        _ => {
                            let [x0, x1, x2] = x;
                            let [y0, y1, y2] = y;
                            let [z0, z1, z2] = z;
                            let [t0, t1, t2] = translation;
                            Err(TransformStep::Matrix(Box::new([
                                x0, x1, x2, y0, y1, y2, z0, z1, z2, t0, t1, t2,
                            ])))
                        }
                    }
                }
                _ => unreachable!("TRANSFORMS lists {word}"),
            };
            match next {
                Ok(constant) => {
                    fixed = fixed.then(&constant);
                    if fixed.inverse().is_none() {
                        return Err(Error::scene(
                            &location,
                            "the transforms so far make a singular matrix (the object would be flat)",
                        ));
                    }
                }
                Err(animated) => {
                    if !fixed.is_identity() {
                        steps.push(TransformStep::Fixed(fixed));
                    }
                    fixed = Transform::IDENTITY;
                    steps.push(animated);
                }
            }
        }
        if steps.is_empty() {
            return Ok((fixed, None));
        }
        if !fixed.is_identity() {
            steps.push(TransformStep::Fixed(fixed));
        }
        let motion = AnimatedTransform { steps };
        // Singular at time 0 is allowed (a scale growing from zero); the
        // builder checks the times it renders.
        let at_zero = motion.at(0.0, 0.0).unwrap_or(Transform::IDENTITY);
        Ok((at_zero, Some(motion)))
    }

    /// Three animated numbers.
    fn animated_vector(&mut self, what: &str) -> Result<([TimeExpr; 3], SourceLocation)> {
        let (x, location) = self.animated_number(what)?;
        let (y, _) = self.animated_number(what)?;
        let (z, _) = self.animated_number(what)?;
        Ok(([x, y, z], location))
    }

    /// `object [SURFACE] NAME`.
    fn parse_instance(&mut self, location: SourceLocation) -> Result<ObjectDesc> {
        let first = self.peek()?.clone();
        let first_word = first.word().map(str::to_string);
        let second_is_name = self
            .peek_nth(1)?
            .word()
            .is_some_and(|w| !is_rayshade_keyword(w));
        let plain = match &first_word {
            Some(w) if self.named_objects.contains_key(w) => !second_is_name,
            Some(w) => {
                !(w == "cursurf"
                    || SURFACE_PROPERTIES.contains(&w.as_str())
                    || (self.surface_names.contains_key(w) && second_is_name)
                    || (w == "glossy" || w == "frosted"))
            }
            None => true,
        };
        let surface = if plain {
            self.applied_surfaces.last().copied().flatten()
        } else {
            self.parse_surface_spec(Following::NoNumbers)?
                .map(|spec| self.add_surface_spec(spec))
        };
        let token = self.advance()?;
        let name = match token.kind {
            TokenKind::Word(name) => name,
            other => {
                return Err(Error::scene(
                    &token.location,
                    format!("expected the name of an object to instance, found {other}"),
                ))
            }
        };
        let Some(object) = self.named_objects.get(&name).cloned() else {
            let suggestion = did_you_mean(&name, self.named_objects.keys().map(String::as_str));
            return Err(Error::scene(
                &token.location,
                format!(
                    "no object named '{name}' is defined{}",
                    suggestion_suffix(suggestion)
                ),
            ));
        };
        Ok(ObjectDesc::new(
            ShapeDesc::Instance { name, object },
            surface,
            location,
        ))
    }

    /// Rayshade's `Aggregate`: `list`, `grid NX NY NZ` or a CSG keyword, then
    /// definitions up to `end`.
    fn parse_aggregate(
        &mut self,
        keyword: &str,
        location: SourceLocation,
        depth: usize,
    ) -> Result<ObjectDesc> {
        if depth >= MAX_NESTING {
            return Err(Error::scene(
                &location,
                format!("aggregates nested more than {MAX_NESTING} deep"),
            ));
        }
        if keyword == "grid" {
            let mut voxels = 1u64;
            for axis in ["x", "y", "z"] {
                let count =
                    self.expect_count(&format!("the grid's voxel count in {axis}"), 1, 100_000)?;
                voxels *= u64::from(count);
            }
            // The voxels are not built (the BVH serves grids), but Rayshade
            // allocated them: a grid it could never have rendered is a mistake.
            if voxels > MAX_GRID_VOXELS {
                return Err(Error::scene(
                    &location,
                    format!("a grid of {voxels} voxels is too large (at most {MAX_GRID_VOXELS})"),
                ));
            }
        }
        // The aggregate's own applysurf level (Rayshade's `SurfPush(NULL)`).
        self.applied_surfaces.push(None);
        let children = self.parse_aggregate_body(keyword, &location, depth);
        self.applied_surfaces.pop();
        let children = children?;
        // The aggregate itself takes the surface applied around it.
        let surface = self.applied_surfaces.last().copied().flatten();
        let shape = match keyword {
            "list" | "grid" => ShapeDesc::List { children },
            csg => {
                let operation = match csg {
                    "union" => CsgOperation::Union,
                    "intersect" => CsgOperation::Intersection,
                    _ => CsgOperation::Difference,
                };
                if children.len() < 2 {
                    return Err(Error::scene(
                        &location,
                        format!(
                            "'{csg}' needs at least two objects, this one has {}",
                            children.len()
                        ),
                    ));
                }
                ShapeDesc::Csg {
                    operation,
                    children,
                }
            }
        };
        Ok(ObjectDesc::new(shape, surface, location))
    }

    fn parse_aggregate_body(
        &mut self,
        keyword: &str,
        start: &SourceLocation,
        depth: usize,
    ) -> Result<Vec<ObjectDesc>> {
        let mut children = Vec::new();
        loop {
            let token = self.advance()?;
            let location = token.location.clone();
            match token.kind {
                TokenKind::Word(w) if w == "end" => return Ok(children),
                TokenKind::Word(w) if w == "surface" => self.parse_surface_definition(location)?,
                TokenKind::Word(w) if w == "applysurf" => self.parse_applysurf()?,
                TokenKind::Word(w) if starts_object_statement(&w) => {
                    if let Some(child) = self.parse_object_statement(&w, location, depth + 1)? {
                        children.push(child);
                    }
                }
                TokenKind::Eof => {
                    return Err(Error::scene(
                        start,
                        format!("'{keyword}' is not closed by 'end'"),
                    ))
                }
                other => {
                    let suggestion = match &other {
                        TokenKind::Word(w) => did_you_mean(
                            w,
                            PRIMITIVES
                                .iter()
                                .chain(AGGREGATES)
                                .chain(&["end", "object", "name", "surface", "applysurf"])
                                .copied(),
                        ),
                        _ => None,
                    };
                    return Err(Error::scene(
                        &location,
                        format!(
                            "expected an object, 'surface', 'applysurf', 'name' or 'end' \
                             inside '{keyword}', found {other}{}",
                            suggestion_suffix(suggestion)
                        ),
                    ));
                }
            }
        }
    }

    fn parse_primitive(&mut self, keyword: &str, location: SourceLocation) -> Result<ObjectDesc> {
        let following = match keyword {
            "sphere" => Following::NumberCounts(&[4]),
            "disc" | "cylinder" => Following::NumberCounts(&[7]),
            "box" | "plane" => Following::NumberCounts(&[6]),
            "cone" => Following::NumberCounts(&[8]),
            "torus" => Following::NumberCounts(&[8]),
            "triangle" => Following::NumberCounts(&[9, 18]),
            "triangleuv" => Following::NumberCounts(&[24]),
            "blob" => Following::OnePlusFives,
            "heightfield" => Following::NoNumbers,
            _ => Following::Triples,
        };
        // `heightfield [SURFACE] FILE` (`yacc.y`: `HeightField`): a lone word is
        // the file; a word followed by a second file name is a surface name.
        let file_comes_first = keyword == "heightfield" && self.next_is_lone_file_name()?;
        let surface = match if file_comes_first {
            None
        } else {
            self.parse_surface_spec(following)?
        } {
            Some(spec) => Some(self.add_surface_spec(spec)),
            None => self.applied_surfaces.last().copied().flatten(),
        };
        let shape = match keyword {
            "sphere" => {
                let radius = self.expect_number("the sphere's radius")?;
                let center = self.expect_vector("the sphere's center")?;
                ShapeDesc::Sphere { center, radius }
            }
            "triangle" => self.parse_triangle()?,
            "triangleuv" => self.parse_triangle_uv()?,
            "poly" | "polygon" => self.parse_polygon(&location)?,
            "plane" => ShapeDesc::Plane {
                point: self.expect_vector("a point of the plane")?,
                normal: self.expect_vector("the plane's normal")?,
            },
            "disc" => {
                let radius = self.expect_number("the disc's radius")?;
                let center = self.expect_vector("the disc's center")?;
                let normal = self.expect_vector("the disc's normal")?;
                ShapeDesc::Disc {
                    center,
                    normal,
                    radius,
                }
            }
            "box" => ShapeDesc::Box {
                corner_a: self.expect_vector("the box's first corner")?,
                corner_b: self.expect_vector("the box's second corner")?,
            },
            "cylinder" => {
                let radius = self.expect_number("the cylinder's radius")?;
                let bottom = self.expect_vector("the cylinder's bottom")?;
                let top = self.expect_vector("the cylinder's top")?;
                ShapeDesc::Cylinder {
                    radius,
                    bottom,
                    top,
                }
            }
            "cone" => {
                let base_radius = self.expect_number("the cone's base radius")?;
                let base = self.expect_vector("the cone's base")?;
                let apex_radius = self.expect_number("the cone's apex radius")?;
                let apex = self.expect_vector("the cone's apex")?;
                ShapeDesc::Cone {
                    base_radius,
                    base,
                    apex_radius,
                    apex,
                }
            }
            "torus" => {
                let swept_radius = self.expect_number("the torus's swept radius")?;
                let tube_radius = self.expect_number("the torus's tube radius")?;
                let center = self.expect_vector("the torus's center")?;
                let up = self.expect_vector("the torus's up vector")?;
                ShapeDesc::Torus {
                    swept_radius,
                    tube_radius,
                    center,
                    up,
                }
            }
            "blob" => self.parse_blob()?,
            "heightfield" => {
                let (name, _) = self.expect_file_name("the height field")?;
                ShapeDesc::Heightfield {
                    path: self.resolve_path(&name),
                }
            }
            _ => unreachable!("PRIMITIVES lists {keyword}"),
        };
        Ok(ObjectDesc::new(shape, surface, location))
    }

    /// Three vertices, or three vertices each followed by its normal.
    fn parse_triangle(&mut self) -> Result<ShapeDesc> {
        let first = self.expect_vector("the triangle's first vertex")?;
        let second = self.expect_vector("the triangle's second point")?;
        let third = self.expect_vector("the triangle's third point")?;
        if !self.next_starts_number()? {
            return Ok(ShapeDesc::Triangle {
                vertices: [first, second, third],
                normals: None,
                uvs: None,
            });
        }
        // The points read were p1 n1 p2; n2 p3 n3 follow.
        let n2 = self.expect_vector("the triangle's second normal")?;
        let p3 = self.expect_vector("the triangle's third vertex")?;
        let n3 = self.expect_vector("the triangle's third normal")?;
        Ok(ShapeDesc::Triangle {
            vertices: [first, third, p3],
            normals: Some([second, n2, n3]),
            uvs: None,
        })
    }

    fn parse_triangle_uv(&mut self) -> Result<ShapeDesc> {
        let mut vertices = [Default::default(); 3];
        let mut normals = [Default::default(); 3];
        let mut uvs = [Vec2::default(); 3];
        for (i, ordinal) in ["first", "second", "third"].iter().enumerate() {
            vertices[i] = self.expect_vector(&format!("the triangle's {ordinal} vertex"))?;
            normals[i] = self.expect_vector(&format!("the triangle's {ordinal} normal"))?;
            let what = format!("the triangle's {ordinal} (u, v)");
            let (u, _) = self.number_or_error("2 numbers", &what)?;
            let (v, _) = self.number_or_error("2 numbers", &what)?;
            uvs[i] = Vec2::new(u, v);
        }
        Ok(ShapeDesc::Triangle {
            vertices,
            normals: Some(normals),
            uvs: Some(uvs),
        })
    }

    /// Whether the next token is a file name not followed by another one.
    fn next_is_lone_file_name(&mut self) -> Result<bool> {
        let is_file_name = |kind: &TokenKind| match kind {
            TokenKind::Word(w) => !is_rayshade_keyword(w),
            TokenKind::Path(_) => true,
            _ => false,
        };
        if !is_file_name(&self.peek_nth(0)?.kind) {
            return Ok(false);
        }
        Ok(!is_file_name(&self.peek_nth(1)?.kind))
    }

    /// `THRESHOLD` then metaballs, each `STRENGTH RADIUS X Y Z`, while numbers follow.
    fn parse_blob(&mut self) -> Result<ShapeDesc> {
        let (threshold, _) = self.number_or_error("a number", "the blob's threshold")?;
        let mut metaballs = Vec::new();
        while self.next_starts_number()? {
            let (strength, _) = self.number_or_error("a number", "a metaball's strength")?;
            let radius = self.expect_non_negative("a metaball's radius")?;
            let center = self.expect_vector("a metaball's center")?;
            metaballs.push(Metaball {
                strength,
                radius,
                center,
            });
        }
        // No metaballs: Rayshade warns and drops the blob; so does the builder.
        Ok(ShapeDesc::Blob {
            threshold,
            metaballs,
        })
    }

    fn parse_polygon(&mut self, location: &SourceLocation) -> Result<ShapeDesc> {
        let mut vertices = Vec::new();
        while self.next_starts_number()? {
            vertices.push(self.expect_vector("a polygon vertex")?);
        }
        // Fewer than 3 vertices: Rayshade warns ("Degenerate polygon") and
        // renders the rest; the builder drops it with a warning too.
        let _ = location;
        Ok(ShapeDesc::Polygon { vertices })
    }
}

/// The vector if all three numbers are constant.
fn constant_vector(v: &[TimeExpr; 3]) -> Option<Vec3> {
    Some(Vec3::new(
        v[0].constant()? as f32,
        v[1].constant()? as f32,
        v[2].constant()? as f32,
    ))
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use crate::geometry::test_util::{assert_vec_close, v};
    use crate::lang::parse_str;
    use crate::scene::description::{CsgOperation, SceneDescription, ShapeDesc};

    fn parse(source: &str) -> SceneDescription {
        parse_str(source, "t.ray", Path::new("")).unwrap()
    }

    fn error(source: &str) -> String {
        parse_str(source, "t.ray", Path::new(""))
            .unwrap_err()
            .to_string()
    }

    #[test]
    fn transforms_compose_in_file_order() {
        let scene = parse(
            "sphere 1 0 0 0 translate 1 0 0 rotate 0 0 1 90\n\
             sphere 1 0 0 0 rotate 0 0 1 90 translate 1 0 0\n",
        );
        let a = scene.objects[0].transform;
        let b = scene.objects[1].transform;
        assert_vec_close(a.apply_point(v(0.0, 0.0, 0.0)), v(0.0, 1.0, 0.0), 1e-6);
        assert_vec_close(b.apply_point(v(0.0, 0.0, 0.0)), v(1.0, 0.0, 0.0), 1e-6);
        assert_vec_close(a.apply_point(v(1.0, 0.0, 0.0)), v(0.0, 2.0, 0.0), 1e-6);
    }

    #[test]
    fn transform_statement_takes_axis_images_and_translation() {
        let scene = parse("sphere 1 0 0 0 transform 0 1 0  -1 0 0  0 0 1  5 6 7\n");
        let t = scene.objects[0].transform;
        assert_vec_close(t.apply_point(v(1.0, 0.0, 0.0)), v(5.0, 7.0, 7.0), 1e-6);
        let scene = parse("sphere 1 0 0 0 transform 2 0 0 0 2 0 0 0 2\n");
        assert_vec_close(
            scene.objects[0].transform.apply_point(v(1.0, 1.0, 1.0)),
            v(2.0, 2.0, 2.0),
            1e-6,
        );
    }

    #[test]
    fn texture_transforms_are_kept_beside_their_texture() {
        let scene = parse(
            "surface m diffuse 1 0 0\n\
             plane 0 0 0 0 0 1 scale 2 2 2 texture brick m 1 1 0.1 translate 0 0 3\n",
        );
        let o = &scene.objects[0];
        assert_eq!(o.textures.len(), 1);
        assert_eq!(o.texture_transforms.len(), 1);
        assert_vec_close(o.texture_transforms[0].translation, v(0.0, 0.0, 3.0), 1e-6);
        assert_vec_close(
            o.transform.apply_point(v(1.0, 0.0, 0.0)),
            v(2.0, 0.0, 0.0),
            1e-6,
        );
    }

    #[test]
    fn new_primitives_follow_rayshade_argument_order() {
        let scene =
            parse("cylinder 0.5 0 0 0 0 0 2\ncone 1 0 0 0 0.25 0 0 3\ntorus 2 0.5 1 2 3 0 0 1\n");
        assert_eq!(
            scene.objects[0].shape,
            ShapeDesc::Cylinder {
                radius: 0.5,
                bottom: v(0.0, 0.0, 0.0),
                top: v(0.0, 0.0, 2.0)
            }
        );
        assert_eq!(
            scene.objects[1].shape,
            ShapeDesc::Cone {
                base_radius: 1.0,
                base: v(0.0, 0.0, 0.0),
                apex_radius: 0.25,
                apex: v(0.0, 0.0, 3.0)
            }
        );
        assert_eq!(
            scene.objects[2].shape,
            ShapeDesc::Torus {
                swept_radius: 2.0,
                tube_radius: 0.5,
                center: v(1.0, 2.0, 3.0),
                up: v(0.0, 0.0, 1.0)
            }
        );
    }

    #[test]
    fn aggregates_nest_and_surfaces_follow_the_applysurf_stack() {
        let scene = parse(
            "surface red diffuse 1 0 0\nsurface blue diffuse 0 0 1\n\
             applysurf red\n\
             list\n  sphere 1 0 0 0\n  applysurf blue\n  sphere 1 3 0 0\n\
               grid 2 2 2 sphere 1 6 0 0 end\nend translate 0 0 1\n\
             sphere 1 9 0 0\n",
        );
        let red = scene.objects[1].surface;
        assert!(red.is_some());
        let list = &scene.objects[0];
        assert_eq!(
            list.surface, red,
            "the list takes the surface applied around it"
        );
        let ShapeDesc::List { children } = &list.shape else {
            panic!("{:?}", list.shape)
        };
        assert_eq!(children.len(), 3);
        assert_eq!(children[0].surface, None, "inherits from the list");
        assert!(children[1].surface.is_some() && children[1].surface != red);
        assert!(matches!(children[2].shape, ShapeDesc::List { .. }));
        assert_vec_close(list.transform.translation, v(0.0, 0.0, 1.0), 1e-6);
    }

    #[test]
    fn named_objects_and_instances_in_both_forms() {
        let scene = parse(
            "surface red diffuse 1 0 0\n\
             name ball sphere 1 0 0 0\n\
             name pair list object ball object ball translate 3 0 0 end\n\
             object pair translate 0 0 5\n\
             object red ball\n",
        );
        assert_eq!(scene.objects.len(), 2, "definitions are not rendered");
        let ShapeDesc::Instance { name, object } = &scene.objects[0].shape else {
            panic!()
        };
        assert_eq!(name, "pair");
        assert!(matches!(object.shape, ShapeDesc::List { .. }));
        assert_eq!(scene.objects[1].surface.map(|s| s.0), Some(0));
    }

    #[test]
    fn csg_needs_two_objects() {
        let scene = parse("difference box -1 -1 -1 1 1 1 sphere 1.2 0 0 0 end\n");
        assert!(matches!(
            scene.objects[0].shape,
            ShapeDesc::Csg {
                operation: CsgOperation::Difference,
                ..
            }
        ));
        assert_eq!(
            error("union\n  sphere 1 0 0 0\nend\n"),
            "t.ray:1:1: 'union' needs at least two objects, this one has 1"
        );
    }

    #[test]
    fn what_rayshade_only_warns_about_is_a_warning() {
        let zero_axis = crate::lang::parse_str(
            "sphere 1 0 0 0 rotate 0 0 0 45\n",
            "t.ray",
            std::path::Path::new(""),
        )
        .unwrap();
        assert_eq!(zero_axis.warnings.len(), 1);
        assert_eq!(zero_axis.warnings[0].location.to_string(), "t.ray:1:23");
        assert!(
            crate::lang::parse_str("polygon 0 0 0 1 0 0\n", "t.ray", std::path::Path::new(""))
                .is_ok()
        );
    }

    #[test]
    fn located_errors() {
        assert_eq!(
            error("name ball sphere 1 0 0 0\nobject bal\n"),
            "t.ray:2:8: no object named 'bal' is defined (did you mean 'ball'?)"
        );
        assert_eq!(
            error("sphere 1 0 0 0 scale 1 0 1\n"),
            "t.ray:1:22: a scale factor of zero flattens the object (got 1 0 1)"
        );
        assert_eq!(
            error("translate 1 0 0\nsphere 1 0 0 0\n"),
            "t.ray:1:1: 'translate' must follow the object it transforms"
        );
        assert_eq!(
            error("list sphere 1 0 0 0\n"),
            "t.ray:1:1: 'list' is not closed by 'end'"
        );
        assert!(error("list spher 1 0 0 0 end\n").contains("(did you mean 'sphere'?)"));
        assert!(error("sphere 1 0 0 0 transform 1 0 0 0 1 0 0 0 0\n")
            .starts_with("t.ray:1:16: the transforms so far make a singular matrix"));
    }

    #[test]
    fn blob_and_heightfield() {
        let scene = parse(
            "surface s diffuse 1 0 0\n\
             blob s 0.5 1 2 0 0 0  0.5 1.5 1 2 3\n\
             blob 0.25 2 1 -1 -1 -1\n\
             heightfield s hills.hf translate 0 0 1\n",
        );
        match &scene.objects[0].shape {
            ShapeDesc::Blob {
                threshold,
                metaballs,
            } => {
                assert_eq!(*threshold, 0.5);
                assert_eq!(metaballs.len(), 2);
                assert_eq!((metaballs[1].strength, metaballs[1].radius), (0.5, 1.5));
                assert_vec_close(metaballs[1].center, v(1.0, 2.0, 3.0), 0.0);
            }
            other => panic!("{other:?}"),
        }
        assert!(scene.objects[0].surface.is_some());
        match &scene.objects[1].shape {
            ShapeDesc::Blob { metaballs, .. } => {
                assert_vec_close(metaballs[0].center, v(-1.0, -1.0, -1.0), 0.0)
            }
            other => panic!("{other:?}"),
        }
        match &scene.objects[2].shape {
            ShapeDesc::Heightfield { path } => assert_eq!(path, Path::new("hills.hf")),
            other => panic!("{other:?}"),
        }
        assert!(!scene.objects[2].transform.is_identity());
        assert_eq!(
            error("blob 0.5 1 -2 0 0 0\n"),
            "t.ray:1:12: a metaball's radius must not be negative (got -2)"
        );
    }
}
