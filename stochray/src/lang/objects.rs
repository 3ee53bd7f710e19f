//! Primitives (`yacc.y`: `Sphere Triangle Poly Plane Disc Box`, each
//! `tKEYWORD OptSurface ...`), followed by their textures.
//!
//! ```text
//! sphere   [SURFACE] RADIUS CENTER
//! triangle [SURFACE] P1 P2 P3                      flat
//! triangle [SURFACE] P1 N1 P2 N2 P3 N3             with vertex normals
//! triangleuv [SURFACE] P1 N1 U1 V1  P2 N2 U2 V2  P3 N3 U3 V3
//! poly[gon] [SURFACE] P1 P2 P3 ...                 three or more vertices
//! plane    [SURFACE] POINT NORMAL
//! disc     [SURFACE] RADIUS CENTER NORMAL
//! box      [SURFACE] CORNER1 CORNER2
//! ```
//!
//! An object that names no surface takes the one set by `applysurf`, if any.
//! Degenerate shapes (zero radius, collinear vertices, zero normals) are left
//! to the builder, which drops them with a warning as Rayshade does; a negative
//! radius is an error here.

use super::parser::Parser;
use super::surfaces::Following;
use super::token::TokenSource;
use crate::error::{Error, Result, SourceLocation};
use crate::math::Vec2;
use crate::scene::description::{ObjectDesc, ShapeDesc};

impl<S: TokenSource> Parser<S> {
    pub(super) fn parse_object(&mut self, keyword: &str, location: SourceLocation) -> Result<()> {
        let following = match keyword {
            "sphere" => Following::NumberCounts(&[4]),
            "disc" => Following::NumberCounts(&[7]),
            "box" | "plane" => Following::NumberCounts(&[6]),
            "triangle" => Following::NumberCounts(&[9, 18]),
            "triangleuv" => Following::NumberCounts(&[24]),
            _ => Following::Triples,
        };
        let surface = match self.parse_surface_spec(following)? {
            Some(spec) => Some(self.add_surface_spec(spec)),
            None => self.applied_surfaces.last().copied().flatten(),
        };
        let shape = match keyword {
            "sphere" => {
                let radius = self.expect_non_negative("the sphere's radius")?;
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
                let radius = self.expect_non_negative("the disc's radius")?;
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
            _ => unreachable!("parse_statement only sends primitives here, not {keyword}"),
        };
        // Rayshade's `TransTextObj`: the object's transforms come here, then
        // its textures. Transforms are not read yet; `translate` and friends
        // are reported where they stand by the statement loop.
        let textures = self.parse_textures()?;
        self.scene.objects.push(ObjectDesc {
            shape,
            surface,
            textures,
            location,
        });
        Ok(())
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

    fn parse_polygon(&mut self, location: &SourceLocation) -> Result<ShapeDesc> {
        let mut vertices = Vec::new();
        while self.next_starts_number()? {
            vertices.push(self.expect_vector("a polygon vertex")?);
        }
        if vertices.len() < 3 {
            return Err(Error::scene(
                location,
                format!(
                    "a polygon needs at least 3 vertices, this one has {}",
                    vertices.len()
                ),
            ));
        }
        Ok(ShapeDesc::Polygon { vertices })
    }
}
