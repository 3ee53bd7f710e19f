use super::*;
use crate::error::SourceLocation;
use crate::math::Color;

fn parse(source: &str) -> SceneDescription {
    crate::lang::parse_str(source, "a.ray", Path::new("")).unwrap()
}

fn print(desc: &SceneDescription) -> u64 {
    fingerprint(desc, &[], "seed 3").unwrap().hash
}

/// The encoding is pinned: if this fails, the encoding changed, and
/// [`ENCODING_VERSION`] must be bumped with the new value written here.
#[test]
fn the_fingerprint_of_a_fixed_scene_is_pinned() {
    assert_eq!(ENCODING_VERSION, 2);
    let desc = parse("sphere 1 0 0 0\ntriangle 0 0 0 1 0 0 0 1 0\n");
    assert_eq!(print(&desc), 0x2b59_74bd_f765_c7cb);
}

#[test]
fn the_fingerprint_is_stable_and_sees_the_options() {
    let scene = "sphere 1 0 0 0\ntriangle 0 0 0 1 0 0 0 1 0\n";
    let first = print(&parse(scene));
    assert_eq!(print(&parse(scene)), first);
    let other_seed = fingerprint(&parse(scene), &[], "seed 4").unwrap().hash;
    assert_ne!(other_seed, first);
    let moved = "sphere 1 0 0 0.5\ntriangle 0 0 0 1 0 0 0 1 0\n";
    assert_ne!(print(&parse(moved)), first);
    // Where a statement stands in the file is no part of it.
    let spaced = "\n\nsphere 1 0 0 0\n  triangle 0 0 0 1 0 0 0 1 0\n";
    assert_eq!(print(&parse(spaced)), first);
}

/// A graph of named objects that doubles at each level: 2^40 spheres if it
/// were expanded. The encoder visits each body once — the top instance,
/// then per level a list and its two instances, then the sphere: 1 + 3 × 40
/// + 1 objects — and a change deep inside still changes the fingerprint.
#[test]
fn shared_bodies_are_encoded_once_but_still_count() {
    let graph = |radius: &str| {
        let mut text = format!("name b0 sphere {radius} 0 0 0\n");
        for i in 1..=40 {
            text.push_str(&format!(
                "name b{i} list object b{} object b{} end\n",
                i - 1,
                i - 1
            ));
        }
        parse(&(text + "object b40\n"))
    };
    let (_, visits) = encode_description(&graph("1"), &[]);
    assert_eq!(visits, 1 + 3 * 40 + 1);
    assert_ne!(print(&graph("2")), print(&graph("1")));
    assert_eq!(print(&graph("1")), print(&graph("1")));
}

fn at() -> SourceLocation {
    SourceLocation {
        file: "code".into(),
        line: 1,
        column: 1,
    }
}

/// A description that sets something in every part, for the table below.
fn base() -> SceneDescription {
    let mut desc = SceneDescription::default();
    let red = desc.add_surface(NamedSurface {
        name: Some("red".into()),
        surface: Surface {
            diffuse: Color::new(0.8, 0.1, 0.1),
            ..Surface::default()
        },
        location: at(),
    });
    desc.lights.push(LightDesc {
        color: Color::ONE,
        kind: LightKind::Point {
            position: Vec3::new(1.0, 2.0, 3.0),
        },
        casts_shadows: true,
        location: at(),
    });
    let mut sphere = ObjectDesc::new(
        ShapeDesc::Sphere {
            center: Vec3::ZERO,
            radius: 1.0,
        },
        Some(red),
        at(),
    );
    sphere.textures.push(TextureDesc {
        kind: TextureKind::Checker { surface: red },
        location: at(),
    });
    let body = Arc::new(ObjectDesc::new(
        ShapeDesc::Box {
            corner_a: Vec3::ZERO,
            corner_b: Vec3::ONE,
        },
        None,
        at(),
    ));
    let instance = ObjectDesc::new(
        ShapeDesc::Instance {
            name: "cube".into(),
            object: body,
        },
        None,
        at(),
    );
    desc.objects.push(ObjectDesc::new(
        ShapeDesc::List {
            children: vec![sphere, instance],
            grid: None,
        },
        None,
        at(),
    ));
    desc
}

type Mutation = (&'static str, fn(&mut SceneDescription));

fn surface(d: &mut SceneDescription) -> &mut Surface {
    &mut d.surfaces[0].surface
}

fn sphere(d: &mut SceneDescription) -> &mut ObjectDesc {
    match &mut d.objects[0].shape {
        ShapeDesc::List { children, .. } => &mut children[0],
        _ => unreachable!(),
    }
}

const MUTATIONS: &[Mutation] = &[
    ("eye", |d| d.camera.eye.x += 1.0),
    ("look", |d| d.camera.look.y += 1.0),
    ("up", |d| d.camera.up = Vec3::Y),
    ("hfov", |d| d.camera.hfov = 30.0),
    ("vfov", |d| d.camera.vfov = Some(30.0)),
    ("aperture", |d| d.camera.aperture = 0.1),
    ("focal_dist", |d| d.camera.focal_dist = Some(4.0)),
    ("width", |d| d.render.width = 100),
    ("height", |d| d.render.height = 100),
    ("samples", |d| d.render.samples = 4),
    ("jitter", |d| d.render.jitter = false),
    ("background", |d| {
        d.render.background = Color::new(0.0, 0.0, 1.0)
    }),
    ("max_depth", |d| d.render.max_depth = 2),
    ("cutoff", |d| d.render.cutoff = Color::splat(0.01)),
    ("ambient", |d| d.ambient = Color::splat(0.5)),
    ("light colour", |d| d.lights[0].color = Color::splat(0.5)),
    ("light shadows", |d| d.lights[0].casts_shadows = false),
    ("light kind", |d| {
        d.lights[0].kind = LightKind::Directional {
            direction: Vec3::new(1.0, 2.0, 3.0),
        }
    }),
    ("extended radius", |d| {
        d.lights[0].kind = LightKind::Extended {
            position: Vec3::new(1.0, 2.0, 3.0),
            radius: 0.5,
        }
    }),
    ("second light", |d| d.lights.push(d.lights[0].clone())),
    ("surface name", |d| d.surfaces[0].name = Some("blue".into())),
    ("surface ambient", |d| {
        surface(d).ambient = Color::splat(0.2)
    }),
    ("surface diffuse", |d| {
        surface(d).diffuse = Color::splat(0.2)
    }),
    ("surface specular", |d| {
        surface(d).specular = Color::splat(0.2)
    }),
    ("surface specpow", |d| surface(d).specpow = 30.0),
    ("surface reflect", |d| surface(d).reflect = 0.5),
    ("surface transp", |d| surface(d).transp = 0.5),
    ("surface body", |d| surface(d).body = Color::splat(0.5)),
    ("surface index", |d| surface(d).index = 1.5),
    ("surface translucency", |d| surface(d).translucency = 0.5),
    ("surface translu colour", |d| {
        surface(d).translu_color = Color::splat(0.5)
    }),
    ("surface translu exponent", |d| {
        surface(d).translu_exponent = 3.0
    }),
    ("surface statten", |d| surface(d).statten = 0.5),
    ("surface noshadow", |d| surface(d).noshadow = true),
    ("surface glossy", |d| surface(d).glossy = Some(None)),
    ("surface glossy exponent", |d| {
        surface(d).glossy = Some(Some(5.0))
    }),
    ("surface frosted", |d| surface(d).frosted = Some(5.0)),
    ("atmosphere index", |d| d.atmosphere.index = 1.1),
    ("atmosphere fog", |d| {
        d.atmosphere.effects.push(AtmosphereEffect::Fog {
            color: Color::ONE,
            thinness: Color::ONE,
        })
    }),
    ("frames", |d| d.animation.frames = 2),
    ("first frame", |d| d.animation.first_frame = 1),
    ("start time", |d| d.animation.start_time = 1.0),
    ("frame length", |d| d.animation.frame_length = 2.0),
    ("shutter", |d| d.animation.shutter = 0.5),
    ("window", |d| d.image.window = Some([0, 10, 0, 10])),
    ("crop", |d| d.image.crop = Some([0.0, 0.5, 0.0, 0.5])),
    ("eyesep", |d| d.image.eyesep = Some(0.1)),
    ("contrast", |d| d.image.contrast = Some(Color::splat(0.1))),
    ("shadowtransp", |d| d.image.shadow_transparency = false),
    ("texture filter", |d| {
        d.image.texture_filter = TextureFilter::Ewa
    }),
    ("box filter", |d| {
        d.image.filter = Some(PixelFilterDesc {
            gaussian: false,
            width: None,
        })
    }),
    ("gauss filter", |d| {
        d.image.filter = Some(PixelFilterDesc {
            gaussian: true,
            width: None,
        })
    }),
    ("filter width", |d| {
        d.image.filter = Some(PixelFilterDesc {
            gaussian: false,
            width: Some(2.0),
        })
    }),
    ("object surface", |d| sphere(d).surface = None),
    ("object texture", |d| {
        sphere(d).textures[0].kind = TextureKind::Bump { scale: 1.0 }
    }),
    ("object transform", |d| {
        sphere(d).transform.translation = Vec3::X
    }),
    ("object motion", |d| {
        sphere(d).motion = Some(Arc::new(AnimatedTransform {
            steps: vec![TransformStep::Translate([
                TimeExpr::Time,
                TimeExpr::Constant(0.0),
                TimeExpr::Constant(0.0),
            ])],
        }))
    }),
    ("texture transform", |d| {
        sphere(d).texture_transforms = vec![Transform::IDENTITY]
    }),
    ("sphere centre", |d| {
        sphere(d).shape = ShapeDesc::Sphere {
            center: Vec3::X,
            radius: 1.0,
        }
    }),
    ("sphere radius", |d| {
        sphere(d).shape = ShapeDesc::Sphere {
            center: Vec3::ZERO,
            radius: 2.0,
        }
    }),
    ("another shape", |d| {
        sphere(d).shape = ShapeDesc::Disc {
            center: Vec3::ZERO,
            normal: Vec3::Z,
            radius: 1.0,
        }
    }),
    ("list to union", |d| {
        let ShapeDesc::List { children, .. } = d.objects[0].shape.clone() else {
            unreachable!()
        };
        d.objects[0].shape = ShapeDesc::Csg {
            operation: CsgOperation::Union,
            children,
        };
    }),
    ("instance name", |d| {
        let ShapeDesc::List { children, .. } = &mut d.objects[0].shape else {
            unreachable!()
        };
        if let ShapeDesc::Instance { name, .. } = &mut children[1].shape {
            *name = "box".into();
        }
    }),
    ("instance body", |d| {
        let ShapeDesc::List { children, .. } = &mut d.objects[0].shape else {
            unreachable!()
        };
        if let ShapeDesc::Instance { object, .. } = &mut children[1].shape {
            let mut body = (**object).clone();
            body.surface = Some(SurfaceId(0));
            *object = Arc::new(body);
        }
    }),
    ("object moved out of the list", |d| {
        let ShapeDesc::List { children, .. } = &mut d.objects[0].shape else {
            unreachable!()
        };
        let last = children.pop().unwrap();
        d.objects.push(last);
    }),
];

/// Two descriptions that differ in any one field have different
/// fingerprints, and each change is told from every other.
#[test]
fn every_field_changes_the_fingerprint() {
    let mut seen: HashMap<u64, &str> = HashMap::new();
    seen.insert(print(&base()), "the base");
    for (name, mutate) in MUTATIONS {
        let mut desc = base();
        mutate(&mut desc);
        if let Some(other) = seen.insert(print(&desc), name) {
            panic!("changing {name} gives the fingerprint of {other}");
        }
    }
    // What no sample depends on leaves it alone.
    let mut quiet = base();
    quiet.image.quiet = true;
    quiet.image.verbose = true;
    quiet.render.outfile = Some("x.png".into());
    quiet.lights[0].location.line = 7;
    assert_eq!(print(&quiet), print(&base()));
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("stochray-print-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A file enters by its contents: copies in two folders print alike, and an
/// edited one is named.
#[test]
fn files_enter_by_their_contents() {
    let scene = "sphere 1 0 0 0 texture image tex.ppm\n";
    let (one, two) = (scratch("one"), scratch("two"));
    for dir in [&one, &two] {
        std::fs::write(dir.join("tex.ppm"), b"P3 1 1 255 10 20 30\n").unwrap();
        std::fs::write(dir.join("s.ray"), scene).unwrap();
    }
    let print_of = |dir: &Path| {
        let desc = crate::lang::parse_file(&dir.join("s.ray")).unwrap();
        fingerprint(&desc, &[dir.join("s.ray")], "").unwrap()
    };
    let first = print_of(&two);
    assert_eq!(print_of(&one).hash, first.hash);
    std::fs::write(two.join("tex.ppm"), b"P3 1 1 255 10 20 31\n").unwrap();
    let edited = print_of(&two);
    assert_ne!(edited.hash, first.hash);
    let said = edited.what_changed_since(&first.parts).unwrap();
    assert!(
        said.starts_with("the image texture") && said.contains("tex.ppm"),
        "{said}"
    );
    assert!(said.ends_with("changed"), "{said}");
    std::fs::write(two.join("s.ray"), scene.replace("1 0 0 0", "2 0 0 0")).unwrap();
    let said = print_of(&two).what_changed_since(&edited.parts).unwrap();
    assert!(said.starts_with("the scene file"), "{said}");
    std::fs::remove_file(two.join("tex.ppm")).unwrap();
    let desc = crate::lang::parse_file(&two.join("s.ray")).unwrap();
    assert!(
        fingerprint(&desc, &[], "").is_err(),
        "an unreadable file is an error"
    );
    let _ = std::fs::remove_dir_all(&one);
    let _ = std::fs::remove_dir_all(&two);
}

/// An encoder that keeps its bytes (they stay in its buffer below 64 KiB).
fn encoder() -> Encoder<'static> {
    Encoder {
        hasher: blake3::Hasher::new(),
        buffer: Vec::new(),
        files: HashMap::new(),
        bodies: HashMap::new(),
        visits: 0,
    }
}

/// The enum tags are the numbers written in `Tag`, not declaration order:
/// the bytes here are written out by hand from the encoding's rules (a
/// variant's tag byte, then its fields: an `f64` by its little-endian bits),
/// and their BLAKE3 digest — computed by the blake3 crate from these
/// hand-written bytes, not by the encoder — is pinned as well, so
/// reordering `BinaryOp` or `Function` fails here.
#[test]
fn enum_tags_are_pinned_by_hand_written_bytes() {
    use crate::scene::animation::{BinaryOp, Function};
    // 2 ^ sqrt(time) - frame
    let expr = TimeExpr::Binary(
        BinaryOp::Subtract,
        Box::new(TimeExpr::Binary(
            BinaryOp::Power,
            Box::new(TimeExpr::Constant(2.0)),
            Box::new(TimeExpr::Call(Function::Sqrt, Box::new(TimeExpr::Time))),
        )),
        Box::new(TimeExpr::Frame),
    );
    let mut e = encoder();
    expr.encode(&mut e);
    let mut expected = vec![4u8, 1, 4, 5, 0];
    expected.extend(2.0f64.to_bits().to_le_bytes()); // 00 .. 00 40
    expected.extend([5, 6, 1, 2]);
    assert_eq!(e.buffer, expected);
    assert_eq!(
        expected,
        [4, 1, 4, 5, 0, 0, 0, 0, 0, 0, 0, 0, 0x40, 5, 6, 1, 2]
    );
    assert_eq!(digest_of(e.finish()), digest_of(blake3::hash(&expected)));
    // The other field-less enums, one byte each.
    let mut e = encoder();
    for op in [
        CsgOperation::Union,
        CsgOperation::Intersection,
        CsgOperation::Difference,
    ] {
        e.u8(op.tag());
    }
    for f in [
        TextureFilter::Nearest,
        TextureFilter::Bilinear,
        TextureFilter::Trilinear,
        TextureFilter::Ewa,
    ] {
        e.u8(f.tag());
    }
    e.u8(SurfaceComponent::Bump.tag());
    e.u8(TextureMode::Replace.tag());
    assert_eq!(e.buffer, [0, 1, 2, 0, 1, 2, 3, 8, 1]);
}
