//! Rayshade's keywords, which of them stochray reads yet, and "did you mean"
//! suggestions for misspelt words.

/// Every keyword of Rayshade 4.0's lexer (`lex.l`). None of them can name a
/// surface or a variable.
pub const RAYSHADE_KEYWORDS: &[&str] = &[
    "ambient",
    "aperture",
    "applysurf",
    "area",
    "atmosphere",
    "background",
    "blob",
    "blotch",
    "body",
    "box",
    "bump",
    "checker",
    "cloud",
    "cone",
    "component",
    "contrast",
    "crop",
    "cursurf",
    "cutoff",
    "cylinder",
    "cylindrical",
    "define",
    "diffuse",
    "difference",
    "directional",
    "disc",
    "end",
    "extended",
    "extinct",
    "eyep",
    "eyesep",
    "filter",
    "fbm",
    "fbmbump",
    "focaldist",
    "fog",
    "fogdeck",
    "fov",
    "framelength",
    "frames",
    "gauss",
    "gloss",
    "grid",
    "heightfield",
    "image",
    "index",
    "intersect",
    "jitter",
    "light",
    "list",
    "lookp",
    "map",
    "marble",
    "maxdepth",
    "mount",
    "mist",
    "name",
    "nojitter",
    "noshadow",
    "object",
    "outfile",
    "plane",
    "planar",
    "point",
    "poly",
    "polygon",
    "print",
    "quiet",
    "range",
    "reflect",
    "reflective",
    "report",
    "resolution",
    "rotate",
    "sample",
    "scale",
    "screen",
    "shadowtransp",
    "shutter",
    "sky",
    "smooth",
    "sphere",
    "spherical",
    "specular",
    "specpow",
    "spot",
    "starttime",
    "stripe",
    "surface",
    "textsurf",
    "texture",
    "tile",
    "torus",
    "transform",
    "translate",
    "translu",
    "translucency",
    "transp",
    "transparent",
    "triangle",
    "triangleuv",
    "union",
    "up",
    "uv",
    "verbose",
    "window",
    "windy",
    "wood",
];

/// Statements stochray reads, other than objects. `samples` is stochray's
/// synonym for `sample`.
pub const SETTING_STATEMENTS: &[&str] = &[
    "eyep",
    "lookp",
    "up",
    "fov",
    "screen",
    "resolution",
    "aperture",
    "focaldist",
    "sample",
    "samples",
    "background",
    "maxdepth",
    "cutoff",
    "outfile",
    "light",
    "surface",
    "applysurf",
    "define",
    "atmosphere",
    "frames",
    "starttime",
    "framelength",
    "shutter",
    "window",
    "crop",
    "eyesep",
    "contrast",
    "shadowtransp",
    "report",
    "filter",
    "print",
];

/// The primitives stochray reads (each parsed in `objects.rs`).
pub const PRIMITIVES: &[&str] = &[
    "sphere",
    "triangle",
    "triangleuv",
    "poly",
    "polygon",
    "plane",
    "disc",
    "box",
    "cylinder",
    "cone",
    "torus",
    "blob",
    "heightfield",
    // stochray's extension (docs/LANGUAGE.md): an OBJ or PLY file.
    "mesh",
];

/// Aggregates and CSG operations, each closed by `end`.
pub const AGGREGATES: &[&str] = &["list", "grid", "union", "intersect", "difference"];

/// Every statement stochray reads: settings, objects, and named objects.
pub fn supported_statements() -> impl Iterator<Item = &'static str> {
    SETTING_STATEMENTS
        .iter()
        .chain(PRIMITIVES)
        .chain(AGGREGATES)
        .chain(&["name", "object"])
        .copied()
}

/// Rayshade's surface property keywords (`SurfComponent`).
pub const SURFACE_PROPERTIES: &[&str] = &[
    "ambient",
    "diffuse",
    "specular",
    "specpow",
    "reflect",
    "reflective",
    "transp",
    "transparent",
    "body",
    "index",
    "translu",
    "translucency",
    "extinct",
    "noshadow",
];

/// stochray's surface property extensions (see docs/LANGUAGE.md). They are not reserved
/// words: a file that defines a surface named `glossy` keeps using it.
pub const SURFACE_EXTENSIONS: &[&str] = &["glossy", "frosted"];

pub fn is_rayshade_keyword(word: &str) -> bool {
    RAYSHADE_KEYWORDS.contains(&word)
}

/// The candidate closest to `word` by edit distance, if it is close enough to
/// be a plausible typo: at most one edit per three characters, at least one.
pub fn did_you_mean<'a>(
    word: &str,
    candidates: impl IntoIterator<Item = &'a str>,
) -> Option<&'a str> {
    // Longer words are not typos of keywords; this also bounds the work.
    const MAX_LENGTH: usize = 64;
    let length = word.chars().count();
    if length == 0 || length > MAX_LENGTH {
        return None;
    }
    let budget = (length / 3).max(1);
    candidates
        .into_iter()
        .filter(|c| *c != word && c.chars().count() <= MAX_LENGTH)
        .map(|c| (edit_distance(word, c), c))
        .filter(|(distance, _)| *distance <= budget)
        .min_by_key(|(distance, _)| *distance)
        .map(|(_, c)| c)
}

/// Optimal string alignment distance: insertions, deletions, substitutions and
/// transpositions of neighbours each cost 1 (`spheer` is one edit from `sphere`).
pub fn edit_distance(a: &str, b: &str) -> usize {
    let a: Vec<char> = a.chars().collect();
    let b: Vec<char> = b.chars().collect();
    // rows[i][j]: distance between a[..i] and b[..j]; three rows suffice.
    let width = b.len() + 1;
    let mut before_previous = vec![0; width];
    let mut previous: Vec<usize> = (0..width).collect();
    let mut current = vec![0; width];
    for i in 1..=a.len() {
        current[0] = i;
        for j in 1..width {
            let substitution = usize::from(a[i - 1] != b[j - 1]);
            let mut best = (previous[j] + 1)
                .min(current[j - 1] + 1)
                .min(previous[j - 1] + substitution);
            if i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] {
                best = best.min(before_previous[j - 2] + 1);
            }
            current[j] = best;
        }
        std::mem::swap(&mut before_previous, &mut previous);
        std::mem::swap(&mut previous, &mut current);
    }
    previous[width - 1]
}

/// `" (did you mean 'x'?)"`, or nothing.
pub fn suggestion_suffix(suggestion: Option<&str>) -> String {
    match suggestion {
        Some(s) => format!(" (did you mean '{s}'?)"),
        None => String::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn edit_distances() {
        assert_eq!(edit_distance("", ""), 0);
        assert_eq!(edit_distance("abc", ""), 3);
        assert_eq!(edit_distance("", "ab"), 2);
        assert_eq!(edit_distance("chrom", "chrome"), 1);
        assert_eq!(edit_distance("spheer", "sphere"), 1);
        assert_eq!(edit_distance("kitten", "sitting"), 3);
        assert_eq!(edit_distance("difuse", "diffuse"), 1);
    }

    #[test]
    fn suggestions_only_for_plausible_typos() {
        let names = ["chrome", "glass", "red"];
        assert_eq!(did_you_mean("chrom", names), Some("chrome"));
        assert_eq!(did_you_mean("glas", names), Some("glass"));
        assert_eq!(did_you_mean("blue", names), None);
        assert_eq!(did_you_mean("xyz", Vec::<&str>::new()), None);
        assert_eq!(did_you_mean(&"x".repeat(1000), names), None);
    }

    #[test]
    fn keyword_tables_agree() {
        for word in supported_statements() {
            assert!(
                // `mesh` is stochray's extension (docs/LANGUAGE.md).
                is_rayshade_keyword(word) || word == "samples" || word == "mesh",
                "{word} is not a Rayshade keyword"
            );
        }
        for word in SURFACE_PROPERTIES {
            assert!(
                is_rayshade_keyword(word),
                "{word} is not a Rayshade keyword"
            );
        }
        for word in SURFACE_EXTENSIONS {
            assert!(!is_rayshade_keyword(word), "{word} must not be reserved");
        }
    }
}
