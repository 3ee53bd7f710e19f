//! Animation: values that depend on time, transforms built from them, and the
//! frames of an animation (Rayshade's `frames`, `starttime`, `framelength`,
//! `shutter`).
//!
//! Rayshade lets only transforms vary with time: the arguments of `translate`,
//! `scale`, `rotate` and `transform` are "animated expressions", re-evaluated
//! for every ray at the ray's time; every other number of a scene is read once,
//! and may not mention `time`, `frame` or `linear` (Rayshade: "Illegal
//! expression use"). A `define` may name a time-varying value for later use in
//! transforms. The front end keeps such values as a [`TimeExpr`] tree (plain
//! data) and folds everything else to constants.
//!
//! Frame k (counted from 0, or from the first frame asked for) covers the times
//! `[starttime + k × framelength, … + shutter]`; with `shutter 0` (the default)
//! every ray of the frame is traced at its start time.

use crate::math::{Transform, Vec3};

/// A numeric expression that mentions `time` or `frame` (directly, through
/// `linear`, or through a `define`d name); constant parts are already folded.
#[derive(Clone, Debug, PartialEq)]
pub enum TimeExpr {
    Constant(f64),
    /// Rayshade's `time`: the time of the ray being traced.
    Time,
    /// Rayshade's `frame`: the number of the frame being rendered.
    Frame,
    Negate(Box<TimeExpr>),
    Binary(BinaryOp, Box<TimeExpr>, Box<TimeExpr>),
    /// A one-argument function of `symtab.c`.
    Call(Function, Box<TimeExpr>),
    Hypot(Box<TimeExpr>, Box<TimeExpr>),
    /// Rayshade's `linear(t0, v0, t1, v1)`, taken at the current time.
    Linear(Box<[TimeExpr; 4]>),
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BinaryOp {
    Add,
    Subtract,
    Multiply,
    Divide,
    /// C's remainder of the operands truncated to integers (Rayshade's `ModExpr`).
    Remainder,
    Power,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Function {
    Sin,
    Cos,
    Tan,
    Asin,
    Acos,
    Atan,
    Sqrt,
}

impl Function {
    pub fn apply(self, x: f64) -> f64 {
        match self {
            Function::Sin => x.sin(),
            Function::Cos => x.cos(),
            Function::Tan => x.tan(),
            Function::Asin => x.asin(),
            Function::Acos => x.acos(),
            Function::Atan => x.atan(),
            Function::Sqrt => x.sqrt(),
        }
    }
}

impl BinaryOp {
    /// `None` for a remainder by zero or of operands beyond `i32`.
    pub fn apply(self, left: f64, right: f64) -> Option<f64> {
        Some(match self {
            BinaryOp::Add => left + right,
            BinaryOp::Subtract => left - right,
            BinaryOp::Multiply => left * right,
            BinaryOp::Divide => left / right,
            BinaryOp::Power => left.powf(right),
            BinaryOp::Remainder => {
                let as_int = |v: f64| {
                    let t = v.trunc();
                    (t >= i32::MIN as f64 && t <= i32::MAX as f64).then_some(t as i32)
                };
                as_int(left)?.checked_rem(as_int(right)?)? as f64
            }
        })
    }
}

/// Rayshade's `LinearTime`: `v0` until `t0`, `v1` after `t1`, the straight
/// line between them in between (and `v0` for an empty interval one is inside).
pub fn linear_at(time: f64, (t0, v0): (f64, f64), (t1, v1): (f64, f64)) -> f64 {
    if time < t0 {
        v0
    } else if time > t1 {
        v1
    } else if t1 == t0 {
        v0
    } else {
        v0 + (v1 - v0) * (time - t0) / (t1 - t0)
    }
}

impl TimeExpr {
    /// The value at `time` in frame `frame`; NaN where the expression is
    /// undefined there (a remainder by zero), which the builder reports.
    pub fn eval(&self, time: f64, frame: f64) -> f64 {
        match self {
            TimeExpr::Constant(v) => *v,
            TimeExpr::Time => time,
            TimeExpr::Frame => frame,
            TimeExpr::Negate(e) => -e.eval(time, frame),
            TimeExpr::Binary(op, l, r) => op
                .apply(l.eval(time, frame), r.eval(time, frame))
                .unwrap_or(f64::NAN),
            TimeExpr::Call(f, e) => f.apply(e.eval(time, frame)),
            TimeExpr::Hypot(a, b) => a.eval(time, frame).hypot(b.eval(time, frame)),
            TimeExpr::Linear(args) => {
                let [t0, v0, t1, v1] = args.as_ref();
                linear_at(
                    time,
                    (t0.eval(time, frame), v0.eval(time, frame)),
                    (t1.eval(time, frame), v1.eval(time, frame)),
                )
            }
        }
    }

    /// The value if it does not depend on time or frame.
    pub fn constant(&self) -> Option<f64> {
        match self {
            TimeExpr::Constant(v) => Some(*v),
            _ => None,
        }
    }

    /// True if the value can change within one frame (it mentions `time`,
    /// possibly through `linear`); `frame` alone is fixed for a frame.
    pub fn varies_within_frame(&self) -> bool {
        match self {
            TimeExpr::Constant(_) | TimeExpr::Frame => false,
            TimeExpr::Time | TimeExpr::Linear(_) => true,
            TimeExpr::Negate(e) | TimeExpr::Call(_, e) => e.varies_within_frame(),
            TimeExpr::Binary(_, l, r) | TimeExpr::Hypot(l, r) => {
                l.varies_within_frame() || r.varies_within_frame()
            }
        }
    }
}

/// One transform statement whose arguments may vary with time.
#[derive(Clone, Debug, PartialEq)]
pub enum TransformStep {
    /// Statements whose arguments are all constant, composed.
    Fixed(Transform),
    Translate([TimeExpr; 3]),
    Scale([TimeExpr; 3]),
    /// Axis x y z, then the angle in degrees.
    Rotate([TimeExpr; 4]),
    /// `transform`: the images of the x, y and z axes, then the translation.
    Matrix(Box<[TimeExpr; 12]>),
}

/// A chain of transforms in Rayshade's order (the first step moves the object
/// first), some of whose arguments vary with time.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct AnimatedTransform {
    pub steps: Vec<TransformStep>,
}

/// Why an animated transform has no value at some time.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AnimationError {
    /// An argument is infinite or not a number at that time.
    NotFinite,
    /// A rotation axis of zero length.
    ZeroAxis,
    /// The composed matrix is singular (a scale of zero?).
    Singular,
}

impl std::fmt::Display for AnimationError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            AnimationError::NotFinite => "an animated transform argument is not a finite number",
            AnimationError::ZeroAxis => "an animated rotation axis is zero",
            AnimationError::Singular => {
                "the animated transforms make a singular matrix (a scale of zero?)"
            }
        })
    }
}

impl AnimatedTransform {
    /// `self`, then `next` (both in Rayshade's order).
    pub fn then(&self, next: &AnimatedTransform) -> AnimatedTransform {
        let mut steps = self.steps.clone();
        steps.extend(next.steps.iter().cloned());
        AnimatedTransform { steps }
    }

    /// A fixed transform as a one-step chain.
    pub fn fixed(transform: Transform) -> AnimatedTransform {
        AnimatedTransform {
            steps: vec![TransformStep::Fixed(transform)],
        }
    }

    /// True if some argument mentions `time` (so the object moves during a frame).
    pub fn varies_within_frame(&self) -> bool {
        self.steps.iter().any(|step| match step {
            TransformStep::Fixed(_) => false,
            TransformStep::Translate(a) | TransformStep::Scale(a) => {
                a.iter().any(TimeExpr::varies_within_frame)
            }
            TransformStep::Rotate(a) => a.iter().any(TimeExpr::varies_within_frame),
            TransformStep::Matrix(a) => a.iter().any(TimeExpr::varies_within_frame),
        })
    }

    /// The object-to-world transform at `time` in frame `frame`.
    pub fn at(&self, time: f64, frame: f64) -> Result<Transform, AnimationError> {
        let value = |e: &TimeExpr| -> Result<f32, AnimationError> {
            let v = e.eval(time, frame);
            if v.is_finite() && v.abs() <= f32::MAX as f64 {
                Ok(v as f32)
            } else {
                Err(AnimationError::NotFinite)
            }
        };
        let vector = |a: &[TimeExpr]| -> Result<Vec3, AnimationError> {
            Ok(Vec3::new(value(&a[0])?, value(&a[1])?, value(&a[2])?))
        };
        let mut total = Transform::IDENTITY;
        for step in &self.steps {
            let next = match step {
                TransformStep::Fixed(t) => *t,
                TransformStep::Translate(a) => Transform::translate(vector(a)?),
                TransformStep::Scale(a) => Transform::scale(vector(a)?),
                TransformStep::Rotate(a) => Transform::rotate(vector(&a[..3])?, value(&a[3])?)
                    .ok_or(AnimationError::ZeroAxis)?,
                TransformStep::Matrix(a) => Transform::from_axis_images(
                    vector(&a[0..3])?,
                    vector(&a[3..6])?,
                    vector(&a[6..9])?,
                    vector(&a[9..12])?,
                ),
            };
            total = total.then(&next);
        }
        if total.inverse().is_none() {
            return Err(AnimationError::Singular);
        }
        Ok(total)
    }
}

/// Rayshade's animation settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AnimationSettings {
    /// `frames N` (Rayshade's `-N` overrides it): how many frames to render.
    pub frames: u32,
    /// Rayshade's `-A`: the number of the first frame rendered.
    pub first_frame: u32,
    /// `starttime T`: the time at which frame 0 starts.
    pub start_time: f32,
    /// `framelength L`: the time from one frame's start to the next's.
    pub frame_length: f32,
    /// `shutter S`: how long the shutter stays open in each frame (0: an instant).
    pub shutter: f32,
}

impl Default for AnimationSettings {
    fn default() -> AnimationSettings {
        AnimationSettings {
            frames: 1,
            first_frame: 0,
            start_time: 0.0,
            frame_length: 1.0,
            shutter: 0.0,
        }
    }
}

/// One frame to render: its number and when its shutter is open.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameTime {
    /// The value of Rayshade's `frame`.
    pub number: u32,
    /// The time the shutter opens (`starttime + number × framelength`).
    pub open: f32,
    /// How long it stays open.
    pub shutter: f32,
}

impl FrameTime {
    /// Frame 0 of a still scene: open at time 0 for no time at all.
    pub const STILL: FrameTime = FrameTime {
        number: 0,
        open: 0.0,
        shutter: 0.0,
    };
}

impl AnimationSettings {
    /// The frames to render, in order.
    pub fn frame_times(&self) -> impl Iterator<Item = FrameTime> + '_ {
        (0..self.frames).map(move |i| self.frame(self.first_frame.saturating_add(i)))
    }

    /// Frame `number`'s shutter interval.
    pub fn frame(&self, number: u32) -> FrameTime {
        FrameTime {
            number,
            open: (self.start_time as f64 + number as f64 * self.frame_length as f64) as f32,
            shutter: self.shutter,
        }
    }

    /// The first frame rendered (the only one of a still).
    pub fn first(&self) -> FrameTime {
        self.frame(self.first_frame)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn c(v: f64) -> TimeExpr {
        TimeExpr::Constant(v)
    }

    fn linear(t0: f64, v0: f64, t1: f64, v1: f64) -> TimeExpr {
        TimeExpr::Linear(Box::new([c(t0), c(v0), c(t1), c(v1)]))
    }

    #[test]
    fn expressions_evaluate_at_a_time_and_frame() {
        let e = TimeExpr::Binary(
            BinaryOp::Add,
            Box::new(TimeExpr::Binary(
                BinaryOp::Multiply,
                Box::new(c(2.0)),
                Box::new(TimeExpr::Time),
            )),
            Box::new(TimeExpr::Frame),
        );
        assert_eq!(e.eval(0.0, 0.0), 0.0);
        assert_eq!(e.eval(1.5, 0.0), 3.0);
        assert_eq!(e.eval(1.5, 4.0), 7.0);
        let s = TimeExpr::Call(Function::Sin, Box::new(TimeExpr::Time));
        assert!((s.eval(std::f64::consts::FRAC_PI_2, 0.0) - 1.0).abs() < 1e-12);
        let bad = TimeExpr::Binary(
            BinaryOp::Remainder,
            Box::new(c(3.0)),
            Box::new(TimeExpr::Time),
        );
        assert!(bad.eval(0.0, 0.0).is_nan());
        assert_eq!(bad.eval(2.0, 0.0), 1.0);
    }

    #[test]
    fn linear_holds_its_ends_and_interpolates_between() {
        let e = linear(1.0, 10.0, 3.0, 20.0);
        assert_eq!(e.eval(0.0, 0.0), 10.0);
        assert_eq!(e.eval(1.0, 0.0), 10.0);
        assert_eq!(e.eval(2.0, 0.0), 15.0);
        assert_eq!(e.eval(2.5, 0.0), 17.5);
        assert_eq!(e.eval(3.0, 0.0), 20.0);
        assert_eq!(e.eval(9.0, 0.0), 20.0);
        assert_eq!(linear_at(2.0, (2.0, 6.0), (2.0, 8.0)), 6.0);
    }

    #[test]
    fn only_time_varies_within_a_frame() {
        assert!(!TimeExpr::Frame.varies_within_frame());
        assert!(TimeExpr::Negate(Box::new(TimeExpr::Time)).varies_within_frame());
        assert!(linear(0.0, 0.0, 1.0, 1.0).varies_within_frame());
        let by_frame = AnimatedTransform {
            steps: vec![TransformStep::Translate([TimeExpr::Frame, c(0.0), c(0.0)])],
        };
        assert!(!by_frame.varies_within_frame());
        assert_eq!(
            by_frame.at(0.3, 2.0).unwrap().translation,
            Vec3::new(2.0, 0.0, 0.0)
        );
    }

    #[test]
    fn animated_chain_composes_in_file_order() {
        // translate (time) 0 0, then rotate 0 0 1 90: at time 1 the origin goes
        // to (1,0,0) and then to (0,1,0).
        let chain = AnimatedTransform {
            steps: vec![
                TransformStep::Translate([TimeExpr::Time, c(0.0), c(0.0)]),
                TransformStep::Fixed(Transform::rotate(Vec3::Z, 90.0).unwrap()),
            ],
        };
        let p = chain.at(1.0, 0.0).unwrap().apply_point(Vec3::ZERO);
        assert!((p - Vec3::Y).length() < 1e-6, "{p:?}");
        let p = chain.at(3.0, 0.0).unwrap().apply_point(Vec3::ZERO);
        assert!((p - Vec3::new(0.0, 3.0, 0.0)).length() < 1e-5, "{p:?}");
        // A rotation by `time × 90` degrees turns x to y at time 1.
        let spin = AnimatedTransform {
            steps: vec![TransformStep::Rotate([
                c(0.0),
                c(0.0),
                c(1.0),
                TimeExpr::Binary(
                    BinaryOp::Multiply,
                    Box::new(TimeExpr::Time),
                    Box::new(c(90.0)),
                ),
            ])],
        };
        let p = spin.at(1.0, 0.0).unwrap().apply_point(Vec3::X);
        assert!((p - Vec3::Y).length() < 1e-6);
        let p = spin.at(0.0, 0.0).unwrap().apply_point(Vec3::X);
        assert!((p - Vec3::X).length() < 1e-6);
    }

    #[test]
    fn singular_and_undefined_values_are_errors() {
        let shrink = AnimatedTransform {
            steps: vec![TransformStep::Scale([TimeExpr::Time, c(1.0), c(1.0)])],
        };
        assert_eq!(shrink.at(0.0, 0.0), Err(AnimationError::Singular));
        assert!(shrink.at(0.5, 0.0).is_ok());
        let axis = AnimatedTransform {
            steps: vec![TransformStep::Rotate([
                TimeExpr::Time,
                c(0.0),
                c(0.0),
                c(10.0),
            ])],
        };
        assert_eq!(axis.at(0.0, 0.0), Err(AnimationError::ZeroAxis));
        let undefined = AnimatedTransform {
            steps: vec![TransformStep::Translate([
                TimeExpr::Binary(BinaryOp::Divide, Box::new(c(1.0)), Box::new(TimeExpr::Time)),
                c(0.0),
                c(0.0),
            ])],
        };
        assert_eq!(undefined.at(0.0, 0.0), Err(AnimationError::NotFinite));
    }

    #[test]
    fn frames_start_framelength_apart() {
        let settings = AnimationSettings {
            frames: 3,
            first_frame: 2,
            start_time: 0.5,
            frame_length: 0.25,
            shutter: 0.1,
        };
        let frames: Vec<FrameTime> = settings.frame_times().collect();
        assert_eq!(frames.len(), 3);
        assert_eq!(frames[0].number, 2);
        assert_eq!(frames[0].open, 1.0);
        assert_eq!(frames[2].number, 4);
        assert_eq!(frames[2].open, 1.5);
        assert!(frames.iter().all(|f| f.shutter == 0.1));
        assert_eq!(AnimationSettings::default().first(), FrameTime::STILL);
    }
}
