//! Degenerate numbers and shapes: NaN and infinities in expressions,
//! zero-length normals, degenerate triangles, coincident points, huge and
//! tiny coordinates. Each scene must either be refused with a located error,
//! or build — with a located warning for what was dropped — and render a
//! 16×16 image at one sample per pixel in which no pixel is NaN or infinite.

use std::path::Path;

use stochray::render::{render, RenderConfig};

/// What a scene must do.
enum Expect {
    /// Refused: the error starts with this `FILE:LINE:COLUMN` and contains the text.
    Error(&'static str, &'static str),
    /// Builds with a warning at this place containing the text, and renders finite.
    Warning(&'static str, &'static str),
    /// Builds without warnings and renders finite.
    Renders,
}

use Expect::*;

/// Lights and a floor so that every case has something lit to look at.
const STAGE: &str = "eyep 0 -10 2 lookp 0 0 0 up 0 0 1\n\
                     light 1 point 3 -3 5\nlight 0.5 extended 1 -3 -3 5\n\
                     surface shiny diffuse 0.5 0.5 0.5 specular 0.5 0.5 0.5 specpow 20 reflect 0.5\n\
                     surface clear diffuse 0.1 0.1 0.1 specular 0.5 0.5 0.5 transp 0.9 index 1.5\n\
                     sphere shiny 1 0 0 0\n";

fn cases() -> Vec<(&'static str, &'static str, Expect)> {
    vec![
        // Rayshade reads these in double and draws nothing of the object
        // (round 9): it is left out with a warning at the number.
        (
            "NaN radius",
            "sphere (0/0) 0 0 0\n",
            Warning("t.ray:7:8", "number NaN is past the range"),
        ),
        (
            "radius past f32",
            "sphere 1e39 0 0 0\n",
            Warning("t.ray:7:8", "number 1e39 is past the range"),
        ),
        (
            "infinite coordinate",
            "sphere 1 (1/0) 0 0\n",
            Warning("t.ray:7:10", "number inf is past the range"),
        ),
        (
            "NaN in a transform",
            "sphere 1 0 0 0 translate (0/0) 0 0\n",
            Warning("t.ray:7:26", "number NaN is past the range"),
        ),
        (
            "radius whose square is past f32",
            "sphere 2e19 0 0 0\n",
            Warning("t.ray:7:1", "too large to compute with in f32"),
        ),
        (
            "NaN in the camera",
            "fov (0/0)\n",
            Error("t.ray:7:5", "not a finite number (NaN)"),
        ),
        (
            "triangle with coincident points",
            "triangle 0 0 0 0 0 0 1 0 0\n",
            Warning("t.ray:7:1", "zero-area triangle; object ignored"),
        ),
        (
            "sphere of a printed negative zero radius",
            "sphere -0.000000088198 0 0 0\n",
            Warning("t.ray:7:1", "negative radius; object ignored"),
        ),
        (
            "polygon of two vertices",
            "polygon 0 0 0 1 0 0\n",
            Warning("t.ray:7:1", "at least three vertices; object ignored"),
        ),
        (
            "cylinder of negative radius",
            "cylinder -1 0 0 0 0 0 1\n",
            Warning("t.ray:7:1", "negative radius; object ignored"),
        ),
        (
            "triangle with collinear points",
            "triangle 0 0 0 1 0 0 2 0 0\n",
            Warning("t.ray:7:1", "zero-area triangle"),
        ),
        (
            "triangle with zero-length normals",
            "triangle 0 0 0 0 0 0  1 0 0 0 0 0  0 1 0 0 0 0\n",
            Warning("t.ray:7:1", "zero vertex normal"),
        ),
        (
            "polygon with all points coincident",
            "poly 1 1 1 1 1 1 1 1 1 1 1 1\n",
            Warning("t.ray:7:1", "collinear polygon"),
        ),
        (
            "plane with a zero normal",
            "plane 0 0 0 0 0 0\n",
            Warning("t.ray:7:1", "zero plane normal"),
        ),
        (
            "disc with a zero normal",
            "disc 1 0 0 0 0 0 0\n",
            Warning("t.ray:7:1", "zero disc normal"),
        ),
        (
            "cylinder with coincident ends",
            "cylinder 1 0 0 0 0 0 0\n",
            Warning("t.ray:7:1", "of zero length"),
        ),
        (
            "cone with coincident ends",
            "cone 1 0 0 0 0.5 0 0 0\n",
            Warning("t.ray:7:1", "of zero length"),
        ),
        (
            "box of zero volume",
            "box 1 1 1 1 1 1\n",
            Warning("t.ray:7:1", "zero thickness"),
        ),
        (
            "sphere of zero radius",
            "sphere 0 2 0 0\n",
            Warning("t.ray:7:1", "zero radius; object ignored"),
        ),
        (
            "scale by zero",
            "sphere 1 2 0 0 scale 0 0 0\n",
            Error("t.ray:7:22", "scale factor of zero"),
        ),
        (
            "rotation about no axis (Rayshade warns and scales by cos 45°)",
            "sphere 1 2 0 0 rotate 0 0 0 45\n",
            Warning("t.ray:7:23", "scaled by the angle's cosine"),
        ),
        (
            "huge sphere far away",
            "sphere 1e30 0 1e31 0\n",
            // Rayshade does not draw it (its radius squared overflows):
            // left out with a warning, as round 9 measured.
            Warning("t.ray:7:1", "too large to compute with in f32"),
        ),
        (
            "huge coordinates",
            "triangle -1e30 1e30 -1 1e30 1e30 -1 0 -1e30 -1\n",
            Renders,
        ),
        (
            "tiny sphere",
            "sphere 1e-30 0 -5 1\n",
            Warning("t.ray:7:1", "zero radius"),
        ),
        (
            "tiny triangle",
            "triangle 0 -5 1 1e-30 -5 1 0 -5 1.00000000000000000000000000001\n",
            Warning("t.ray:7:1", "zero-area triangle"),
        ),
        (
            "directional light toward nothing",
            "light 1 directional 0 0 0\n",
            Error("t.ray:7:21", "needs a nonzero direction"),
        ),
        (
            "extended light of zero radius",
            "light 1 extended 0 0 -3 3\n",
            Renders,
        ),
        ("light inside the sphere", "light 1 point 0 0 0\n", Renders),
        ("huge light", "light 1e30 point 0 -5 5\n", Renders),
        (
            "glass sphere in front",
            "sphere clear 0.5 1 -3 0\n",
            Renders,
        ),
        (
            "huge sphere of moderate radius",
            "sphere 1e15 0 2e15 0\n",
            Renders,
        ),
        (
            "coincident eye and light",
            "light 1 point 0 -10 2\n",
            Renders,
        ),
    ]
}

#[test]
fn degenerate_scenes_are_refused_or_warned_and_render_finite() {
    let mut failures = Vec::new();
    for (what, line, expect) in cases() {
        let source = format!("{STAGE}{line}");
        let outcome =
            stochray::lang::parse_str(&source, "t.ray", Path::new("")).and_then(|mut desc| {
                desc.render.width = 16;
                desc.render.height = 16;
                desc.render.samples = 1;
                // The parser's warnings (e.g. a transform it ignores), then the builder's.
                let mut warnings = desc.warnings.clone();
                stochray::scene::build(&desc).map(|(scene, built)| {
                    warnings.extend(built);
                    (scene, warnings)
                })
            });
        match (outcome, &expect) {
            (Err(e), Error(location, text)) => {
                let message = e.to_string();
                if !message.starts_with(&format!("{location}: ")) || !message.contains(text) {
                    failures.push(format!(
                        "{what}: error \"{message}\", expected {location} ...{text}"
                    ));
                }
            }
            (Err(e), _) => failures.push(format!("{what}: refused: {e}")),
            (Ok(_), Error(..)) => failures.push(format!("{what}: accepted")),
            (Ok((scene, warnings)), _) => {
                let warned = warnings.iter().map(|w| w.to_string()).collect::<Vec<_>>();
                match &expect {
                    Warning(location, text) => {
                        let wanted = format!("{location}: warning: ");
                        if !warned
                            .iter()
                            .any(|w| w.starts_with(&wanted) && w.contains(text))
                        {
                            failures.push(format!(
                                "{what}: warnings {warned:?}, expected {location} ...{text}"
                            ));
                        }
                    }
                    _ => {
                        if !warned.is_empty() {
                            failures.push(format!("{what}: unexpected warnings {warned:?}"));
                        }
                    }
                }
                let config = RenderConfig {
                    threads: 1,
                    ..RenderConfig::default()
                };
                let image = render(&scene, &config, &|_| {}).expect("renders").image;
                let bad = image
                    .pixels
                    .iter()
                    .filter(|p| !(p.x.is_finite() && p.y.is_finite() && p.z.is_finite()))
                    .count();
                if bad > 0 {
                    failures.push(format!("{what}: {bad} pixels are not finite"));
                }
            }
        }
    }
    assert!(
        failures.is_empty(),
        "{} cases failed:\n{}",
        failures.len(),
        failures.join("\n")
    );
}
