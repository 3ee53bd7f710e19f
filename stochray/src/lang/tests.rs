//! Whole-file tests of the front end: a scene with every construct parsed to
//! the exact description, each kind of error with its message and place, and
//! property tests that no input panics.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use proptest::prelude::*;

use super::{parse_file, parse_str, rayshade_default_surface};
use crate::error::{Error, SourceLocation};
use crate::math::{Color, Vec2, Vec3};
use crate::scene::description::*;
use crate::shading::Surface;

fn parse(source: &str) -> Result<SceneDescription, Error> {
    parse_str(source, "t.ray", Path::new("scenes"))
}

fn error(source: &str) -> String {
    match parse(source) {
        Ok(scene) => panic!("expected an error, parsed {scene:?}"),
        Err(e @ Error::Scene { .. }) => e.to_string(),
        Err(other) => panic!("expected Error::Scene, got {other:?}"),
    }
}

fn v(x: f32, y: f32, z: f32) -> Vec3 {
    Vec3::new(x, y, z)
}

fn fixture_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/lang/every_construct.ray")
}

fn only_object(source: &str) -> (SceneDescription, ObjectDesc) {
    let scene = parse(source).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(scene.objects.len(), 1);
    let object = scene.objects[0].clone();
    (scene, object)
}

// ----- the realistic scene -----

#[test]
fn every_construct_parses_to_the_exact_description() {
    let path = fixture_path();
    let scene = parse_file(&path).unwrap_or_else(|e| panic!("{e}"));
    let file: Arc<str> = Arc::from(path.display().to_string());
    let at = |line, column| SourceLocation {
        file: file.clone(),
        line,
        column,
    };
    let dir = path.parent().unwrap();

    assert_eq!(
        scene.camera,
        CameraDesc {
            eye: v(0.0, -12.0, 3.0),
            look: v(0.0, 0.0, 0.5),
            up: Vec3::Z,
            hfov: 40.0,
            vfov: Some(30.0),
            aperture: 0.1,
            focal_dist: Some(11.5),
        }
    );
    assert_eq!(
        scene.render,
        RenderSettings {
            width: 640,
            height: 480,
            samples: 8,
            jitter: false,
            background: v(0.1, 0.2, 0.3),
            max_depth: 7,
            cutoff: v(0.01, 0.02, 0.03),
            outfile: Some("chrome.png".to_string()),
        }
    );
    assert_eq!(scene.ambient, Color::splat(0.5));

    let light = |color, kind, casts_shadows, line| LightDesc {
        color,
        kind,
        casts_shadows,
        location: at(line, 1),
    };
    assert_eq!(
        scene.lights,
        vec![
            light(
                Color::ONE,
                LightKind::Point {
                    position: v(10.0, -10.0, 10.0)
                },
                true,
                21
            ),
            light(
                v(0.8, 0.9, 1.0),
                LightKind::Directional {
                    direction: v(1.0, -1.0, 1.0)
                },
                false,
                22
            ),
            light(
                Color::ONE,
                LightKind::Extended {
                    position: v(-5.0, -5.0, 8.0),
                    radius: 2.0
                },
                true,
                23
            ),
            light(
                Color::ONE,
                LightKind::Spot {
                    position: v(0.0, 0.0, 10.0),
                    target: Vec3::ZERO,
                    exponent: 4.0,
                    // Five arguments: Rayshade's angles 0 and 0 (a dark spot).
                    cone: Some((0.0, 0.0))
                },
                true,
                24
            ),
            light(
                Color::ONE,
                LightKind::Spot {
                    position: v(0.0, 0.0, 10.0),
                    target: Vec3::ZERO,
                    exponent: 8.0,
                    cone: Some((10.0, 20.0))
                },
                true,
                25
            ),
            light(
                Color::splat(2.0),
                LightKind::Area {
                    corner: v(-1.0, -1.0, 9.0),
                    u_edge: v(2.0, 0.0, 0.0),
                    u_samples: 4,
                    v_edge: v(0.0, 2.0, 0.0),
                    v_samples: 2,
                },
                true,
                26
            ),
        ]
    );

    let chrome = Surface {
        ambient: Color::splat(0.05),
        diffuse: Color::splat(0.1),
        specular: Color::splat(0.9),
        specpow: 30.0,
        reflect: 0.8,
        glossy: Some(None),
        ..Surface::default()
    };
    let glass = Surface {
        specular: Color::splat(0.2),
        specpow: 60.0,
        transp: 0.9,
        body: v(0.95, 0.97, 1.0),
        index: 1.5,
        statten: 0.9,
        frosted: Some(500.0),
        ..Surface::default()
    };
    let screen_door = Surface {
        diffuse: Color::splat(0.5),
        translucency: 0.4,
        translu_color: v(0.8, 0.7, 0.6),
        translu_exponent: 20.0,
        noshadow: true,
        ..Surface::default()
    };
    let mirror = Surface {
        glossy: Some(Some(100.0)),
        reflect: 1.0,
        ..chrome.clone()
    };
    let mortar = Surface {
        diffuse: v(0.8, 0.8, 0.75),
        ..Surface::default()
    };
    let red = Surface {
        diffuse: v(0.9, 0.1, 0.1),
        ..Surface::default()
    };
    let dull_chrome = Surface {
        specular: Color::splat(0.5),
        ..chrome.clone()
    };
    let green_glass = Surface {
        diffuse: v(0.0, 1.0, 0.0),
        ..glass.clone()
    };
    let surfaces: Vec<(Option<&str>, &Surface, SourceLocation)> = scene
        .surfaces
        .iter()
        .map(|s| (s.name.as_deref(), &s.surface, s.location.clone()))
        .collect();
    assert_eq!(
        surfaces,
        vec![
            (Some("black"), &Surface::default(), at(28, 1)),
            (Some("chrome"), &chrome, at(29, 1)),
            (Some("glass"), &glass, at(36, 1)),
            (Some("screen-door"), &screen_door, at(40, 1)),
            (Some("mirror"), &mirror, at(42, 1)),
            (Some("mortar"), &mortar, at(43, 1)),
            (None, &red, at(47, 8)),
            (None, &dull_chrome, at(48, 8)),
            (None, &green_glass, at(66, 5)),
        ]
    );

    let id = SurfaceId;
    let object = |shape, surface, textures, line| ObjectDesc {
        textures,
        ..ObjectDesc::new(shape, surface, at(line, 1))
    };
    let sphere = |radius, center| ShapeDesc::Sphere { center, radius };
    let image = |file: &str| ImageTextureDesc {
        file: dir.join(file),
        component: None,
        range: (0.0, 1.0),
        smooth: false,
        textsurf: None,
        tile: (0.0, 0.0),
        mapping: Mapping::Uv,
        mode: TextureMode::Modulate,
    };
    let texture = |kind, line| TextureDesc {
        kind,
        location: at(line, 2),
    };
    let expected_objects = vec![
        object(sphere(1.0, v(-2.0, 0.0, 1.0)), Some(id(1)), vec![], 45),
        object(sphere(1.2, v(0.0, 0.0, 1.2)), Some(id(2)), vec![], 46),
        object(sphere(0.5, v(2.0, 0.0, 0.5)), Some(id(6)), vec![], 47),
        object(sphere(0.7, v(-0.5, 2.0, 0.7)), Some(id(7)), vec![], 48),
        object(
            ShapeDesc::Triangle {
                vertices: [v(-1.0, -1.0, 0.0), v(1.0, -1.0, 0.0), v(0.0, 1.0, 0.0)],
                normals: None,
                uvs: None,
            },
            None,
            vec![],
            50,
        ),
        object(
            ShapeDesc::Triangle {
                vertices: [v(-1.0, -1.0, 1.0), v(1.0, -1.0, 1.0), v(0.0, 1.0, 1.0)],
                normals: Some([v(0.0, 0.0, 1.0), v(0.0, 0.1, 1.0), v(0.1, 0.0, 1.0)]),
                uvs: None,
            },
            Some(id(4)),
            vec![],
            51,
        ),
        object(
            ShapeDesc::Triangle {
                vertices: [v(-50.0, -50.0, 0.0), v(50.0, -50.0, 0.0), v(0.0, 50.0, 0.0)],
                normals: Some([Vec3::Z; 3]),
                uvs: Some([
                    Vec2::new(0.0, 0.0),
                    Vec2::new(10.0, 0.0),
                    Vec2::new(5.0, 10.0),
                ]),
            },
            None,
            vec![
                texture(
                    TextureKind::Brick {
                        mortar: id(5),
                        brick_width: 0.25,
                        brick_height: 0.1,
                        mortar_width: 0.01,
                        mapping: Mapping::Uv,
                    },
                    59,
                ),
                texture(
                    TextureKind::Image(ImageTextureDesc {
                        component: Some(SurfaceComponent::Diffuse),
                        range: (0.5, 1.0),
                        smooth: true,
                        tile: (2.0, 3.0),
                        mode: TextureMode::Replace,
                        ..image("maps/dirt.ppm")
                    }),
                    60,
                ),
            ],
            55,
        ),
        object(
            ShapeDesc::Polygon {
                vertices: vec![
                    v(-1.0, 0.0, 0.0),
                    v(1.0, 0.0, 0.0),
                    v(1.0, 0.0, 1.0),
                    v(-1.0, 0.0, 1.0),
                ],
            },
            Some(id(2)),
            vec![],
            63,
        ),
        object(
            ShapeDesc::Plane {
                point: v(0.0, 0.0, -1.0),
                normal: Vec3::Z,
            },
            Some(id(2)),
            vec![],
            64,
        ),
        object(
            ShapeDesc::Disc {
                center: v(0.0, 0.0, 2.0),
                normal: Vec3::Z,
                radius: 0.5,
            },
            Some(id(2)),
            vec![],
            65,
        ),
        object(
            ShapeDesc::Box {
                corner_a: v(-1.0, -1.0, -1.0),
                corner_b: Vec3::ONE,
            },
            Some(id(8)),
            vec![
                texture(
                    TextureKind::Image(ImageTextureDesc {
                        textsurf: Some(id(4)),
                        ..image("wood.ppm")
                    }),
                    67,
                ),
                texture(
                    TextureKind::Image(ImageTextureDesc {
                        component: Some(SurfaceComponent::Bump),
                        ..image("../maps/bump.ppm")
                    }),
                    68,
                ),
            ],
            66,
        ),
    ];
    assert_eq!(scene.objects.len(), expected_objects.len());
    for (got, expected) in scene.objects.iter().zip(&expected_objects) {
        assert_eq!(got, expected);
    }
}

#[test]
fn defaults_when_the_file_sets_nothing() {
    let (scene, object) = only_object("sphere 1 0 0 0");
    assert_eq!(scene.camera, CameraDesc::default());
    assert_eq!(scene.render, RenderSettings::default());
    assert_eq!(scene.ambient, Color::ONE);
    assert!(scene.lights.is_empty());
    assert!(scene.surfaces.is_empty());
    assert_eq!(object.surface, None);
}

#[test]
fn rayshade_default_surface_matches_surfdef_c() {
    let surface = rayshade_default_surface();
    assert_eq!(surface.ambient, Color::splat(0.1));
    assert_eq!(surface.diffuse, Color::splat(0.6));
    assert_eq!(surface.specular, Color::splat(0.5));
    assert_eq!(surface.specpow, 12.0);
    assert_eq!(surface.translu_exponent, 12.0);
    assert_eq!(surface.body, Color::ONE);
    assert_eq!(surface.index, 1.0);
    assert_eq!(
        (surface.reflect, surface.transp, surface.translucency),
        (0.0, 0.0, 0.0)
    );
    assert_eq!(surface.statten, 1.0);
    assert!(!surface.noshadow);
}

// ----- numbers and columns -----

#[test]
fn numbers_lex_and_fold_their_signs() {
    let (_, object) = only_object("sphere 1e-3 .5 -2 +3");
    assert_eq!(
        object.shape,
        ShapeDesc::Sphere {
            radius: 0.001,
            center: v(0.5, -2.0, 3.0)
        }
    );
    // A sign may be separated from its number, as in Rayshade's grammar.
    let (_, object) = only_object("sphere 2 - 1 + 1 5.");
    assert_eq!(
        object.shape,
        ShapeDesc::Sphere {
            radius: 2.0,
            center: v(-1.0, 1.0, 5.0)
        }
    );
}

#[test]
fn columns_count_characters_after_tabs_and_multibyte_text() {
    assert_eq!(
        error("/* é€ */\tspheer 1 0 0 0"),
        "t.ray:1:10: unknown keyword 'spheer' (did you mean 'sphere'?)"
    );
    assert_eq!(
        error("sphere 1 0 0 0\n\t\tbox 0 0 0 1 1 é"),
        "t.ray:2:17: expected 3 numbers for the box's second corner, found 'é'"
    );
}

// ----- errors -----

#[test]
fn unknown_keyword() {
    assert_eq!(
        error("sphere 1 0 0 0\nspheer 1 0 0 0"),
        "t.ray:2:1: unknown keyword 'spheer' (did you mean 'sphere'?)"
    );
    assert_eq!(
        error("frobnicate"),
        "t.ray:1:1: unknown keyword 'frobnicate'"
    );
    assert_eq!(
        error("eyep 0 0 0\n  jitter"),
        "t.ray:2:3: 'jitter' cannot start a statement"
    );
    assert_eq!(
        error("sphere 1 0 0 0 diffuse 1 0 0"),
        "t.ray:1:16: 'diffuse' cannot start a statement; surface properties follow \
         'surface NAME' or an object's keyword"
    );
}

#[test]
fn missing_argument_at_end_of_file() {
    assert_eq!(
        error("sphere 1 0 0"),
        "t.ray:1:13: expected 3 numbers for the sphere's center, found end of file"
    );
    assert_eq!(
        error("light 1 point 0 0 0\nlight"),
        "t.ray:2:6: expected 1 or 3 numbers for the light's intensity, found end of file"
    );
    assert_eq!(
        error("sphere 1 0 0 0 texture image"),
        "t.ray:1:29: expected a file name for the image texture, found end of file"
    );
}

#[test]
fn non_numeric_argument() {
    assert_eq!(
        error("sphere 1 0 x 0"),
        "t.ray:1:12: expected 3 numbers for the sphere's center, found 'x'"
    );
    assert_eq!(
        error("screen 640 big"),
        "t.ray:1:12: expected a number for the image height, found 'big'"
    );
    assert_eq!(
        error("fov ,"),
        "t.ray:1:5: expected a number for the horizontal field of view, found ','"
    );
    assert_eq!(
        error("sphere 1 0 0 0 1"),
        "t.ray:1:16: expected a statement, found number 1 (too many numbers for the statement before?)"
    );
}

#[test]
fn undefined_surface_suggests_the_nearest_name() {
    assert_eq!(
        error("surface chrome diffuse 1 1 1\nsphere chrom 1 0 0 0"),
        "t.ray:2:8: unknown surface 'chrom' (did you mean 'chrome'?)"
    );
    assert_eq!(
        error("sphere difuse 1 0 0 1 0 0 0"),
        "t.ray:1:8: unknown surface 'difuse' (did you mean 'diffuse'?)"
    );
    assert_eq!(
        error("sphere blue 1 0 0 0"),
        "t.ray:1:8: unknown surface 'blue'"
    );
    assert_eq!(
        error("sphere 1 0 0 0 texture image a.ppm textsurf nope"),
        "t.ray:1:45: unknown surface 'nope'"
    );
}

#[test]
fn negative_radius_is_left_to_the_builder() {
    // Rayshade reads any number and drops the object with a warning
    // ("Degenerate sphere"); generators print -0.000000088 for a zero radius.
    assert!(parse("sphere -1 0 0 0").is_ok());
    assert!(parse("disc (0 - 2) 0 0 0 0 0 1").is_ok());
    assert!(parse("cylinder -1e-7 0 0 0 0 0 1").is_ok());
    // Rayshade 4.0.6 renders a negative extended light's radius as its
    // magnitude (its jitter runs over [-r, r]): measured 52.1 dB between
    // Rayshade's -0.5 and stochray's 0.5.
    let lights = parse("light 1 extended -1 0 0 0\nsphere 1 0 0 0")
        .unwrap()
        .lights;
    assert!(lights
        .iter()
        .any(|l| matches!(l.kind, LightKind::Extended { radius, .. } if radius == 1.0)));
    // Zero is degenerate, not an error: the builder drops it with a warning.
    assert!(parse("sphere 0 0 0 0").is_ok());
}

/// Rayshade reads numbers in double and renders the file; measured on
/// Rayshade 4.0.6 (64×48 probes with a sphere and a floor): a sphere of
/// radius 1e39, 1e38 or 1e20 standing in front of the eye, one at 1e39 or
/// 1e300, a `translate` or `scale` by 1e39 or 1e40, a cylinder 1e39 long:
/// every pixel is as without the object. stochray leaves such an object out,
/// with one warning at the number, and keeps the rest.
#[test]
fn an_object_past_f32_range_is_dropped_with_one_warning() {
    let source = "sphere 1 0 0 0\n\
                  sphere 1e39 3 0 0\n\
                  sphere 1 1e300 0 0 translate 1 1e39 1e40\n\
                  list sphere 1 0 0 0 sphere 1 3 0 0 scale 1e40 1e40 1e40 end\n\
                  sphere 1 0 0 (1e300 * 1e300)\n";
    let scene = parse(source).unwrap();
    let spheres = |objects: &[ObjectDesc]| {
        objects
            .iter()
            .filter(|o| matches!(o.shape, ShapeDesc::Sphere { .. }))
            .count()
    };
    assert_eq!(scene.objects.len(), 5);
    assert_eq!(spheres(&scene.objects), 1);
    // The list keeps its first sphere and loses the scaled one.
    let ShapeDesc::List { children, .. } = &scene.objects[3].shape else {
        panic!("not a list: {:?}", scene.objects[3].shape);
    };
    assert_eq!(spheres(children), 1);
    assert_eq!(children.len(), 2);
    // One warning per object, at its first number past the range.
    let places: Vec<String> = scene
        .warnings
        .iter()
        .map(|w| w.location.to_string())
        .collect();
    assert_eq!(
        places,
        ["t.ray:2:8", "t.ray:3:10", "t.ray:4:42", "t.ray:5:14"]
    );
    assert!(
        scene.warnings[0].message.contains("1e39"),
        "{}",
        scene.warnings[0].message
    );
    assert!(
        scene.warnings[3].message.contains("inf"),
        "{}",
        scene.warnings[3].message
    );
    // A named body is dropped the same way, and its instance then shows nothing.
    let named = parse("name big sphere 1e39 0 0 0\nobject big\nsphere 1 0 0 0").unwrap();
    assert_eq!(named.warnings.len(), 1);
    assert_eq!(named.warnings[0].location.to_string(), "t.ray:1:17");
}

#[test]
fn a_flood_of_far_objects_gives_a_few_warnings() {
    let mut source = String::from("sphere 1 0 0 0\n");
    for _ in 0..1000 {
        source.push_str("sphere 1e39 0 0 0\n");
    }
    let scene = parse(&source).unwrap();
    assert_eq!(scene.warnings.len(), 9);
    assert_eq!(
        scene.warnings[8].message,
        "and 992 more objects with numbers past f32's range left out"
    );
    assert_eq!(scene.warnings[8].location.to_string(), "t.ray:1001:8");
}

/// Outside objects a number past f32 is refused, with its place: Rayshade
/// casts `screen 1e39` to an int, and a camera or light there is no picture.
#[test]
fn numbers_past_f32_outside_objects_are_refused() {
    assert_eq!(
        error("eyep 0 -1e39 0\nsphere 1 0 0 0"),
        "t.ray:1:8: the eye position is past the range of numbers stochray computes with \
         (-1e39; at most about 3.4e38)"
    );
    // Tiny numbers are only tiny: a sphere of radius 1e-320 is Rayshade's
    // "Degenerate sphere", left to the builder.
    assert!(parse("sphere 1e-320 0 0 0").is_ok());
}

/// Where Rayshade's doubles render a number past f32 (measured with Rayshade
/// 4.0.6: a box or triangle with corners at ±1e39 is a floor, a light of
/// 1e39 whitens what it lights, `aperture 1e39` renders black as `1e30`
/// does, `focaldist` and `eyesep` of 1e39 render), stochray takes 1e30, with
/// one warning per statement; `maxdepth` past 1000 is 1000.
#[test]
fn numbers_past_f32_that_rayshade_renders_are_clamped() {
    let d = parse(
        "box -1e39 -1e39 -1 1e39 1e39 0\ntriangle -1e39 -1e39 0 1e39 -1e39 0 0 1e39 0\n\
         light 1e39 point 0 0 10\naperture 1e39\nfocaldist -1e300\neyesep 1e39\n\
         maxdepth 100000\n",
    )
    .unwrap();
    match &d.objects[0].shape {
        ShapeDesc::Box { corner_a, corner_b } => {
            assert_eq!(*corner_a, Vec3::new(-1e30, -1e30, -1.0));
            assert_eq!(*corner_b, Vec3::new(1e30, 1e30, 0.0));
        }
        other => panic!("{other:?}"),
    }
    match &d.objects[1].shape {
        ShapeDesc::Triangle { vertices, .. } => assert_eq!(vertices[2].y, 1e30),
        other => panic!("{other:?}"),
    }
    assert_eq!(d.lights[0].color, Color::splat(1e30));
    assert_eq!(d.camera.aperture, 1e30);
    assert_eq!(d.camera.focal_dist, Some(-1e30));
    assert_eq!(d.image.eyesep, Some(1e30));
    assert_eq!(d.render.max_depth, 1000);
    let lines: Vec<u32> = d.warnings.iter().map(|w| w.location.line).collect();
    assert_eq!(lines, [1, 2, 3, 4, 5, 6, 7], "{:?}", d.warnings);
    assert!(
        d.warnings[0].message.contains("-1e39"),
        "{}",
        d.warnings[0].message
    );
    // Within 1e30 nothing changes; past double's range it is still an error.
    assert_eq!(parse("box -1e29 0 0 1 1 1\n").unwrap().warnings.len(), 0);
    assert!(error("light 1e400 point 0 0 10\nsphere 1 0 0 0").starts_with("t.ray:1:7: "));
}

/// Rayshade's `ScalePropagate` stops at a factor within 1e-5 of zero
/// ("Degenerate scale", measured: `scale 1e-6 1 1` and `scale 1e-39 ...`
/// stop Rayshade 4.0.6; `scale 0.000011 1 1` renders).
#[test]
fn a_scale_under_1e5_is_refused_as_rayshade_stops() {
    assert_eq!(
        error("sphere 1 0 0 0 scale 1e-6 1 1"),
        "t.ray:1:22: degenerate scale 0.000001 1 1: Rayshade 4.0 stops at a factor smaller than 1e-5"
    );
    assert!(
        error("sphere 1 0 0 0 scale 1e-39 1e-39 1e-39").starts_with("t.ray:1:22: degenerate scale")
    );
    assert!(error("sphere 1 0 0 0 scale 1 -9e-6 1").starts_with("t.ray:1:22: degenerate scale"));
    assert!(parse("sphere 1 0 0 0 scale 0.000011 1 1").is_ok());
    assert!(parse("sphere 1 0 0 0 scale -1 1 1").is_ok());
}

#[test]
fn no_objects_in_scene() {
    assert_eq!(error(""), "t.ray:1:1: no objects in scene");
    assert_eq!(error("/* nothing */\n\n"), "t.ray:3:1: no objects in scene");
    assert_eq!(
        error("eyep 0 -10 0\nlight 1 point 0 0 10\nsurface red diffuse 1 0 0\n"),
        "t.ray:4:1: no objects in scene"
    );
}

/// The scene's warnings as printed, `file:line:column: warning: message`.
fn warnings(source: &str) -> Vec<String> {
    let scene = parse(source).unwrap_or_else(|e| panic!("{e}"));
    scene.warnings.iter().map(|w| w.to_string()).collect()
}

/// A file that ends inside a comment: GNU cpp reports "unterminated
/// comment" and passes on what came before, which Rayshade 4.0.6 renders
/// (measured: the sphere before the comment drawn, exit status 0).
#[test]
fn a_comment_the_file_ends_in_is_a_warning() {
    let source = "sphere 1 0 0 0\n/* generated by plot 1.2\nsphere 2 0 0 0\n";
    assert_eq!(
        warnings(source),
        ["t.ray:2:1: warning: unterminated comment; it runs to the end of the file, as in cpp"]
    );
    assert_eq!(parse(source).unwrap().objects.len(), 1);
}

#[test]
fn print_writes_the_value_as_c_printf_does() {
    // Rayshade 4.0.6 prints "3.500000", "7.000000", "1.333333", "-2.000000"
    // for these (C's "%f"), while it reads the file.
    let source = "print 3.5\nprint (2*3+1)\ndefine a 4\nprint (a/3)\nprint -2\nsphere 1 0 0 0";
    assert_eq!(
        warnings(source),
        [
            "t.ray:1:1: warning: print: 3.500000",
            "t.ray:2:1: warning: print: 7.000000",
            "t.ray:4:1: warning: print: 1.333333",
            "t.ray:5:1: warning: print: -2.000000",
        ]
    );
    // Only at the top level: in a list Rayshade stops with a syntax error.
    assert!(parse("list print 1 sphere 1 0 0 0 end").is_err());
    assert_eq!(
        error("sphere 1 0 0 0\nprint (time)"),
        "t.ray:2:7: print cannot vary with time: only the arguments of translate, \
         scale, rotate and transform (and define) may use time, frame or linear"
    );
}

#[test]
fn a_spot_without_angles_is_dark_with_a_warning_at_it() {
    // Rayshade 4.0.6's grammar gives the five-argument spot the angles 0 and
    // 0 (yacc.y's `LightSpotCreate(..., $5, 0., 0.)`); the oracle draws a scene
    // lit only by it black.
    let source = "sphere 1 0 0 0\nlight 1 spot 0 0 8 0 0 0 2\nlight 1 spot 0 0 8 0 0 0 2 10 20";
    let scene = parse(source).unwrap_or_else(|e| panic!("{e}"));
    let cones: Vec<_> = scene
        .lights
        .iter()
        .map(|l| match l.kind {
            LightKind::Spot { cone, .. } => cone,
            _ => panic!("a spot"),
        })
        .collect();
    assert_eq!(cones, [Some((0.0, 0.0)), Some((10.0, 20.0))]);
    assert_eq!(
        warnings(source),
        [
            "t.ray:2:9: warning: a spot light without cone angles is dark in Rayshade 4.0 (its \
          cone is 0° wide); give INNER OUTER angles after the exponent for a lit cone"
        ]
    );
    // Six arguments (one angle) stop Rayshade with a syntax error at the next word.
    assert_eq!(
        error("light 1 spot 0 0 8 0 0 0 2 30\nsphere 1 0 0 0"),
        "t.ray:2:1: expected a number for the spotlight's outer angle, found 'sphere'"
    );
}

#[test]
fn null_characters_are_white_space_with_a_warning_per_line() {
    // GNU cpp: "null character(s) ignored" once per line, at the first NUL
    // outside a comment, and the NUL separates tokens (Rayshade then reads
    // `sphere 0.5 1 0 1`).
    let source =
        "sphere 1\0 0 0 0\nsphere 0.5\0\0 1 0 1 /* a\0b */\n\0\0\n/* x\0 */ sphere 0.2 -1 0 0\0\0";
    let scene = parse(source).unwrap_or_else(|e| panic!("{e}"));
    let radii: Vec<f32> = scene
        .objects
        .iter()
        .map(|o| match o.shape {
            ShapeDesc::Sphere { radius, .. } => radius,
            _ => panic!("a sphere"),
        })
        .collect();
    assert_eq!(radii, [1.0, 0.5, 0.2]);
    let at: Vec<String> = scene
        .warnings
        .iter()
        .map(|w| format!("{}: {}", w.location, w.message))
        .collect();
    assert_eq!(
        at,
        [
            "t.ray:1:9: null character(s) ignored",
            "t.ray:2:11: null character(s) ignored",
            "t.ray:3:1: null character(s) ignored",
            "t.ray:4:27: null character(s) ignored",
        ]
    );
}

/// Scenes went through cpp, and cpp strips `//` comments (see `preprocess.rs`).
#[test]
fn double_slash_starts_a_comment_as_in_cpp() {
    let (_, object) = only_object("sphere 1 0 0 0 // ball\n// sphere 2 0 0 0");
    assert_eq!(
        object.shape,
        ShapeDesc::Sphere {
            radius: 1.0,
            center: Vec3::ZERO
        }
    );
    assert_eq!(
        error("sphere 1 0 0 // 0\n"),
        "t.ray:2:1: expected 3 numbers for the sphere's center, found end of file"
    );
}

#[test]
fn invalid_values_are_located() {
    let cases = [
        ("samples 0\nsphere 1 0 0 0", "t.ray:1:9: the number of samples must be between 1 and 256 (got 0)"),
        ("screen 0 10", "t.ray:1:8: the image width must be between 1 and 32768 (got 0)"),
        ("maxdepth -1", "t.ray:1:10: the maximum depth must not be negative (got -1)"),
        ("fov 180", "t.ray:1:5: the horizontal field of view must be between 0 and 180 degrees (got 180)"),
        ("aperture -1", "t.ray:1:10: the aperture must not be negative (got -1)"),
        ("light 1 directional 0 0 0", "t.ray:1:21: a directional light needs a nonzero direction"),
        ("light 1 spot 1 1 1 1 1 1 2", "t.ray:1:14: a spotlight cannot point at its own position"),
        (
            "light 1 spot 0 0 0 1 1 1 2 30 20",
            "t.ray:1:28: the spotlight's inner angle (30) exceeds its outer angle (20)",
        ),
        ("light 1 area 0 0 0 1 0 0 0 0 1 0 2", "t.ray:1:26: the samples along the first edge must be between 1 and 256 (got 0)"),
        ("light 1 area 0 0 0 0 0 0 2 0 1 0 2", "t.ray:1:20: degenerate area light: an edge is shorter than 1e-5"),
        // Rayshade 4.0.6 stops here too ("Degenerate area light source."), and
        // renders an edge of 2e-5.
        ("light 1 area 0 0 0 1 0 0 2 0 8e-6 0 2", "t.ray:1:28: degenerate area light: an edge is shorter than 1e-5"),
        ("light 1 blinding 0 0 0", "t.ray:1:9: expected a light type (point, directional, extended, spot, area or ambient), found 'blinding'"),
        ("light 1 pont 0 0 0", "t.ray:1:9: expected a light type (point, directional, extended, spot, area or ambient), found 'pont' (did you mean 'point'?)"),
        ("surface sphere diffuse 1 0 0", "t.ray:1:9: expected a name for the surface, found 'sphere'"),
        ("surface glass transp 0.9 index 0", "t.ray:1:15: the index of refraction of a transparent surface must be positive (got 0)"),
        ("sphere glossy -1 1 0 0 0", "t.ray:1:15: the glossy exponent must not be negative (got -1)"),
        ("sphere 1 0 0 0 texture image a.ppm component shine", "t.ray:1:46: expected a surface component (ambient, diffuse, specular, specpow, reflect, transp, body, index or bump), found 'shine'"),
        ("sphere 1 0 0 0 texture image a.ppm mode multiply", "t.ray:1:41: expected 'modulate' or 'replace', found 'multiply'"),
        ("sphere 1 0 0 0 texture brik red 1 1 1", "t.ray:1:24: expected a texture type, found 'brik' (did you mean 'brick'?)"),
        ("sphere 1 0 0 0 texture brick diffuse 1 1 1 0 1 0.1", "t.ray:1:44: the brick width must be positive (got 0)"),
        ("texture image a.ppm", "t.ray:1:1: 'texture' must follow the object it applies to"),
        ("end", "t.ray:1:1: 'end' without a list, grid or CSG object to close"),
        (
            "light 1 ambient noshadow",
            "t.ray:1:17: 'noshadow' must end a light (other than an ambient one) or be a surface property",
        ),
        ("sphere 1 0 0 0 eyep 0 0 0 lookp 0 0 0", "t.ray:1:27: the eye point and the look point are the same"),
        ("sphere 1 0 0 0 eyep 0 0 -5 lookp 0 0 0", "t.ray:1:28: the up vector is parallel to the viewing direction"),
        ("sphere 1 0 0 0 $", "t.ray:1:16: expected a statement, found '$'"),
    ];
    for (source, expected) in cases {
        assert_eq!(error(source), expected, "for {source:?}");
    }
}

/// Rayshade's length tests on the view and light vectors, in its doubles
/// (measured with Rayshade 4.0.6): under 1e-5 it stops ("Invalid directional
/// light.", "Invalid spotlight specification.", "The view and up directions
/// are identical?"); lengths whose squares overflow f32 (1e20) it takes.
#[test]
fn view_and_light_vectors_are_measured_as_rayshade_measures_them() {
    for source in [
        "sphere 1 0 0 0 light 1 directional 1e-6 0 0",
        "sphere 1 0 0 0 light 1 spot 0 -5 5 0 -5 5.000001 10 20 30",
        "sphere 1 0 0 0 eyep 0 -10 0 lookp 0 0 0 up 1e-6 0 1e-6",
        "sphere 1 0 0 0 eyep 0 -10 0 lookp 0 -10 0.000001",
    ] {
        assert!(
            parse(source).is_err(),
            "{source:?} should stop as Rayshade stops"
        );
    }
    for source in [
        "sphere 1 0 0 0 light 1 directional 2e-5 0 0",
        "sphere 1 0 0 0 light 1 directional 1e20 -1e20 1e20",
        "sphere 1 0 0 0 light 1 spot 1e20 -1e20 1e20 0 0 0 20 10 20",
        "sphere 1 0 0 0 eyep 0 -10 0 lookp 0 0 0 up 1e20 0 1e20",
        "sphere 1 0 0 0 eyep 0 -10 0 lookp 0 1e20 0",
    ] {
        assert!(
            parse(source).is_ok(),
            "{source:?}: {:?}",
            parse(source).err()
        );
    }
    assert_eq!(
        error("sphere 1 0 0 0 light 1 directional 1e-6 0 0"),
        "t.ray:1:36: a directional light's direction must be at least 1e-5 long \
         (Rayshade 4.0 stops: \"Invalid directional light.\")"
    );
}

// ----- surfaces -----

#[test]
fn glossy_exponent_is_told_apart_from_the_objects_numbers() {
    let gloss_of = |source: &str| {
        let (scene, object) = only_object(source);
        scene.surface(object.surface.unwrap()).glossy
    };
    assert_eq!(gloss_of("sphere glossy 1 0 0 0"), Some(None));
    assert_eq!(gloss_of("sphere glossy 30 1 0 0 0"), Some(Some(30.0)));
    assert_eq!(
        gloss_of("sphere glossy 30 specpow 5 1 0 0 0"),
        Some(Some(30.0))
    );
    assert_eq!(gloss_of("sphere glossy (2*10) 1 0 0 0"), Some(Some(20.0)));
    assert_eq!(
        gloss_of("surface chrome reflect 1\nsphere chrome glossy 1 0 0 0"),
        Some(None)
    );
    assert_eq!(gloss_of("triangle glossy 0 0 0 1 0 0 0 1 0"), Some(None));
    assert_eq!(
        gloss_of("triangle glossy 7 0 0 0 1 0 0 0 1 0"),
        Some(Some(7.0))
    );
    assert_eq!(
        gloss_of("polygon glossy 0 0 0 1 0 0 0 1 0 1 1 0"),
        Some(None)
    );
    assert_eq!(
        gloss_of("polygon glossy 5 0 0 0 1 0 0 0 1 0"),
        Some(Some(5.0))
    );
    assert_eq!(
        gloss_of("surface s glossy 8\nsphere s 1 0 0 0"),
        Some(Some(8.0))
    );
    // The radius after an exponent-less glossy is still the radius.
    let (_, object) = only_object("sphere glossy 2 0 0 0");
    assert_eq!(
        object.shape,
        ShapeDesc::Sphere {
            radius: 2.0,
            center: Vec3::ZERO
        }
    );
}

#[test]
fn extension_words_stay_usable_as_surface_names() {
    let (scene, object) = only_object("surface glossy diffuse 1 0 0\nsphere glossy 1 0 0 0");
    let id = object.surface.unwrap();
    assert_eq!(
        scene.surfaces[id.0 as usize].name.as_deref(),
        Some("glossy")
    );
    assert_eq!(scene.surface(id).diffuse, v(1.0, 0.0, 0.0));
    assert_eq!(scene.surface(id).glossy, None);
    let (scene, object) = only_object("surface frosted\nsphere frosted frosted 2 1 0 0 0");
    assert_eq!(scene.surface(object.surface.unwrap()).frosted, Some(2.0));
}

#[test]
fn named_surfaces_copied_and_modified() {
    let source = "surface red diffuse 1 0 0 specpow 5\n\
                  surface red2 red\n\
                  sphere red specular 1 1 1 1 0 0 0";
    let (scene, object) = only_object(source);
    let red = scene.surface(SurfaceId(0)).clone();
    assert_eq!(scene.surface(SurfaceId(1)), &red);
    assert_eq!(scene.surfaces[1].name.as_deref(), Some("red2"));
    let modified = scene.surface(object.surface.unwrap());
    assert_eq!(
        modified,
        &Surface {
            specular: Color::ONE,
            ..red
        }
    );
    assert_eq!(scene.surfaces[2].name, None);
}

#[test]
fn a_redefined_surface_affects_only_later_uses() {
    let source =
        "surface s diffuse 1 0 0\nsphere s 1 0 0 0\nsurface s diffuse 0 1 0\nsphere s 1 3 0 0";
    let scene = parse(source).unwrap();
    let first = scene.objects[0].surface.unwrap();
    let second = scene.objects[1].surface.unwrap();
    assert_eq!(scene.surface(first).diffuse, v(1.0, 0.0, 0.0));
    assert_eq!(scene.surface(second).diffuse, v(0.0, 1.0, 0.0));
}

#[test]
fn applysurf_and_cursurf() {
    // Before any applysurf, `cursurf` is Rayshade's default surface.
    let (scene, object) = only_object("sphere cursurf 1 0 0 0");
    assert_eq!(
        scene.surface(object.surface.unwrap()),
        &rayshade_default_surface()
    );
    let (scene, object) = only_object("sphere cursurf reflect 0.5 1 0 0 0");
    assert_eq!(
        scene.surface(object.surface.unwrap()),
        &Surface {
            reflect: 0.5,
            ..rayshade_default_surface()
        }
    );
    // applysurf gives objects that name no surface that surface, and is what cursurf means
    // (the spheres apart: a copy in the same place would be hidden, `coincident.rs`).
    let source =
        "sphere 1 0 0 0\napplysurf diffuse 0 0 1\nsphere 1 3 0 0\nsphere cursurf 1 6 0 0\n\
                  surface red diffuse 1 0 0\napplysurf red\nsphere 1 9 0 0";
    let scene = parse(source).unwrap();
    let surfaces: Vec<Option<SurfaceId>> = scene.objects.iter().map(|o| o.surface).collect();
    assert_eq!(surfaces[0], None);
    assert_eq!(surfaces[1], surfaces[2]);
    assert_eq!(
        scene.surface(surfaces[1].unwrap()).diffuse,
        v(0.0, 0.0, 1.0)
    );
    assert_eq!(
        scene.surfaces[surfaces[3].unwrap().0 as usize]
            .name
            .as_deref(),
        Some("red")
    );
    assert_eq!(
        error("applysurf 1"),
        "t.ray:1:11: expected a surface (a name or surface properties) for applysurf, found number 1"
    );
}

#[test]
fn surface_with_no_properties_is_black() {
    let (scene, object) = only_object("surface flat\nsphere flat 1 0 0 0");
    assert_eq!(scene.surface(object.surface.unwrap()), &Surface::default());
}

// ----- statements -----

#[test]
fn synonyms_and_optional_parts() {
    let scene = parse("sample 4 jitter resolution 100 50 fov 30 sphere 1 0 0 0").unwrap();
    assert_eq!((scene.render.samples, scene.render.jitter), (4, true));
    assert_eq!((scene.render.width, scene.render.height), (100, 50));
    assert_eq!((scene.camera.hfov, scene.camera.vfov), (30.0, None));
    // Integers truncate toward zero, as C's (int).
    let scene = parse("samples 3.9 maxdepth 2.5 sphere 1 0 0 0").unwrap();
    assert_eq!((scene.render.samples, scene.render.max_depth), (3, 2));
    let scene = parse("cutoff 0.5 sphere 1 0 0 0").unwrap();
    assert_eq!(scene.render.cutoff, Color::splat(0.5));
    let scene = parse("outfile ../out/a.png sphere 1 0 0 0").unwrap();
    assert_eq!(scene.render.outfile.as_deref(), Some("../out/a.png"));
    let scene = parse("light 1 point 0 0 0 light 0.2 0.3 0.4 ambient sphere 1 0 0 0").unwrap();
    assert_eq!(scene.ambient, v(0.2, 0.3, 0.4));
    assert_eq!(scene.lights.len(), 1);
}

#[test]
fn polygon_vertices_keep_file_order() {
    let (_, object) = only_object("poly 0 0 0  1 0 0  1 1 0  0 1 0  -1 .5 0");
    let ShapeDesc::Polygon { vertices } = object.shape else {
        panic!("not a polygon");
    };
    assert_eq!(
        vertices,
        vec![
            Vec3::ZERO,
            Vec3::X,
            v(1.0, 1.0, 0.0),
            Vec3::Y,
            v(-1.0, 0.5, 0.0)
        ]
    );
}

#[test]
fn texture_paths_resolve_against_the_scene_folder() {
    let (_, object) =
        only_object("sphere 1 0 0 0 texture image tex/a.ppm texture image /abs/b.ppm");
    let files: Vec<PathBuf> = object
        .textures
        .iter()
        .map(|t| match &t.kind {
            TextureKind::Image(image) => image.file.clone(),
            other => panic!("{other:?}"),
        })
        .collect();
    assert_eq!(
        files,
        vec![
            Path::new("scenes/tex/a.ppm").to_path_buf(),
            PathBuf::from("/abs/b.ppm")
        ]
    );
}

#[test]
fn image_options_last_one_wins_and_range_is_high_then_low() {
    let (_, object) =
        only_object("sphere 1 0 0 0 texture image a.ppm range 2 1 tile 1 1 range 0.8 0.2");
    let TextureKind::Image(image) = &object.textures[0].kind else {
        panic!("not an image");
    };
    assert_eq!(image.range, (0.2, 0.8));
    assert_eq!(image.tile, (1.0, 1.0));
}

#[test]
fn parse_file_reports_the_path_and_missing_files() {
    let dir = std::env::temp_dir().join(format!("stochray-lang-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("bad.ray");
    // Latin-1 in a comment must not stop the file.
    std::fs::write(&path, b"/* caf\xe9 */\nsphere 1 0 0\n").unwrap();
    let message = parse_file(&path).unwrap_err().to_string();
    assert_eq!(
        message,
        format!(
            "{}:3:1: expected 3 numbers for the sphere's center, found end of file",
            path.display()
        )
    );
    let missing = dir.join("missing.ray");
    assert!(matches!(parse_file(&missing), Err(Error::File { .. })));
    std::fs::remove_dir_all(&dir).unwrap();
}

// ----- nothing panics -----

/// Words and symbols of the language, so random sequences reach deep into the grammar.
const VOCABULARY: &[&str] = &[
    "eyep",
    "lookp",
    "up",
    "fov",
    "screen",
    "aperture",
    "focaldist",
    "samples",
    "sample",
    "jitter",
    "nojitter",
    "background",
    "maxdepth",
    "cutoff",
    "outfile",
    "light",
    "point",
    "directional",
    "extended",
    "spot",
    "area",
    "ambient",
    "noshadow",
    "surface",
    "applysurf",
    "cursurf",
    "diffuse",
    "specular",
    "specpow",
    "reflect",
    "transp",
    "body",
    "index",
    "translu",
    "extinct",
    "glossy",
    "frosted",
    "sphere",
    "triangle",
    "triangleuv",
    "poly",
    "plane",
    "disc",
    "box",
    "texture",
    "image",
    "brick",
    "component",
    "range",
    "smooth",
    "textsurf",
    "tile",
    "map",
    "uv",
    "mode",
    "replace",
    "modulate",
    "define",
    "name",
    "list",
    "end",
    "translate",
    "pi",
    "sin",
    "hypot",
    "red",
    "x",
    "a.ppm",
    "d/e.ppm",
    "0",
    "1",
    "-1",
    "2.5",
    "1e30",
    "1e-30",
    "(",
    ")",
    ",",
    "+",
    "-",
    "*",
    "/",
    "%",
    "^",
    "#",
    "/*",
    "*/",
    "//",
    "\n",
    "\t",
    "é",
];

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
        let text = String::from_utf8_lossy(&bytes);
        let _ = parse_str(&text, "p.ray", Path::new(""));
    }

    #[test]
    fn random_token_soup_never_panics(
        words in proptest::collection::vec(proptest::sample::select(VOCABULARY), 0..120),
        spaces in proptest::collection::vec(any::<bool>(), 0..120),
    ) {
        let mut text = String::new();
        for (i, word) in words.iter().enumerate() {
            text.push_str(word);
            if spaces.get(i).copied().unwrap_or(true) {
                text.push(' ');
            }
        }
        if let Err(e) = parse_str(&text, "p.ray", Path::new("")) {
            // Every error is located and prints on one line.
            let is_scene_error = matches!(e, Error::Scene { .. });
            prop_assert!(is_scene_error, "not a scene error: {:?}", e);
            let message = e.to_string();
            prop_assert!(message.starts_with("p.ray:"), "{}", message);
            prop_assert!(!message.contains('\n'), "{}", message);
        }
    }

    /// Random edits of the full scene reach every statement with broken input.
    #[test]
    fn mutated_scene_never_panics(
        edits in proptest::collection::vec(
            (any::<proptest::sample::Index>(), 0..3u8, proptest::sample::select(VOCABULARY)),
            1..6,
        ),
    ) {
        let original = std::fs::read_to_string(fixture_path()).unwrap();
        let mut words: Vec<String> = original.split_whitespace().map(str::to_string).collect();
        for (index, action, replacement) in edits {
            if words.is_empty() {
                break;
            }
            let i = index.index(words.len());
            match action {
                0 => {
                    words.remove(i);
                }
                1 => words.insert(i, replacement.to_string()),
                _ => words[i] = replacement.to_string(),
            }
        }
        let text = words.join(" ");
        if let Err(e) = parse_str(&text, "m.ray", Path::new("")) {
            let is_scene_error = matches!(e, Error::Scene { .. });
            prop_assert!(is_scene_error, "not a scene error: {:?}", e);
        }
    }

    #[test]
    fn valid_spheres_round_trip(
        radius in 0.0f32..1e6,
        center in proptest::array::uniform3(-1e6f32..1e6),
    ) {
        let source = format!("sphere {radius:?} {:?} {:?} {:?}", center[0], center[1], center[2]);
        let scene = parse_str(&source, "p.ray", Path::new("")).unwrap();
        prop_assert_eq!(
            &scene.objects[0].shape,
            &ShapeDesc::Sphere { radius, center: Vec3::new(center[0], center[1], center[2]) }
        );
    }
}

#[test]
fn filter_statements_name_rayshade_s_box_or_gaussian() {
    let filter = |s: &str| {
        let scene = format!("{s}\nsphere 1 0 0 0\n");
        parse(&scene).unwrap_or_else(|e| panic!("{e}")).image.filter
    };
    assert_eq!(filter(""), None);
    assert_eq!(
        filter("filter box\n"),
        Some(PixelFilterDesc {
            gaussian: false,
            width: None
        })
    );
    assert_eq!(
        filter("filter gauss (1 + 1.5)\n"),
        Some(PixelFilterDesc {
            gaussian: true,
            width: Some(2.5)
        })
    );
    assert_eq!(
        error("filter tent 2"),
        "t.ray:1:8: expected 'box' or 'gauss' after 'filter', found 'tent'"
    );
    assert_eq!(
        error("\nfilter gauss 0"),
        "t.ray:2:14: the filter width must be in (0, 8] pixels, not 0"
    );
}

#[test]
fn an_include_larger_than_a_block_parses_as_read_whole_and_as_inline() {
    // Over a megabyte (the block read at a time), with a two-byte character
    // on every line and DOS line breaks, so blocks end inside both.
    let lines = 60_000;
    let mut body = String::new();
    for i in 0..lines {
        body.push_str(&format!("sphere 0.5 {i} 0 0 /* \u{e9} */\r\n"));
    }
    assert!(body.len() > 1 << 20);
    let bad = format!("{body}sphere 1 2 3 oops\n");
    let main = "eyep 0 -10 0 lookp 0 0 0 light 1 point 0 -10 10\n#include \"big.ray\"\n";
    let dir = std::env::temp_dir().join(format!("stochray-big-include-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("main.ray"), main).unwrap();
    let whole =
        |text: String| -> super::FileReader { Box::new(move |_| Ok(text.clone().into_bytes())) };
    let read_whole = |text: &str| {
        let main_path = dir.join("main.ray").display().to_string();
        super::parse_str_with_reader(
            main,
            &main_path,
            &dir,
            &Default::default(),
            whole(text.to_string()),
        )
    };

    std::fs::write(dir.join("big.ray"), &body).unwrap();
    let streamed = parse_file(&dir.join("main.ray")).unwrap();
    let read = read_whole(&body).unwrap();
    let inline = parse_str(
        &format!("{}{body}", &main[..main.find('#').unwrap()]),
        "t.ray",
        &dir,
    )
    .unwrap();
    assert_eq!(streamed.objects.len(), lines);
    assert_eq!(streamed.objects, read.objects);
    let shapes = |d: &SceneDescription| {
        d.objects
            .iter()
            .map(|o| o.shape.clone())
            .collect::<Vec<_>>()
    };
    assert_eq!(shapes(&streamed), shapes(&inline));
    assert_eq!(
        streamed.objects[lines - 1].location.to_string(),
        format!("{}:{lines}:1", dir.join("big.ray").display())
    );

    // Read a block at a time: when the include's first object comes out,
    // what was read of it is less than the whole.
    use std::io::Read;
    struct Counting(
        std::io::Cursor<Vec<u8>>,
        Arc<std::sync::atomic::AtomicUsize>,
    );
    impl Read for Counting {
        fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
            let n = self.0.read(buf)?;
            self.1.fetch_add(n, std::sync::atomic::Ordering::Relaxed);
            Ok(n)
        }
    }
    let read_so_far = Arc::new(std::sync::atomic::AtomicUsize::new(0));
    let (count, bytes) = (read_so_far.clone(), body.clone().into_bytes());
    let opener: super::FileOpener = Box::new(move |_| {
        let reader = Counting(std::io::Cursor::new(bytes.clone()), count.clone());
        Ok(Box::new(reader) as Box<dyn Read>)
    });
    let includes = super::IncludeFiles::Streamed(opener);
    let mut tokens =
        super::preprocess::Preprocessor::new(main.into(), "main.ray", &dir, &[], &[], includes)
            .unwrap();
    use super::token::TokenSource;
    while !tokens.next_token().unwrap().is_word("sphere") {}
    let read = read_so_far.load(std::sync::atomic::Ordering::Relaxed);
    assert!(
        read > 0 && read < body.len(),
        "{read} of {} bytes",
        body.len()
    );

    // An error past the first block is placed alike.
    std::fs::write(dir.join("big.ray"), &bad).unwrap();
    let streamed = parse_file(&dir.join("main.ray")).unwrap_err().to_string();
    let read = read_whole(&bad).unwrap_err().to_string();
    std::fs::remove_dir_all(&dir).ok();
    assert_eq!(streamed, read);
    let place = format!("{}:{}:14:", dir.join("big.ray").display(), lines + 1);
    assert!(streamed.contains(&place), "{streamed}");
}

/// Each `name` doubling the one before: 40 levels stand for 2^40 spheres
/// and are read; the 41st is refused at its statement, and 70 levels (past
/// 2^64, counted saturating) name the first too many. 63 levels rendered
/// without end, every ray meeting every overlapping copy.
#[test]
fn instances_of_instances_standing_for_over_2_to_the_40_primitives_are_refused() {
    let doubled = |levels: usize| {
        let mut source = String::from("name o0 sphere 1 0 0 0\n");
        for i in 1..levels {
            source += &format!("name o{i} list object o{} object o{} end\n", i - 1, i - 1);
        }
        source + &format!("object o{}\n", levels - 1)
    };
    assert!(parse(&doubled(41)).is_ok(), "2^40 spheres are allowed");
    let message = error(&doubled(42));
    assert!(
        message.starts_with("t.ray:42:10: ")
            && message.contains("'o41' stands for 2199023255552 primitives"),
        "{message}"
    );
    let message = error(&doubled(70));
    assert!(message.contains("'o41' stands for"), "{message}");
}

/// `crop` with a pair written high before low: Rayshade swaps the pair
/// without a word (viewing.c); it is swapped here too, with a warning at
/// the crop's numbers.
#[test]
fn a_crop_written_high_before_low_is_swapped_with_a_warning() {
    assert_eq!(
        warnings("crop 0.8 0.2 0 1\nsphere 1 0 0 0\n"),
        ["t.ray:1:6: warning: crop left 0.8 is right of right 0.2; rendered swapped, as Rayshade does"]
    );
    assert_eq!(
        warnings("crop 0.8 0.2 1 0.5\nsphere 1 0 0 0\n"),
        ["t.ray:1:6: warning: crop left 0.8 is right of right 0.2 and bottom 1 is above top 0.5; \
          rendered swapped, as Rayshade does"]
    );
    assert_eq!(
        warnings("crop 0.2 0.8 0 1\nsphere 1 0 0 0\n"),
        Vec::<String>::new()
    );
    assert_eq!(
        parse("crop 0.8 0.2 0 1\nsphere 1 0 0 0\n")
            .unwrap()
            .image
            .crop,
        Some([0.8, 0.2, 0.0, 1.0])
    );
}
