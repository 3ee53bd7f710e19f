//! The bad-inputs table: malformed scenes and image files, each read through
//! the entry points the command line uses (`lang::parse_file_with`, then
//! `scene::build`), must give an error — never a panic — that names the right
//! place (`FILE:LINE:COLUMN`, or the file for an unreadable scene) and says
//! what is wrong. Scene files and the images they name are written to a fresh
//! folder per row; the folder's path is removed from messages before comparing.

use std::fs;
use std::panic::{self, AssertUnwindSafe};
use std::path::{Path, PathBuf};

use stochray::image_io::{write_image, RgbImage};
use stochray::lang::{parse_file_with, ParseOptions};
use stochray::math::Color;
use stochray::Error;

/// One malformed input.
struct Row {
    /// What the row is about, for failure messages.
    what: &'static str,
    /// The scene, written as `scene.ray`.
    scene: &'static str,
    /// Other files beside it (includes, textures, height fields).
    files: Vec<(&'static str, Vec<u8>)>,
    /// The error's place: `scene.ray:LINE:COLUMN` (or another file's name).
    location: &'static str,
    /// A part of the message that says what is wrong.
    message: &'static str,
}

fn row(
    what: &'static str,
    scene: &'static str,
    location: &'static str,
    message: &'static str,
) -> Row {
    Row {
        what,
        scene,
        files: Vec::new(),
        location,
        message,
    }
}

fn with_file(mut row: Row, name: &'static str, bytes: impl Into<Vec<u8>>) -> Row {
    row.files.push((name, bytes.into()));
    row
}

/// A small colourful image, for files that are then cut or damaged.
fn test_image() -> RgbImage {
    let mut image = RgbImage::new(16, 16, Color::ZERO);
    for (i, p) in image.pixels.iter_mut().enumerate() {
        *p = Color::new((i % 7) as f32 / 7.0, (i % 5) as f32 / 5.0, 0.5);
    }
    image
}

/// The bytes of `test_image()` written as `extension` by the library's own writer.
fn encoded(extension: &str) -> Vec<u8> {
    let dir = std::env::temp_dir().join(format!("stochray-bad-enc-{}", std::process::id()));
    fs::create_dir_all(&dir).unwrap();
    let path = dir.join(format!("full.{extension}"));
    write_image(&path, &test_image(), 1.0).unwrap();
    fs::read(&path).unwrap()
}

fn cut(bytes: Vec<u8>, keep: usize) -> Vec<u8> {
    bytes[..keep].to_vec()
}

/// A Utah RLE header for a `width × height` 8-bit RGB image (no background).
fn rle_header(width: u16, height: u16, bits: u8) -> Vec<u8> {
    let mut bytes = vec![0x52, 0xCC, 0, 0, 0, 0];
    bytes.extend(width.to_le_bytes());
    bytes.extend(height.to_le_bytes());
    bytes.extend([0x2, 3, bits, 0, 0, 0]);
    bytes
}

/// A height field file: the side, then the heights, little-endian.
fn height_field(side: i32, heights: &[f32]) -> Vec<u8> {
    let mut bytes = side.to_le_bytes().to_vec();
    for h in heights {
        bytes.extend(h.to_le_bytes());
    }
    bytes
}

fn table() -> Vec<Row> {
    let texture = |file: &'static str| -> &'static str {
        // Each image row uses the same two-line scene around its file.
        Box::leak(format!("sphere 1 0 0 0\n  texture image {file}\n").into_boxed_str())
    };
    let png = encoded("png");
    let png_len = png.len();
    let mut bad_crc_png = png.clone();
    bad_crc_png[30] ^= 0xFF; // inside the IHDR chunk: its CRC no longer matches
    let exr = encoded("exr");
    let exr_len = exr.len();
    let jpeg = encoded("jpg");
    let jpeg_len = jpeg.len();
    let ppm = encoded("ppm");
    let ppm_len = ppm.len();
    // A file cut inside its header (Rayshade stops: "Error reading header");
    // one cut inside its pixel data keeps what was painted, as Rayshade's
    // reader does (`image_io::rle`'s tests).
    let mut rle_truncated = rle_header(4, 4, 8);
    rle_truncated.truncate(9);
    let mut rle_bad_op = rle_header(2, 2, 8);
    rle_bad_op.extend([0x1F, 0]);

    let mut rows = vec![
        // ----- tokens, comments, strings -----
        row(
            "stray character",
            "sphere 1 0 0 0\n$\n",
            "scene.ray:2:1",
            "'$'",
        ),
        // A file that ends inside a comment is a warning, not an error, as
        // in cpp and Rayshade (lang::tests::a_comment_the_file_ends_in_is_a_warning).
        row(
            "unterminated string",
            "#include \"a.ray\nsphere 1 0 0 0\n",
            "scene.ray:1:1",
            "#include expects \"FILE\" or <FILE>",
        ),
        row(
            "binary junk",
            "\u{1}\u{2}\u{3}",
            "scene.ray:1:1",
            "expected a statement, found character",
        ),
        row("empty scene", "", "scene.ray:1:1", "no objects in scene"),
        row(
            "only a light",
            "light 1 point 0 0 5\n",
            "scene.ray:2:1",
            "no objects in scene",
        ),
        // ----- missing arguments and wrong types -----
        row(
            "sphere missing its centre's z",
            "sphere 1 0 0\n",
            "scene.ray:2:1",
            "number",
        ),
        row(
            "light missing a coordinate",
            "light 1 point 0 0\nsphere 1 0 0 0\n",
            "scene.ray:2:1",
            "number",
        ),
        row(
            "word where a number belongs",
            "sphere 1 0 0 x\n",
            "scene.ray:1:14",
            "number",
        ),
        row(
            "screen of words",
            "screen a b\nsphere 1 0 0 0\n",
            "scene.ray:1:8",
            "number",
        ),
        row(
            "unbalanced parenthesis",
            "sphere (1 + 2 0 0 0\n",
            "scene.ray:1:15",
            "')'",
        ),
        row(
            "unterminated list",
            "list\n  sphere 1 0 0 0\n",
            "scene.ray:1:1",
            "'list' is not closed by 'end'",
        ),
        row(
            "end without list",
            "sphere 1 0 0 0\nend\n",
            "scene.ray:2:1",
            "end",
        ),
        // ----- unknown names -----
        row(
            "misspelt keyword",
            "spheer 1 0 0 0\n",
            "scene.ray:1:1",
            "spheer",
        ),
        row(
            "misspelt surface",
            "surface chrome specular 1 1 1\nsphere chrom 1 0 0 0\n",
            "scene.ray:2:8",
            "did you mean 'chrome'",
        ),
        row(
            "unknown object",
            "object nothing\n",
            "scene.ray:1:8",
            "nothing",
        ),
        row(
            "unknown applysurf",
            "applysurf gold\nsphere 1 0 0 0\n",
            "scene.ray:1:11",
            "gold",
        ),
        // ----- the preprocessor -----
        row(
            "missing include",
            "#include \"missing.ray\"\nsphere 1 0 0 0\n",
            "scene.ray:1:1",
            "cannot open include file 'missing.ray'",
        ),
        row(
            "include without a name",
            "#include\nsphere 1 0 0 0\n",
            "scene.ray:1:1",
            "#include expects",
        ),
        // Directive mistakes cpp reports and goes on after (an #endif without
        // its #if, an unknown directive, #error, ...) are warnings, since
        // Rayshade renders what cpp wrote: see the preprocessor's own tests.
        row(
            "macro called with too few arguments",
            "#define AT(x, y) x y 0\nsphere 1 AT(1)\n",
            "scene.ray:2:10",
            "argument",
        ),
        with_file(
            with_file(
                row(
                    "include cycle",
                    "#include \"a.ray\"\nsphere 1 0 0 0\n",
                    "b.ray:1:1",
                    "#include cycle: a.ray -> b.ray -> a.ray",
                ),
                "a.ray",
                "#include \"b.ray\"\n",
            ),
            "b.ray",
            "#include \"a.ray\"\n",
        ),
        row(
            "exponential macro",
            "#define A0 sphere 1 0 0 0\n#define A1 A0 A0\n#define A2 A1 A1\n\
             #define A3 A2 A2\n#define A4 A3 A3\n#define A5 A4 A4\n#define A6 A5 A5\n\
             #define A7 A6 A6\n#define A8 A7 A7\n#define A9 A8 A8\n#define B0 A9 A9\n\
             #define B1 B0 B0\n#define B2 B1 B1\n#define B3 B2 B2\n#define B4 B3 B3\n\
             #define B5 B4 B4\n#define B6 B5 B5\n#define B7 B6 B6\n#define B8 B7 B7\nB8\n",
            "scene.ray:20:1",
            "is longer than 1000000 tokens",
        ),
        // ----- sizes and counts -----
        row(
            "negative radius (dropped, as Rayshade drops it: nothing left)",
            "sphere -1 0 0 0\n",
            "scene.ray:1:1",
            "no objects to render",
        ),
        row(
            "zero-size screen",
            "screen 0 0\nsphere 1 0 0 0\n",
            "scene.ray:1:8",
            "image width must be between 1 and",
        ),
        row(
            "negative screen",
            "screen -5 10\nsphere 1 0 0 0\n",
            "scene.ray:1:8",
            "(got -5)",
        ),
        row(
            "enormous screen",
            "screen 100000 100000\nsphere 1 0 0 0\n",
            "scene.ray:1:8",
            "(got 100000)",
        ),
        row(
            "zero samples",
            "samples 0\nsphere 1 0 0 0\n",
            "scene.ray:1:9",
            "number of samples must be between 1 and",
        ),
        row(
            "overflowing samples",
            "samples 1e30\nsphere 1 0 0 0\n",
            "scene.ray:1:9",
            "number of samples must be between 1 and",
        ),
        row(
            "huge grid",
            "grid 10000 10000 10000\n  sphere 1 0 0 0\nend\n",
            "scene.ray:1:1",
            "voxels",
        ),
        row(
            "negative maxdepth",
            "maxdepth -1\nsphere 1 0 0 0\n",
            "scene.ray:1:10",
            "maximum depth must not be negative",
        ),
        row(
            "eye at the look point",
            "eyep 0 0 0\nlookp 0 0 0\nsphere 1 0 0 0\n",
            "scene.ray:2:1",
            "eye",
        ),
        // ----- texture and height field files -----
        row(
            "missing texture file",
            texture("missing.png"),
            "scene.ray:2:3",
            "no such file",
        ),
        with_file(
            row("truncated PNG", texture("t.png"), "scene.ray:2:3", "t.png"),
            "t.png",
            cut(png.clone(), png_len / 2),
        ),
        with_file(
            row(
                "PNG with a bad CRC",
                texture("c.png"),
                "scene.ray:2:3",
                "c.png",
            ),
            "c.png",
            bad_crc_png,
        ),
        with_file(
            row(
                "PNG cut in its header",
                texture("h.png"),
                "scene.ray:2:3",
                "h.png",
            ),
            "h.png",
            cut(png, 12),
        ),
        with_file(
            row(
                "truncated JPEG",
                texture("t.jpg"),
                "scene.ray:2:3",
                "truncated JPEG",
            ),
            "t.jpg",
            cut(jpeg, jpeg_len - 10),
        ),
        with_file(
            row("truncated EXR", texture("t.exr"), "scene.ray:2:3", "t.exr"),
            "t.exr",
            cut(exr, exr_len * 2 / 3),
        ),
        with_file(
            row("truncated PPM", texture("t.ppm"), "scene.ray:2:3", "t.ppm"),
            "t.ppm",
            cut(ppm, ppm_len - 7),
        ),
        with_file(
            row("zero-size PPM", texture("z.ppm"), "scene.ray:2:3", "empty"),
            "z.ppm",
            b"P6\n0 0\n255\n".to_vec(),
        ),
        with_file(
            row(
                "PPM of absurd size",
                texture("big.ppm"),
                "scene.ray:2:3",
                "too large",
            ),
            "big.ppm",
            b"P6\n100000 100000\n255\n\0\0\0".to_vec(),
        ),
        with_file(
            row(
                "empty image file",
                texture("e.png"),
                "scene.ray:2:3",
                "e.png",
            ),
            "e.png",
            Vec::new(),
        ),
        with_file(
            row(
                "text that is no image",
                texture("notes.dat"),
                "scene.ray:2:3",
                "unknown image format",
            ),
            "notes.dat",
            b"just some notes\n".to_vec(),
        ),
        with_file(
            row(
                "RLE header cut short",
                texture("t.rle"),
                "scene.ray:2:3",
                "truncated RLE",
            ),
            "t.rle",
            rle_truncated,
        ),
        with_file(
            row(
                "RLE of 16-bit pixels",
                texture("d.rle"),
                "scene.ray:2:3",
                "16 bits",
            ),
            "d.rle",
            {
                let mut bytes = rle_header(2, 2, 16);
                bytes.extend([7, 0]);
                bytes
            },
        ),
        with_file(
            row(
                "RLE with an unknown instruction",
                texture("o.rle"),
                "scene.ray:2:3",
                "unknown instruction",
            ),
            "o.rle",
            rle_bad_op,
        ),
        with_file(
            row(
                "truncated height field",
                "sphere 1 0 0 0\nheightfield t.hf\n",
                "scene.ray:2:1",
                "truncated",
            ),
            "t.hf",
            cut(height_field(3, &[0.5; 9]), 20),
        ),
        with_file(
            row(
                "height field of negative size",
                "sphere 1 0 0 0\nheightfield n.hf\n",
                "scene.ray:2:1",
                "-3 samples",
            ),
            "n.hf",
            height_field(-3, &[0.5; 9]),
        ),
        with_file(
            row(
                "height field of zero size",
                "sphere 1 0 0 0\nheightfield z.hf\n",
                "scene.ray:2:1",
                "0 samples",
            ),
            "z.hf",
            height_field(0, &[]),
        ),
        row(
            "missing height field",
            "sphere 1 0 0 0\nheightfield none.hf\n",
            "scene.ray:2:1",
            "no such file",
        ),
    ];
    // Names of things that are not files must not be read forever: a
    // character device, and a folder.
    #[cfg(unix)]
    rows.extend([
        row(
            "texture read from a device",
            "sphere 1 0 0 0\n  texture image /dev/zero\n",
            "scene.ray:2:3",
            "not a regular file",
        ),
        row(
            "include of a device",
            "#include \"/dev/zero\"\nsphere 1 0 0 0\n",
            "scene.ray:1:1",
            "not a regular file",
        ),
        row(
            "height field read from a device",
            "sphere 1 0 0 0\nheightfield /dev/zero\n",
            "scene.ray:2:1",
            "not a regular file",
        ),
    ]);
    // Bounded cost: inputs of a few hundred kilobytes that used to take
    // gigabytes, wrap silently or overflow the stack.
    rows.extend([
        row(
            "100 000 macro calls nested in arguments",
            leak(format!(
                "#define F(x) x\nsphere {}1{} 0 0 0\n",
                "F(".repeat(100_000),
                ")".repeat(100_000)
            )),
            "scene.ray:2:408",
            "macro calls nested more than 200 deep",
        ),
        row(
            "a chain of 5000 named instances",
            leak(chain(5000, |i| format!("name a{i} object a{}", i - 1))),
            "scene.ray:257:11",
            "nests objects 257 deep",
        ),
        row(
            "a chain of 2000 named CSG objects",
            leak(chain(2000, |i| {
                format!("name a{i} union object a{} sphere 0.1 0 0 0 end", i - 1)
            })),
            "scene.ray:129:11",
            "nests objects 257 deep",
        ),
    ]);
    rows.push(row(
        "a chain of 100 000 object-like macros, each naming the next",
        leak(
            (0..100_000)
                .map(|i| format!("#define M{i} M{}\n", i + 1))
                .chain(["sphere M0 0 0 0\n".to_string()])
                .collect(),
        ),
        "scene.ray:100001:8",
        "macros expanded more than 1000 deep",
    ));
    rows.push(row(
        "an identifier of a million characters (the message quotes 400 at most)",
        leak(format!("sphere 1 0 0 0 {}\n", "x".repeat(1_000_000))),
        "scene.ray:1:16",
        "unknown keyword 'xxxxxxxxxx",
    ));
    rows.push(with_file(
        row(
            "texture that is a folder",
            "sphere 1 0 0 0\n  texture image ./maps\n",
            "scene.ray:2:3",
            "it is a folder",
        ),
        "maps/x",
        Vec::new(),
    ));
    // Round 3 of red-teaming (issue 16).
    rows.extend([
        row(
            "an inverted window",
            "screen 8 8\nwindow 5 2 5 2\nsphere 1 0 0 0\n",
            "scene.ray:2:1",
            "window 5 2 5 2 is empty",
        ),
        // In an object such a number leaves the object out (round 9).
        row(
            "a number beyond f64 in the camera",
            "eyep 0 0 1e400\nsphere 1 0 0 0\n",
            "scene.ray:1:10",
            "not a finite number (inf)",
        ),
        row(
            "a chain of 70 includes",
            "#include \"i1.ray\"\n",
            "i63.ray:1:1",
            "nested more than 64 deep",
        ),
    ]);
    let last = rows.len() - 1;
    for i in 1..70 {
        rows[last].files.push((
            leak(format!("i{i}.ray")),
            format!("#include \"i{}.ray\"\n", i + 1).into_bytes(),
        ));
    }
    rows.push(with_file(
        row(
            "bytes that are not UTF-8 as a statement",
            "sphere 1 0 0 0\n#include \"bad.ray\"\n",
            "bad.ray:1:3",
            "expected a statement",
        ),
        "bad.ray",
        &b"  \xff\xfe sphere 1 0 0 0\n"[..],
    ));
    rows.push(with_file(
        row(
            "a binary PLY cut inside its vertices",
            "mesh t.ply\n",
            "t.ply",
            "truncated",
        ),
        "t.ply",
        &b"ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n\
           property float y\nproperty float z\nelement face 1\n\
           property list uchar int vertex_indices\nend_header\n\0\0\0\0"[..],
    ));
    rows.push(with_file(
        row(
            "an OBJ cut inside a vertex",
            "mesh t.obj\n",
            "t.obj:3:6",
            "position",
        ),
        "t.obj",
        &b"v 0 0 0\nv 1 0 0\nv 0 1"[..],
    ));
    // Non-finite coordinates made every triangle vanish, and the mesh ended
    // with "no triangles" and no place.
    rows.push(with_file(
        row(
            "an OBJ vertex of NaN",
            "mesh t.obj\n",
            "t.obj:2:5",
            "'nan' is not a finite number",
        ),
        "t.obj",
        &b"v 0 0 0\nv 1 nan 0\nv 0 1 0\nf 1 2 3\n"[..],
    ));
    rows.push(with_file(
        row(
            "an OBJ vertex beyond 32-bit floats",
            "mesh t.obj\n",
            "t.obj:1:3",
            "'1e39' is not a finite number",
        ),
        "t.obj",
        &b"v 1e39 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"[..],
    ));
    rows.push(with_file(
        row(
            "a PLY double beyond 32-bit floats",
            "mesh t.ply\n",
            "t.ply:10",
            "beyond the range of 32-bit floats",
        ),
        "t.ply",
        ascii_ply("double", "1e300 0 0\n1 0 0\n0 1 0\n3 0 1 2\n"),
    ));
    rows.push(with_file(
        row(
            "an ASCII PLY uchar of 300",
            "mesh t.ply\n",
            "t.ply:13",
            "'300' is not a number of type u8",
        ),
        "t.ply",
        ascii_ply("float", "0 0 0\n1 0 0\n0 1 0\n300 0 1 2\n"),
    ));
    rows.push(with_file(
        row(
            "a PLY list longer than the file",
            "mesh t.ply\n",
            "t.ply:13",
            "more than the rest of the file holds",
        ),
        "t.ply",
        ascii_ply("float", "0 0 0\n1 0 0\n0 1 0\n255 0 1 2\n"),
    ));
    rows
}

/// An ASCII PLY file of three vertices of type `scalar` and one face (its
/// header 9 lines long), then `data`.
fn ascii_ply(scalar: &str, data: &str) -> Vec<u8> {
    format!(
        "ply\nformat ascii 1.0\nelement vertex 3\nproperty {scalar} x\nproperty {scalar} y\n\
         property {scalar} z\nelement face 1\nproperty list uchar int vertex_indices\n\
         end_header\n{data}"
    )
    .into_bytes()
}

/// A scene text made once per test run: rows hold `&'static str`.
fn leak(text: String) -> &'static str {
    Box::leak(text.into_boxed_str())
}

/// `name a0 sphere ...` on line 1, then `link(i)` on line i + 1 for i in 1..=n.
fn chain(n: usize, link: impl Fn(usize) -> String) -> String {
    let mut text = String::from("name a0 sphere 1 0 0 0\n");
    for i in 1..=n {
        text.push_str(&link(i));
        text.push('\n');
    }
    text.push_str(&format!("object a{n}\n"));
    text
}

/// Parses and builds `row`'s scene the way the command line does.
fn run(dir: &Path) -> Result<(), Error> {
    let scene = dir.join("scene.ray");
    let desc = parse_file_with(&scene, &ParseOptions::default())?;
    stochray::scene::build(&desc).map(|_| ())
}

fn scratch(index: usize) -> PathBuf {
    let dir = std::env::temp_dir().join(format!(
        "stochray-bad-inputs-{}-{index}",
        std::process::id()
    ));
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn every_bad_input_is_a_located_clear_error() {
    let rows = table();
    assert!(rows.len() >= 40, "the table has only {} rows", rows.len());
    let mut failures = Vec::new();
    for (index, row) in rows.iter().enumerate() {
        let dir = scratch(index);
        fs::write(dir.join("scene.ray"), row.scene).unwrap();
        for (name, bytes) in &row.files {
            let path = dir.join(name);
            fs::create_dir_all(path.parent().unwrap()).unwrap();
            fs::write(path, bytes).unwrap();
        }
        let result = panic::catch_unwind(AssertUnwindSafe(|| run(&dir)));
        let prefix = format!("{}/", dir.display());
        let text = match result {
            Err(_) => {
                failures.push(format!("{}: panicked", row.what));
                continue;
            }
            Ok(Ok(())) => {
                failures.push(format!("{}: accepted", row.what));
                continue;
            }
            Ok(Err(error)) => error.to_string().replace(&prefix, ""),
        };
        if text.len() > 1000 || text.contains('\n') {
            failures.push(format!(
                "{}: the message is not one short line ({} bytes)",
                row.what,
                text.len()
            ));
        }
        let expected_start = format!("{}: ", row.location);
        if !text.starts_with(&expected_start) || !text.contains(row.message) {
            failures.push(format!(
                "{}: got \"{text}\", expected \"{}...{}...\"",
                row.what, expected_start, row.message
            ));
        }
        let _ = fs::remove_dir_all(&dir);
    }
    assert!(
        failures.is_empty(),
        "{} of {} rows failed:\n{}",
        failures.len(),
        rows.len(),
        failures.join("\n")
    );
}

/// Numbers that are NaN must not slip through range checks (NaN compares
/// false with everything): `samples (0/0)` was read as 0 samples and then
/// refused by the builder with no place in the file.
#[test]
fn nan_counts_are_refused_where_they_stand() {
    for (scene, location) in [
        ("samples (0/0)\nsphere 1 0 0 0\n", "t.ray:1:9: "),
        ("screen (0/0) 4\nsphere 1 0 0 0\n", "t.ray:1:8: "),
        ("grid (0/0) 1 1 sphere 1 0 0 0 end\n", "t.ray:1:6: "),
    ] {
        match stochray::lang::parse_str(scene, "t.ray", Path::new("")) {
            Err(e) => {
                let text = e.to_string();
                assert!(text.starts_with(location), "{scene:?}: {text}");
                assert!(text.contains("NaN"), "{scene:?}: {text}");
            }
            Ok(_) => panic!("{scene:?} was accepted"),
        }
    }
}

/// FIFOs named as the scene, an include, an image texture, a height field or
/// a colour map are refused at once: opening one for reading would wait for
/// a writer forever.
#[cfg(unix)]
#[test]
fn fifos_are_refused_without_blocking() {
    let dir = scratch(10_000);
    let fifo = dir.join("fifo");
    let made = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap();
    assert!(made.success());
    let scenes = [
        "#include \"fifo\"\nsphere 1 0 0 0\n",
        "sphere 1 0 0 0 texture image fifo\n",
        "heightfield fifo\n",
        "sphere 1 0 0 0 texture marble fifo\n",
    ];
    let (sender, receiver) = std::sync::mpsc::channel();
    let folder = dir.clone();
    std::thread::spawn(move || {
        let fifo_scene = run_file(&folder.join("fifo"));
        sender
            .send(("the scene itself".to_string(), fifo_scene))
            .unwrap();
        for (i, scene) in scenes.iter().enumerate() {
            let path = folder.join(format!("s{i}.ray"));
            fs::write(&path, scene).unwrap();
            sender.send((scene.to_string(), run_file(&path))).unwrap();
        }
    });
    for _ in 0..=scenes.len() {
        let (what, result) = receiver
            .recv_timeout(std::time::Duration::from_secs(20))
            .expect("reading a FIFO blocked");
        let text = result.expect_err(&what).to_string();
        assert!(text.contains("FIFO"), "{what}: {text}");
    }
    let _ = fs::remove_dir_all(&dir);
}

fn run_file(scene: &Path) -> Result<(), Error> {
    let desc = parse_file_with(scene, &ParseOptions::default())?;
    stochray::scene::build(&desc).map(|_| ())
}

/// A byte order mark, DOS line breaks and lone carriage returns are text
/// forms editors write; each reads as the plain scene does.
#[test]
fn byte_order_marks_and_carriage_returns_are_accepted() {
    let plain = "screen 4 4\nsamples 2\nsphere 1 0 0 0\n";
    for (what, text) in [
        ("a byte order mark", format!("\u{feff}{plain}")),
        ("CRLF", plain.replace('\n', "\r\n")),
        ("lone CR", plain.replace('\n', "\r")),
    ] {
        let desc = stochray::lang::parse_str(&text, "t.ray", Path::new(""))
            .unwrap_or_else(|e| panic!("{what}: {e}"));
        assert_eq!(desc.render.samples, 2, "{what}");
        assert_eq!(desc.objects.len(), 1, "{what}");
    }
    let error = stochray::lang::parse_str("screen 4 4\rsphere x", "t.ray", Path::new(""))
        .unwrap_err()
        .to_string();
    assert!(error.starts_with("t.ray:2:8: "), "{error}");
}
