//! The scene: its plain description, and the builder that makes it render-ready.

pub mod description;
