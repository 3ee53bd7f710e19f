//! Numbers: Rayshade's `Float` (a literal with an optional sign) and
//! `ParenExpr` (a parenthesised expression), read through one place so every
//! number of the language accepts both; and `define NAME value`.
//!
//! Expressions follow `yacc.y`: `+ -` bind loosest, then `* / %`, then unary
//! minus and plus, then right-associative `^`. `%` is C's remainder of the two
//! operands truncated to integers, as Rayshade's `ModExpr`. Names are
//! variables from `define`, the constants `pi`, `dtor`, `rtod` (and `rotd`,
//! the spelling in stochray's spec), and the functions `sin cos tan asin acos
//! atan sqrt` (one argument, radians) and `hypot` (two), as in Rayshade's
//! `symtab.c`.
//!
//! `time`, `frame` and `linear(t0, v0, t1, v1)` (Rayshade's `LinearTime`) make
//! a value vary with time. As in Rayshade, only the arguments of transforms
//! (`animated_number`, Rayshade's `AnimExpr`) and `define`s may do so; they are
//! kept as a [`TimeExpr`] tree, evaluated by the builder at every frame and ray
//! time. Everything else is folded to a constant as it is read.

use super::keywords::{did_you_mean, is_rayshade_keyword, suggestion_suffix};
use super::parser::{Parser, FAR_CLAMP};
use super::token::{Token, TokenKind, TokenSource};
use crate::error::{Error, Result, SourceLocation, Warning};
use crate::scene::animation::{BinaryOp, Function, TimeExpr};

/// Deeper nesting than this is surely not a scene, and must not overflow the stack.
const MAX_EXPRESSION_DEPTH: u32 = 200;

const ADDITIVE: u8 = 1;
const MULTIPLICATIVE: u8 = 2;
const UNARY: u8 = 3;
const POWER: u8 = 4;

const CONSTANTS: &[(&str, f64)] = &[
    ("pi", std::f64::consts::PI),
    ("dtor", std::f64::consts::PI / 180.0),
    ("rtod", 180.0 / std::f64::consts::PI),
    ("rotd", 180.0 / std::f64::consts::PI),
];

const ANIMATION_NAMES: &[&str] = &["time", "frame", "linear"];

const FUNCTIONS: &[(&str, usize)] = &[
    ("sin", 1),
    ("cos", 1),
    ("tan", 1),
    ("asin", 1),
    ("acos", 1),
    ("atan", 1),
    ("sqrt", 1),
    ("hypot", 2),
    ("linear", 4),
];

impl<S: TokenSource> Parser<S> {
    /// One number of the language, as f32, for `what` ("the sphere's radius");
    /// `expected` says what was expected there ("a number", "3 numbers").
    pub(super) fn number_or_error(
        &mut self,
        expected: &str,
        what: &str,
    ) -> Result<(f32, SourceLocation)> {
        let (value, location) = self.number_value(expected, what)?;
        Ok((value as f32, location))
    }

    /// Rayshade's `AnimExpr`: a number that may vary with time (the arguments
    /// of transforms). Constants come back as [`TimeExpr::Constant`], already
    /// checked to be finite and within f32's range.
    pub(super) fn animated_number(&mut self, what: &str) -> Result<(TimeExpr, SourceLocation)> {
        let (value, location) = self.expression_value("a number", what)?;
        if let Some(constant) = value.constant() {
            self.check_finite(constant, what, &location)?;
        }
        Ok((value, location))
    }

    /// One number as f64, finite and within f32's range; it must not vary
    /// with time (Rayshade's `Expr`: "Illegal expression use").
    fn number_value(&mut self, expected: &str, what: &str) -> Result<(f64, SourceLocation)> {
        let (value, location) = self.constant_value(expected, what)?;
        if self.clamping_far && value.is_finite() && value.abs() > FAR_CLAMP {
            return Ok((self.clamp_far(value, what, &location), location));
        }
        self.check_finite(value, what, &location)?;
        Ok((value, location))
    }

    /// A finite `value` past [`FAR_CLAMP`] read where [`Parser::with_far_clamped`]
    /// is set: ±[`FAR_CLAMP`], with a warning at the first in the statement.
    pub(super) fn clamp_far(&mut self, value: f64, what: &str, location: &SourceLocation) -> f64 {
        if std::mem::replace(&mut self.clamped_far, true) {
            return FAR_CLAMP.copysign(value);
        }
        self.scene.warnings.push(Warning {
            location: location.clone(),
            message: format!(
                "{what}: {value:e} is past the range stochray computes in (f32); taken as \
                 {:e}, which renders as Rayshade's doubles render the number written",
                FAR_CLAMP.copysign(value)
            ),
        });
        FAR_CLAMP.copysign(value)
    }

    /// A number is usable where it is read if it is finite and within f32's
    /// range, which stochray computes in. Rayshade reads numbers in double:
    /// inside an object statement one past f32 (1e39, 1e300, or infinite
    /// past double's range, or a NaN of an expression) is noted in
    /// `far_number` and its object dropped (`objects.rs`), as Rayshade draws
    /// nothing of such objects or cannot in f32; elsewhere (the screen, the
    /// camera, lights, surfaces) it is an error.
    fn check_finite(&mut self, value: f64, what: &str, location: &SourceLocation) -> Result<()> {
        if value.is_finite() && value.abs() <= f32::MAX as f64 {
            return Ok(());
        }
        if self.objects_open > 0 {
            if self.far_number.is_none() {
                self.far_number = Some((location.clone(), value));
            }
            return Ok(());
        }
        let message = if value.is_finite() {
            format!(
                "{what} is past the range of numbers stochray computes with \
                 ({value:e}; at most about 3.4e38)"
            )
        } else {
            format!("{what} is not a finite number ({value})")
        };
        Err(Error::scene(location, message))
    }

    /// One number as f64, which must not vary with time.
    fn constant_value(&mut self, expected: &str, what: &str) -> Result<(f64, SourceLocation)> {
        let (value, location) = self.expression_value(expected, what)?;
        let Some(value) = value.constant() else {
            return Err(Error::scene(
                &location,
                format!(
                    "{what} cannot vary with time: only the arguments of translate, \
                     scale, rotate and transform (and define) may use time, frame or linear"
                ),
            ));
        };
        Ok((value, location))
    }

    /// Rayshade's `print EXPR` (a statement of the top level only): Rayshade
    /// writes the value with C's `%f` to its standard error as it reads the
    /// file; stochray hands it on as a note located at the statement.
    pub(super) fn parse_print(&mut self, location: SourceLocation) -> Result<()> {
        let (value, _) = self.constant_value("a number", "print")?;
        self.scene.warnings.push(Warning {
            location,
            message: format!("print: {value:.6}"),
        });
        Ok(())
    }

    /// Rayshade's `Float` (a sign and a literal) or `ParenExpr`; stochray also
    /// takes a sign before a parenthesised expression.
    fn expression_value(
        &mut self,
        expected: &str,
        what: &str,
    ) -> Result<(TimeExpr, SourceLocation)> {
        // Moved out of the token, not cloned: this runs for every number.
        let Token { kind, location } = self.advance()?;
        let value = match kind {
            TokenKind::Number(value) => TimeExpr::Constant(value),
            TokenKind::Symbol(sign @ ('-' | '+')) => {
                let next = self.advance()?;
                let magnitude = match next.kind {
                    TokenKind::Number(value) => TimeExpr::Constant(value),
                    TokenKind::Symbol('(') => self.parse_parenthesised(&next.location)?,
                    other => return Err(expected_error(&next.location, expected, what, &other)),
                };
                if sign == '-' {
                    negate(magnitude)
                } else {
                    magnitude
                }
            }
            TokenKind::Symbol('(') => self.parse_parenthesised(&location)?,
            other => return Err(expected_error(&location, expected, what, &other)),
        };
        Ok((value, location))
    }

    /// The rest of `( expr )`, the `(` at `open` already consumed.
    fn parse_parenthesised(&mut self, open: &SourceLocation) -> Result<TimeExpr> {
        let value = self.parse_expression(ADDITIVE)?;
        self.split_path_token()?;
        let close = self.advance()?;
        if !close.is_symbol(')') {
            return Err(Error::scene(
                &close.location,
                format!(
                    "expected ')' to close the '(' at {}:{}, found {}",
                    open.line, open.column, close.kind
                ),
            ));
        }
        Ok(value)
    }

    /// Operators of at least `min_precedence` (precedence climbing).
    fn parse_expression(&mut self, min_precedence: u8) -> Result<TimeExpr> {
        let location = self.peek()?.location.clone();
        self.expression_depth += 1;
        if self.expression_depth > MAX_EXPRESSION_DEPTH {
            return Err(Error::scene(&location, "expression nested too deeply"));
        }
        let result = self.parse_operators(min_precedence);
        self.expression_depth -= 1;
        result
    }

    fn parse_operators(&mut self, min_precedence: u8) -> Result<TimeExpr> {
        let mut left = self.parse_operand()?;
        loop {
            self.split_path_token()?;
            let operator = self.peek()?.clone();
            let TokenKind::Symbol(symbol) = operator.kind else {
                break;
            };
            let (op, precedence, right_associative) = match symbol {
                '+' => (BinaryOp::Add, ADDITIVE, false),
                '-' => (BinaryOp::Subtract, ADDITIVE, false),
                '*' => (BinaryOp::Multiply, MULTIPLICATIVE, false),
                '/' => (BinaryOp::Divide, MULTIPLICATIVE, false),
                '%' => (BinaryOp::Remainder, MULTIPLICATIVE, false),
                '^' => (BinaryOp::Power, POWER, true),
                _ => break,
            };
            if precedence < min_precedence {
                break;
            }
            self.advance()?;
            let next_min = if right_associative {
                precedence
            } else {
                precedence + 1
            };
            let right = self.parse_expression(next_min)?;
            left = apply_binary(op, left, right, &operator.location)?;
        }
        Ok(left)
    }

    fn parse_operand(&mut self) -> Result<TimeExpr> {
        self.split_path_token()?;
        let token = self.advance()?;
        match token.kind {
            TokenKind::Number(value) => Ok(TimeExpr::Constant(value)),
            TokenKind::Symbol('-') => Ok(negate(self.parse_expression(UNARY)?)),
            TokenKind::Symbol('+') => self.parse_expression(UNARY),
            TokenKind::Symbol('(') => self.parse_parenthesised(&token.location),
            TokenKind::Word(name) => {
                if self.peek()?.is_symbol('(') {
                    self.parse_call(&name, &token.location)
                } else {
                    self.variable_value(&name, &token.location)
                }
            }
            other => Err(Error::scene(
                &token.location,
                format!("expected a number, a name or '(' in the expression, found {other}"),
            )),
        }
    }

    fn variable_value(&self, name: &str, location: &SourceLocation) -> Result<TimeExpr> {
        if let Some(value) = self.variables.get(name) {
            return Ok(TimeExpr::Constant(*value));
        }
        if let Some(value) = self.time_variables.get(name) {
            return Ok(value.clone());
        }
        if let Some((_, value)) = CONSTANTS.iter().find(|(n, _)| *n == name) {
            return Ok(TimeExpr::Constant(*value));
        }
        match name {
            "time" => return Ok(TimeExpr::Time),
            "frame" => return Ok(TimeExpr::Frame),
            _ => {}
        }
        if FUNCTIONS.iter().any(|(n, _)| *n == name) {
            return Err(Error::scene(
                location,
                format!("'{name}' is a function: write {name}(...)"),
            ));
        }
        let candidates = self
            .variables
            .keys()
            .chain(self.time_variables.keys())
            .map(String::as_str)
            .chain(CONSTANTS.iter().map(|(n, _)| *n));
        let mut message = format!(
            "undefined variable '{name}'{}",
            suggestion_suffix(did_you_mean(name, candidates))
        );
        // Rayshade's words may contain '-', so `(a-1)` names the variable "a-1".
        if let Some((head, _)) = name.split_once('-') {
            let known = self.variables.contains_key(head)
                || self.time_variables.contains_key(head)
                || CONSTANTS.iter().any(|(n, _)| *n == head)
                || ANIMATION_NAMES.contains(&head);
            if known {
                message.push_str(&format!(
                    "; '-' is part of a name in Rayshade, so put spaces around it: '{head} - ...'"
                ));
            }
        }
        Err(Error::scene(location, message))
    }

    /// `name(arguments)`, the name already consumed and `(` next.
    fn parse_call(&mut self, name: &str, location: &SourceLocation) -> Result<TimeExpr> {
        let arity = match FUNCTIONS.iter().find(|(n, _)| *n == name) {
            Some((_, arity)) => *arity,
            None => {
                let suggestion = did_you_mean(name, FUNCTIONS.iter().map(|(n, _)| *n));
                return Err(Error::scene(
                    location,
                    format!("unknown function '{name}'{}", suggestion_suffix(suggestion)),
                ));
            }
        };
        let open = self.advance()?.location;
        let mut arguments = Vec::with_capacity(arity);
        loop {
            arguments.push(self.parse_expression(ADDITIVE)?);
            self.split_path_token()?;
            let separator = self.advance()?;
            match separator.kind {
                TokenKind::Symbol(',') => {}
                TokenKind::Symbol(')') => break,
                other => {
                    return Err(Error::scene(
                        &separator.location,
                        format!(
                            "expected ',' or ')' in the call of '{name}' at {}:{}, found {other}",
                            open.line, open.column
                        ),
                    ))
                }
            }
        }
        if arguments.len() != arity {
            let plural = if arity == 1 { "" } else { "s" };
            return Err(Error::scene(
                location,
                format!(
                    "'{name}' takes {arity} argument{plural}, not {}",
                    arguments.len()
                ),
            ));
        }
        let mut arguments = arguments.into_iter();
        let mut next = || arguments.next().expect("arity checked");
        let function = match name {
            "sin" => Function::Sin,
            "cos" => Function::Cos,
            "tan" => Function::Tan,
            "asin" => Function::Asin,
            "acos" => Function::Acos,
            "atan" => Function::Atan,
            "sqrt" => Function::Sqrt,
            "hypot" => {
                let (x, y) = (next(), next());
                return Ok(match (x.constant(), y.constant()) {
                    (Some(x), Some(y)) => TimeExpr::Constant(x.hypot(y)),
                    _ => TimeExpr::Hypot(Box::new(x), Box::new(y)),
                });
            }
            // Depends on the time whatever its arguments.
            "linear" => return Ok(TimeExpr::Linear(Box::new([next(), next(), next(), next()]))),
            _ => unreachable!("FUNCTIONS lists {name}"),
        };
        let x = next();
        Ok(match x.constant() {
            Some(x) => TimeExpr::Constant(function.apply(x)),
            None => TimeExpr::Call(function, Box::new(x)),
        })
    }

    /// In Rayshade's lexer `x/y` is a file name; inside an expression it can
    /// only mean division, so split it back into words and `/` symbols.
    fn split_path_token(&mut self) -> Result<()> {
        let token = self.peek()?;
        let TokenKind::Path(path) = &token.kind else {
            return Ok(());
        };
        let location = token.location.clone();
        let path = path.clone();
        self.advance()?;
        let mut tokens = Vec::new();
        let mut column = location.column;
        let at = |column: u32| SourceLocation {
            column,
            ..location.clone()
        };
        for (index, segment) in path.split('/').enumerate() {
            if index > 0 {
                tokens.push(Token {
                    kind: TokenKind::Symbol('/'),
                    location: at(column),
                });
                column = column.saturating_add(1);
            }
            if segment.is_empty() {
                continue;
            }
            if segment.starts_with('.') {
                // `.` and `..` components: not part of any expression.
                for _ in segment.chars() {
                    tokens.push(Token {
                        kind: TokenKind::Symbol('.'),
                        location: at(column),
                    });
                    column = column.saturating_add(1);
                }
            } else {
                tokens.push(Token {
                    kind: TokenKind::Word(segment.to_string()),
                    location: at(column),
                });
                column = column.saturating_add(segment.chars().count() as u32);
            }
        }
        self.push_front(tokens);
        Ok(())
    }

    /// Rayshade's `define NAME value`; the value may vary with time (it is
    /// then kept as an expression, for transforms to use).
    pub(super) fn parse_define(&mut self) -> Result<()> {
        let token = self.advance()?;
        let name = match token.kind {
            TokenKind::Word(name) if !is_rayshade_keyword(&name) => name,
            other => {
                return Err(Error::scene(
                    &token.location,
                    format!("expected a name to define, found {other}"),
                ))
            }
        };
        let is_builtin = CONSTANTS.iter().any(|(n, _)| *n == name)
            || FUNCTIONS.iter().any(|(n, _)| *n == name)
            || ANIMATION_NAMES.contains(&name.as_str());
        if is_builtin
            || self.variables.contains_key(&name)
            || self.time_variables.contains_key(&name)
        {
            return Err(Error::scene(
                &token.location,
                format!("'{name}' is already defined"),
            ));
        }
        let (value, _) = self.animated_number(&format!("the value of '{name}'"))?;
        match value.constant() {
            Some(constant) => {
                self.variables.insert(name, constant);
            }
            None => {
                self.time_variables.insert(name, value);
            }
        }
        Ok(())
    }
}

fn negate(value: TimeExpr) -> TimeExpr {
    match value {
        TimeExpr::Constant(v) => TimeExpr::Constant(-v),
        other => TimeExpr::Negate(Box::new(other)),
    }
}

/// `left op right`, folded when both are constant (a constant remainder by zero
/// is an error here; one that depends on time is NaN when evaluated, which
/// the builder reports).
fn apply_binary(
    op: BinaryOp,
    left: TimeExpr,
    right: TimeExpr,
    location: &SourceLocation,
) -> Result<TimeExpr> {
    let (Some(l), Some(r)) = (left.constant(), right.constant()) else {
        return Ok(TimeExpr::Binary(op, Box::new(left), Box::new(right)));
    };
    match op.apply(l, r) {
        Some(value) => Ok(TimeExpr::Constant(value)),
        None if r.trunc() == 0.0 => Err(Error::scene(location, "remainder by zero")),
        None => Err(Error::scene(location, "operands of '%' are out of range")),
    }
}

pub(super) fn expected_error(
    location: &SourceLocation,
    expected: &str,
    what: &str,
    found: &TokenKind,
) -> Error {
    Error::scene(
        location,
        format!("expected {expected} for {what}, found {found}"),
    )
}

#[cfg(test)]
mod tests {
    use super::super::parse_str;
    use std::path::Path;

    /// The radius of a sphere whose radius is written `text`.
    fn eval(text: &str) -> Result<f32, String> {
        let scene = parse_str(&format!("sphere {text} 0 0 0"), "e.ray", Path::new(""))
            .map_err(|e| e.to_string())?;
        match &scene.objects[0].shape {
            crate::scene::description::ShapeDesc::Sphere { radius, .. } => Ok(*radius),
            other => panic!("not a sphere: {other:?}"),
        }
    }

    fn eval_with(prelude: &str, text: &str) -> Result<f32, String> {
        let source = format!("{prelude}\nsphere {text} 0 0 0");
        let scene = parse_str(&source, "e.ray", Path::new("")).map_err(|e| e.to_string())?;
        match &scene.objects[0].shape {
            crate::scene::description::ShapeDesc::Sphere { radius, .. } => Ok(*radius),
            other => panic!("not a sphere: {other:?}"),
        }
    }

    fn close(a: f32, b: f64) -> bool {
        (a as f64 - b).abs() <= 1e-6 * b.abs().max(1.0)
    }

    #[test]
    fn precedence_and_associativity() {
        assert_eq!(eval("(1 + 2 * 3)"), Ok(7.0));
        assert_eq!(eval("((1 + 2) * 3)"), Ok(9.0));
        assert_eq!(eval("(10 - 4 - 3)"), Ok(3.0));
        assert_eq!(eval("(64 / 4 / 2)"), Ok(8.0));
        assert_eq!(eval("(2 ^ 3 ^ 2)"), Ok(512.0));
        // Unary minus binds looser than '^', as in yacc.y.
        assert_eq!(eval("(0 - -2 ^ 2)"), Ok(4.0));
        assert_eq!(eval("(2 ^ -1)"), Ok(0.5));
        assert_eq!(eval("(+3)"), Ok(3.0));
        // stochray also accepts a sign before a parenthesis.
        assert_eq!(eval("+(1 + 1)"), Ok(2.0));
    }

    #[test]
    fn remainder_truncates_like_c() {
        assert_eq!(eval("(7 % 3)"), Ok(1.0));
        assert_eq!(eval("(7.9 % 3.5)"), Ok(1.0));
        assert_eq!(eval("(10 + (0 - 7) % 3)"), Ok(9.0));
        let err = eval("(1 % 0)").unwrap_err();
        assert_eq!(err, "e.ray:1:11: remainder by zero");
    }

    #[test]
    fn constants_and_functions() {
        assert!(close(eval("(pi)").unwrap(), std::f64::consts::PI));
        assert!(close(
            eval("(90 * dtor)").unwrap(),
            std::f64::consts::FRAC_PI_2
        ));
        assert!(close(eval("(pi * rtod)").unwrap(), 180.0));
        assert!(close(eval("(pi * rotd)").unwrap(), 180.0));
        assert!(close(eval("(sin(30 * dtor))").unwrap(), 0.5));
        assert!(close(eval("(cos(0))").unwrap(), 1.0));
        assert!(close(eval("(tan(45*dtor))").unwrap(), 1.0));
        assert!(close(
            eval("(asin(1))").unwrap(),
            std::f64::consts::FRAC_PI_2
        ));
        assert!(close(
            eval("(acos(0))").unwrap(),
            std::f64::consts::FRAC_PI_2
        ));
        assert!(close(
            eval("(atan(1))").unwrap(),
            std::f64::consts::FRAC_PI_4
        ));
        assert_eq!(eval("(sqrt(16))"), Ok(4.0));
        assert_eq!(eval("(hypot(3, 4))"), Ok(5.0));
    }

    #[test]
    fn slashes_between_names_divide() {
        // The lexer reads `pi/2` as one file name; inside parentheses it divides.
        assert!(close(eval("(pi/pi)").unwrap(), 1.0));
        assert!(close(
            eval("(2/pi/pi)").unwrap(),
            2.0 / std::f64::consts::PI.powi(2)
        ));
    }

    #[test]
    fn define_names_a_value() {
        assert_eq!(
            eval_with("define r 2.5", "r_is_not_bare"),
            Err("e.ray:2:8: unknown surface 'r_is_not_bare'".into())
        );
        assert_eq!(eval_with("define r 2.5", "(r * 2)"), Ok(5.0));
        assert_eq!(
            eval_with("define r (1 + 1) define s (r ^ 3)", "(s)"),
            Ok(8.0)
        );
        assert_eq!(eval_with("define r -2", "(-r)"), Ok(2.0));
    }

    #[test]
    fn expression_errors_are_located() {
        assert_eq!(
            eval("(1 + )").unwrap_err(),
            "e.ray:1:13: expected a number, a name or '(' in the expression, found ')'"
        );
        assert_eq!(
            eval("(1 2)").unwrap_err(),
            "e.ray:1:11: expected ')' to close the '(' at 1:8, found number 2"
        );
        // Outside an object statement an infinite or NaN value stops the
        // file (inside one it drops the object: `objects.rs`).
        let fov = |text: &str| {
            parse_str(
                &format!("fov {text}\nsphere 1 0 0 0"),
                "e.ray",
                Path::new(""),
            )
            .map(|_| ())
            .unwrap_err()
            .to_string()
        };
        assert_eq!(
            fov("(1/0)"),
            "e.ray:1:5: the horizontal field of view is not a finite number (inf)"
        );
        assert_eq!(
            fov("(sqrt(0-1))"),
            "e.ray:1:5: the horizontal field of view is not a finite number (NaN)"
        );
        assert_eq!(
            fov("1e39"),
            "e.ray:1:5: the horizontal field of view is past the range of numbers stochray computes \
             with (1e39; at most about 3.4e38)"
        );
        assert_eq!(
            eval("(radius)").unwrap_err(),
            "e.ray:1:9: undefined variable 'radius'"
        );
        assert_eq!(
            eval("(sine(1))").unwrap_err(),
            "e.ray:1:9: unknown function 'sine' (did you mean 'sin'?)"
        );
        assert_eq!(
            eval("(hypot(1))").unwrap_err(),
            "e.ray:1:9: 'hypot' takes 2 arguments, not 1"
        );
        assert_eq!(
            eval("(sin)").unwrap_err(),
            "e.ray:1:9: 'sin' is a function: write sin(...)"
        );
        assert_eq!(
            eval("(linear(0, 1, 1))").unwrap_err(),
            "e.ray:1:9: 'linear' takes 4 arguments, not 3"
        );
        assert_eq!(
            eval_with("define a 1", "(a-1)").unwrap_err(),
            "e.ray:2:9: undefined variable 'a-1'; '-' is part of a name in Rayshade, so put spaces around it: 'a - ...'"
        );
        assert_eq!(
            eval_with("define pi 3", "1").unwrap_err(),
            "e.ray:1:8: 'pi' is already defined"
        );
        assert_eq!(
            eval_with("define a 1 define a 2", "1").unwrap_err(),
            "e.ray:1:19: 'a' is already defined"
        );
        assert_eq!(
            eval_with("define sphere 1", "1").unwrap_err(),
            "e.ray:1:8: expected a name to define, found 'sphere'"
        );
    }

    #[test]
    fn plain_numbers_may_not_vary_with_time() {
        // Rayshade's "Illegal expression use": only transforms animate.
        let message = "the sphere's radius cannot vary with time: only the arguments of \
                       translate, scale, rotate and transform (and define) may use time, frame or linear";
        assert_eq!(
            eval("(time + 2)").unwrap_err(),
            format!("e.ray:1:8: {message}")
        );
        assert_eq!(
            eval("(frame)").unwrap_err(),
            format!("e.ray:1:8: {message}")
        );
        assert_eq!(
            eval("(linear(0, 1, 1, 2))").unwrap_err(),
            format!("e.ray:1:8: {message}")
        );
        assert_eq!(
            eval_with("define grow (1 + time)", "(grow)").unwrap_err(),
            format!("e.ray:2:8: {message}")
        );
        // Constant arguments of the functions still fold.
        assert_eq!(eval("(hypot(3, 4) + sqrt(4))"), Ok(7.0));
        assert_eq!(
            eval_with("define time 1", "1").unwrap_err(),
            "e.ray:1:8: 'time' is already defined"
        );
        assert_eq!(
            eval_with("define g (time) define g 2", "1").unwrap_err(),
            "e.ray:1:24: 'g' is already defined"
        );
    }

    /// The motion of the first object of `source`, at `time` in `frame`: where
    /// it takes the origin.
    fn moved_origin(source: &str, time: f64, frame: f64) -> crate::math::Vec3 {
        let scene = parse_str(source, "e.ray", Path::new("")).unwrap();
        let motion = scene.objects[0].motion.as_ref().expect("animated");
        motion
            .at(time, frame)
            .unwrap()
            .apply_point(crate::math::Vec3::ZERO)
    }

    #[test]
    fn transform_arguments_are_evaluated_at_each_time() {
        use crate::math::Vec3;
        let close = |a: Vec3, b: Vec3| (a - b).length() < 1e-5;
        let source = "sphere 1 0 0 0 translate (linear(0, 0, 1, 4)) 0 (2 * time)";
        assert!(close(moved_origin(source, 0.0, 0.0), Vec3::ZERO));
        assert!(close(
            moved_origin(source, 0.5, 0.0),
            Vec3::new(2.0, 0.0, 1.0)
        ));
        assert!(close(
            moved_origin(source, 1.0, 0.0),
            Vec3::new(4.0, 0.0, 2.0)
        ));
        // Past the interval linear holds its end value; time goes on.
        assert!(close(
            moved_origin(source, 3.0, 0.0),
            Vec3::new(4.0, 0.0, 6.0)
        ));
        // `frame` and defined time-varying names.
        let source = "define step (frame * 2)\ndefine sway (sin(time * pi / 2))\n\
                      sphere 1 0 0 0 translate (step) (sway) 0";
        assert!(close(
            moved_origin(source, 1.0, 3.0),
            Vec3::new(6.0, 1.0, 0.0)
        ));
        assert!(close(moved_origin(source, 0.0, 0.0), Vec3::ZERO));
        // The static part keeps Rayshade's order: translate then rotate.
        let source = "sphere 1 0 0 0 translate (time) 0 0 rotate 0 0 1 90";
        assert!(close(
            moved_origin(source, 2.0, 0.0),
            Vec3::new(0.0, 2.0, 0.0)
        ));
        // Constant transforms are not animated.
        let scene = parse_str(
            "sphere 1 0 0 0 translate (1 + 1) 0 0",
            "e.ray",
            Path::new(""),
        )
        .unwrap();
        assert!(scene.objects[0].motion.is_none());
        assert_eq!(
            scene.objects[0].transform.translation,
            Vec3::new(2.0, 0.0, 0.0)
        );
    }

    #[test]
    fn parenthesised_expressions_stand_for_any_number() {
        let source = "eyep (0) (-(2*5)) (sqrt(4))\nscreen (2^8) (100+28)\n\
                      sphere (1/2) (1) (0) (pi - pi)";
        let scene = parse_str(source, "e.ray", Path::new("")).unwrap();
        assert_eq!(scene.camera.eye, crate::math::Vec3::new(0.0, -10.0, 2.0));
        assert_eq!((scene.render.width, scene.render.height), (256, 128));
        assert_eq!(
            scene.objects[0].shape,
            crate::scene::description::ShapeDesc::Sphere {
                radius: 0.5,
                center: crate::math::Vec3::new(1.0, 0.0, 0.0)
            }
        );
    }

    #[test]
    fn deep_nesting_is_an_error_not_a_crash() {
        let deep = format!("{}1{}", "(".repeat(100_000), ")".repeat(100_000));
        assert!(eval(&deep)
            .unwrap_err()
            .contains("expression nested too deeply"));
        let minus_chain = format!("({}1)", "-".repeat(100_000));
        assert!(eval(&minus_chain)
            .unwrap_err()
            .contains("nested too deeply"));
        // Reasonable nesting is fine.
        let fine = format!("{}2{}", "(".repeat(50), ")".repeat(50));
        assert_eq!(eval(&fine), Ok(2.0));
    }
}
