//! The parser's core: the token cursor, the statement loop, numbers, vectors
//! and colours, and the checks made once the whole file is read. The
//! statements themselves live beside it, one file per family: `view.rs`
//! (camera and render options), `lights.rs`, `surfaces.rs`, `objects.rs`,
//! `textures.rs`, `expr.rs` (numbers, expressions and `define`).
//!
//! The grammar is Rayshade 4.0's (`yacc.y`); every construct's file says which
//! rule it follows. Errors are values located at the token that caused them.

use std::collections::{HashMap, VecDeque};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use super::keywords::{
    did_you_mean, is_rayshade_keyword, suggestion_suffix, supported_statements, SURFACE_PROPERTIES,
};
use super::token::{Token, TokenKind, TokenSource};
use crate::error::{Error, Result, SourceLocation};
use crate::math::{Color, Vec3};
use crate::scene::description::{ObjectDesc, SceneDescription, SurfaceId};

pub struct Parser<S: TokenSource> {
    source: S,
    /// Tokens read from `source` but not consumed yet.
    lookahead: VecDeque<Token>,
    base_dir: PathBuf,
    pub(super) scene: SceneDescription,
    /// Named surfaces; a redefinition replaces the name's entry (Rayshade
    /// warns and uses the newest), earlier uses keep the old surface.
    pub(super) surface_names: HashMap<String, SurfaceId>,
    /// Rayshade's `CurSurf` stack, set by `applysurf`: the surface of objects
    /// that name none. One level until aggregates (`list ... end`) exist.
    pub(super) applied_surfaces: Vec<Option<SurfaceId>>,
    /// Rayshade's `DefaultSurface`, added to the scene the first time
    /// `cursurf` needs it as a surface of its own.
    pub(super) default_surface: Option<SurfaceId>,
    /// Surfaces written out in place (no name), by their fields' folded key
    /// ([`crate::scene::description::SurfaceKey::folded`]): a program that writes the same `applysurf`
    /// before each of a million objects adds one surface, not a million.
    pub(super) unnamed_surfaces: HashMap<u64, SurfaceId>,
    /// Variables from `define`.
    pub(super) variables: HashMap<String, f64>,
    /// Variables from `define` whose value varies with time (for transforms).
    pub(super) time_variables: HashMap<String, crate::scene::animation::TimeExpr>,
    /// Nesting of parenthesised expressions, bounded so no input overflows the stack.
    pub(super) expression_depth: u32,
    /// The last `eyep`, `lookp` or `up`, blamed if the view is degenerate.
    pub(super) camera_location: Option<SourceLocation>,
    /// Objects defined by `name NAME ...`, for `object NAME` (see `objects.rs`).
    pub(super) named_objects: HashMap<String, Arc<ObjectDesc>>,
    /// How deep each named object nests (see `objects.rs`), by its address:
    /// every body an instance can name is in `named_objects`, so alive.
    pub(super) named_depths: HashMap<*const ObjectDesc, usize>,
    /// How many primitives each named object stands for, through its
    /// instances (see `objects.rs`), by its address.
    pub(super) named_primitives: HashMap<*const ObjectDesc, u64>,
    /// Plain triangles at the top level, gathered into meshes.
    pub(super) triangle_run: super::triangle_runs::TriangleRun,
    /// Object statements being read (nested: lists, CSG, named bodies): in
    /// them a number past f32's range drops the object instead of the file.
    pub(super) objects_open: u32,
    /// The first number past f32's range (or infinite, or NaN) read in the
    /// innermost object statement open, with its place.
    pub(super) far_number: Option<(SourceLocation, f64)>,
    /// Objects dropped for such numbers, and the place of the last one not
    /// warned about (see `objects.rs`).
    pub(super) far_objects_dropped: usize,
    pub(super) far_objects_last: Option<SourceLocation>,
    /// While set, a finite number larger than [`FAR_CLAMP`] is taken as
    /// ±[`FAR_CLAMP`] with a warning instead (a box's or triangle's corners,
    /// a light's intensity, the lens): what Rayshade's doubles draw of such
    /// numbers, stochray draws from that one (`expr.rs`).
    pub(super) clamping_far: bool,
    /// Whether the statement being read has warned of a clamp already.
    pub(super) clamped_far: bool,
}

/// The magnitude numbers past f32's range are clamped to where that gives
/// Rayshade's image: a box or triangle 10³⁰ wide is a wall or floor as one
/// 10³⁹ wide is, a light of 10³⁰ whitens every point it reaches, as one of
/// 10³⁹ does, and products of it with the scene's other numbers stay
/// within f32 (10³⁰ × 10⁸ < 3.4·10³⁸).
pub(super) const FAR_CLAMP: f64 = 1e30;

impl<S: TokenSource> Parser<S> {
    pub fn new(source: S, base_dir: &Path) -> Parser<S> {
        Parser {
            source,
            lookahead: VecDeque::new(),
            base_dir: base_dir.to_path_buf(),
            scene: SceneDescription::default(),
            surface_names: HashMap::new(),
            applied_surfaces: vec![None],
            default_surface: None,
            unnamed_surfaces: HashMap::new(),
            variables: HashMap::new(),
            time_variables: HashMap::new(),
            expression_depth: 0,
            camera_location: None,
            named_objects: HashMap::new(),
            named_depths: HashMap::new(),
            named_primitives: HashMap::new(),
            triangle_run: Default::default(),
            objects_open: 0,
            far_number: None,
            far_objects_dropped: 0,
            far_objects_last: None,
            clamping_far: false,
            clamped_far: false,
        }
    }

    /// `read` with numbers past [`FAR_CLAMP`] clamped to it (with a warning).
    pub(super) fn with_far_clamped<T>(
        &mut self,
        read: impl FnOnce(&mut Self) -> Result<T>,
    ) -> Result<T> {
        let outer = std::mem::replace(&mut self.clamping_far, true);
        let warned = std::mem::replace(&mut self.clamped_far, false);
        let result = read(self);
        self.clamping_far = outer;
        self.clamped_far = warned;
        result
    }

    /// Rayshade's `Items`: statements up to the end of the input.
    pub fn parse_scene(mut self) -> Result<SceneDescription> {
        while self.peek()?.kind != TokenKind::Eof {
            self.read_plain_triangles();
            self.parse_statement()?;
        }
        self.triangle_run.finish(&mut self.scene.objects);
        self.finish_far_objects();
        super::coincident::drop_hidden_copies(
            &mut self.scene.objects,
            super::coincident::Aggregate::List,
        );
        let preprocessor_warnings = self.source.take_warnings();
        self.scene.warnings.splice(0..0, preprocessor_warnings);
        let end = self.peek()?.location.clone();
        self.check_scene(&end)?;
        Ok(self.scene)
    }

    /// The triangles of a long run read straight from the text while the
    /// statement ahead is a plain one of the run (see
    /// [`TokenSource::plain_triangles`]): a million-triangle list goes at the
    /// speed of a scan of its bytes, its numbers read beside the parser.
    fn read_plain_triangles(&mut self) {
        let Some((surface, numbers, file)) = self.triangle_run.plain_kind() else {
            return;
        };
        if self.lookahead.len() != 1 {
            return;
        }
        let ahead = &self.lookahead[0];
        if !ahead.is_word("triangle") || ahead.location.file != file {
            return;
        }
        // The name must read as the run's surface, as `parse_surface_spec`
        // would read it.
        let Some(name) = self.scene.surfaces[surface.0 as usize].name.as_deref() else {
            return;
        };
        if self.surface_names.get(name) != Some(&surface)
            || is_rayshade_keyword(name)
            || SURFACE_PROPERTIES.contains(&name)
        {
            return;
        }
        let (text, places) = self.triangle_run.plain_buffers();
        let mut run = super::token::PlainTriangles {
            surface: name,
            numbers,
            file: &file,
            text,
            places,
        };
        if let Some(place) = self.source.plain_triangles(&mut run, &ahead.location) {
            self.lookahead[0].location = place;
            self.triangle_run.plain_read(numbers);
        }
    }

    // ----- the token cursor -----

    /// The token `ahead` positions past the next one (0 = the next one).
    pub(super) fn peek_nth(&mut self, ahead: usize) -> Result<&Token> {
        while self.lookahead.len() <= ahead {
            let token = self.source.next_token()?;
            self.lookahead.push_back(token);
        }
        Ok(&self.lookahead[ahead])
    }

    pub(super) fn peek(&mut self) -> Result<&Token> {
        self.peek_nth(0)
    }

    pub(super) fn advance(&mut self) -> Result<Token> {
        self.peek()?;
        Ok(self
            .lookahead
            .pop_front()
            .expect("peek filled the lookahead"))
    }

    /// Puts tokens back in front of the stream (used to split a file-name token
    /// inside an expression).
    pub(super) fn push_front(&mut self, tokens: Vec<Token>) {
        for token in tokens.into_iter().rev() {
            self.lookahead.push_front(token);
        }
    }

    /// The next token's text if it is a word, without consuming it.
    pub(super) fn peek_word(&mut self) -> Result<Option<String>> {
        Ok(self.peek()?.word().map(str::to_string))
    }

    /// Consumes the next token if it is the word `word`.
    pub(super) fn eat_word(&mut self, word: &str) -> Result<bool> {
        if self.peek()?.is_word(word) {
            self.advance()?;
            Ok(true)
        } else {
            Ok(false)
        }
    }

    pub(super) fn next_starts_number(&mut self) -> Result<bool> {
        Ok(self.peek()?.starts_number())
    }

    // ----- statements -----

    fn parse_statement(&mut self) -> Result<()> {
        let token = self.advance()?;
        let location = token.location.clone();
        let word = match token.kind {
            TokenKind::Word(word) => word,
            TokenKind::Symbol('#') => return Err(self.preprocessor_error(&location)),
            TokenKind::Path(path) if path.starts_with("//") => {
                return Err(Error::scene(
                    &location,
                    "'//' does not start a comment in Rayshade; use /* ... */",
                ))
            }
            TokenKind::Number(_) => {
                return Err(Error::scene(
                    &location,
                    format!(
                    "expected a statement, found {} (too many numbers for the statement before?)",
                    token.kind
                ),
                ))
            }
            other => {
                return Err(Error::scene(
                    &location,
                    format!("expected a statement, found {other}"),
                ))
            }
        };
        match word.as_str() {
            "eyep" => self.parse_eyep(location),
            "lookp" => self.parse_lookp(location),
            "up" => self.parse_up(location),
            "fov" => self.parse_fov(),
            "screen" | "resolution" => self.parse_screen(),
            "aperture" => self.parse_aperture(),
            "focaldist" => self.parse_focaldist(),
            "sample" | "samples" => self.parse_samples(),
            "background" => self.parse_background(),
            "maxdepth" => self.parse_maxdepth(),
            "cutoff" => self.parse_cutoff(),
            "outfile" => self.parse_outfile(),
            "light" => self.parse_light(location),
            "surface" => self.parse_surface_definition(location),
            "applysurf" => self.parse_applysurf(),
            "define" => self.parse_define(),
            "print" => self.parse_print(location),
            "atmosphere" => self.parse_atmosphere(),
            "frames" => self.parse_frames(),
            "starttime" => self.parse_starttime(),
            "framelength" => self.parse_framelength(),
            "shutter" => self.parse_shutter(),
            "window" => self.parse_window(location),
            "crop" => self.parse_crop(),
            "eyesep" => self.parse_eyesep(),
            "contrast" => self.parse_contrast(),
            "shadowtransp" => self.parse_shadowtransp(),
            "report" => self.parse_report(),
            "filter" => self.parse_filter(),
            w if super::objects::starts_object_statement(w) => self.parse_object(&word, location),
            "texture" => Err(Error::scene(
                &location,
                "'texture' must follow the object it applies to",
            )),
            "end" => Err(Error::scene(
                &location,
                "'end' without a list, grid or CSG object to close",
            )),
            "noshadow" => Err(Error::scene(
                &location,
                "'noshadow' must end a light (other than an ambient one) or be a surface property",
            )),
            w if SURFACE_PROPERTIES.contains(&w) => Err(Error::scene(
                &location,
                format!(
                    "'{w}' cannot start a statement; surface properties follow \
                     'surface NAME' or an object's keyword"
                ),
            )),
            w if is_rayshade_keyword(w) => Err(Error::scene(
                &location,
                format!("'{w}' cannot start a statement"),
            )),
            w => {
                let suggestion = did_you_mean(w, supported_statements());
                Err(Error::scene(
                    &location,
                    format!("unknown keyword '{w}'{}", suggestion_suffix(suggestion)),
                ))
            }
        }
    }

    /// A `#` the preprocessor left: one that does not start its line.
    fn preprocessor_error(&mut self, location: &SourceLocation) -> Error {
        Error::scene(
            location,
            "'#' is only valid at the start of a line (a preprocessor directive)",
        )
    }

    // ----- numbers, vectors, colours -----

    /// Rayshade's `Expr`: one number, with its location.
    pub(super) fn expect_number_at(&mut self, what: &str) -> Result<(f32, SourceLocation)> {
        self.number_or_error("a number", what)
    }

    pub(super) fn expect_number(&mut self, what: &str) -> Result<f32> {
        Ok(self.expect_number_at(what)?.0)
    }

    /// A number that must not be negative (radii, apertures).
    pub(super) fn expect_non_negative(&mut self, what: &str) -> Result<f32> {
        let (value, location) = self.expect_number_at(what)?;
        if value < 0.0 {
            return Err(Error::scene(
                &location,
                format!("{what} must not be negative (got {value})"),
            ));
        }
        Ok(value)
    }

    /// Rayshade's `IExpr` (a number truncated toward zero, as C's `(int)`)
    /// checked to lie in `min..=max`.
    pub(super) fn expect_count(&mut self, what: &str, min: u32, max: u32) -> Result<u32> {
        let (value, location) = self.expect_number_at(what)?;
        // Inside an object a NaN only marks the object to be left out (as a
        // number past f32's range does), but no count can be read from one.
        if value.is_nan() {
            return Err(Error::scene(&location, format!("{what} is NaN")));
        }
        let truncated = value.trunc();
        if truncated < min as f32 || truncated > max as f32 {
            return Err(Error::scene(
                &location,
                format!("{what} must be between {min} and {max} (got {value})"),
            ));
        }
        Ok(truncated as u32)
    }

    /// A signed number literal read by [`TokenSource::plain_number`] past
    /// the tokens already looked at (none, or the sign or number that
    /// starts it), `None` with nothing consumed if the next number is not
    /// one (an expression, a variable, an error to report).
    fn plain_number(&mut self) -> Option<f64> {
        let sign = match self.lookahead.front() {
            None => return self.source.plain_number(true),
            Some(_) if self.lookahead.len() > 1 => return None,
            // Past f32's range: the checked path says what that means here.
            Some(Token {
                kind: TokenKind::Number(value),
                ..
            }) if value.abs() <= f32::MAX as f64 => {
                let value = *value;
                self.lookahead.clear();
                return Some(value);
            }
            Some(token) if token.is_symbol('-') => -1.0,
            Some(token) if token.is_symbol('+') => 1.0,
            Some(_) => return None,
        };
        let magnitude = self.source.plain_number(false)?;
        self.lookahead.clear();
        Some(sign * magnitude)
    }

    /// [`Parser::number_or_error`]'s number without its place: a literal
    /// within f32's range by the fast path.
    pub(super) fn expect_plain_number(&mut self, expected: &str, what: &str) -> Result<f32> {
        if self.clamping_far {
            // The checked path, which clamps and says where.
            return Ok(self.number_or_error(expected, what)?.0);
        }
        match self.plain_number() {
            Some(value) => Ok(value as f32),
            None => Ok(self.number_or_error(expected, what)?.0),
        }
    }

    /// Rayshade's `Vector`: three numbers.
    pub(super) fn expect_vector_at(&mut self, what: &str) -> Result<(Vec3, SourceLocation)> {
        let (x, location) = self.number_or_error("3 numbers", what)?;
        let y = self.expect_plain_number("3 numbers", what)?;
        let z = self.expect_plain_number("3 numbers", what)?;
        Ok((Vec3::new(x, y, z), location))
    }

    pub(super) fn expect_vector(&mut self, what: &str) -> Result<Vec3> {
        let x = self.expect_plain_number("3 numbers", what)?;
        let y = self.expect_plain_number("3 numbers", what)?;
        let z = self.expect_plain_number("3 numbers", what)?;
        Ok(Vec3::new(x, y, z))
    }

    /// Rayshade's `Color`: three numbers.
    pub(super) fn expect_color(&mut self, what: &str) -> Result<Color> {
        self.expect_vector(what)
    }

    /// Rayshade's `Intensity`: one number for grey, or three.
    pub(super) fn expect_intensity(&mut self, what: &str) -> Result<Color> {
        let (first, _) = self.number_or_error("1 or 3 numbers", what)?;
        if !self.next_starts_number()? {
            return Ok(Color::splat(first));
        }
        let (second, _) = self.number_or_error("1 or 3 numbers", what)?;
        let (third, _) = self.number_or_error("1 or 3 numbers", what)?;
        Ok(Color::new(first, second, third))
    }

    /// Rayshade's `Filename`: a word or a path, resolved against the scene's folder.
    pub(super) fn expect_file_name(&mut self, what: &str) -> Result<(String, SourceLocation)> {
        let token = self.advance()?;
        match token.kind {
            TokenKind::Word(name) | TokenKind::Path(name) => Ok((name, token.location)),
            other => {
                // Rayshade's file names are bare words; quotes are a habit
                // from other languages worth pointing out.
                let hint = if other == TokenKind::Symbol('"') {
                    " (Rayshade's file names are written without quotes: outfile x.png)"
                } else {
                    ""
                };
                Err(Error::scene(
                    &token.location,
                    format!("expected a file name for {what}, found {other}{hint}"),
                ))
            }
        }
    }

    pub(super) fn resolve_path(&self, name: &str) -> PathBuf {
        self.base_dir.join(name)
    }

    // ----- whole-scene checks -----

    fn check_scene(&self, end: &SourceLocation) -> Result<()> {
        if self.scene.objects.is_empty() {
            return Err(Error::scene(end, "no objects in scene"));
        }
        let camera = &self.scene.camera;
        if let Some(location) = &self.camera_location {
            let view = camera.look - camera.eye;
            if view.length_squared() == 0.0 {
                return Err(Error::scene(
                    location,
                    "the eye point and the look point are the same",
                ));
            }
            if rayshade_view_and_up_coincide(view, camera.up) {
                return Err(Error::scene(
                    location,
                    "the up vector is parallel to the viewing direction",
                ));
            }
        }
        Ok(())
    }
}

/// Rayshade's test of the view (viewing.c, in doubles): the view direction is
/// normalised unless it is shorter than EPSILON (1e-5), crossed with the up
/// vector as written, and Rayshade stops ("The view and up directions are
/// identical?") if that cross product is shorter than EPSILON. So an up vector
/// under 1e-5 stops it too, and one of 1e20 (or a look point 1e20 away, whose
/// squares f32 cannot hold) does not.
fn rayshade_view_and_up_coincide(view: Vec3, up: Vec3) -> bool {
    const EPSILON: f64 = 1e-5;
    let wide = |v: Vec3| [v.x, v.y, v.z].map(f64::from);
    let length = |v: [f64; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    let (mut dir, up) = (wide(view), wide(up));
    let look_dist = length(dir);
    if look_dist >= EPSILON {
        dir = dir.map(|c| c / look_dist);
    }
    let cross = [
        dir[1] * up[2] - dir[2] * up[1],
        dir[2] * up[0] - dir[0] * up[2],
        dir[0] * up[1] - dir[1] * up[0],
    ];
    let sine = length(cross);
    sine.is_nan() || sine < EPSILON
}
