//! The stochastic core: counter-based random numbers, per-pixel stratified
//! patterns (one decorrelated pattern per stochastic dimension, Cook 1984),
//! Owen-scrambled Sobol patterns (Burley 2020), warps from the unit square to directions and disks with their densities,
//! and a chi-square harness that checks any sampler against its density.
//!
//! Everything here is a pure function of its inputs: a sample is named by
//! (pixel, seed, dimension, index), never drawn from mutable generator state,
//! so images are identical whatever the thread count or tile order.

pub mod chi2;
pub mod pattern;
pub mod rng;
pub mod sobol;
pub mod warp;

pub use pattern::{PatternCache, PixelSampler, SamplerKind};
pub use warp::{
    concentric_polar, folded_lobe_pdf, phong_lobe_pdf, sample_concentric_disk, sample_lobe_about,
    sample_phong_lobe, sample_uniform_cone, sin_cos_turns, uniform_cone_pdf, Frame,
};
