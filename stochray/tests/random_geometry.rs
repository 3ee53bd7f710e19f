//! No geometry may make the renderer panic: random scenes of every primitive
//! in nested lists, grids, named objects instanced inside other instances, and
//! CSG of transformed and instanced operands (nested CSG too), with mirrors
//! and glass so that rays start on and inside every kind of surface, rendered
//! from random eye points (some inside objects). Every ray is intersected,
//! its surface found (`hit_surface` through every level of nesting) and
//! shaded; the test counts the rays and requires more than 10⁶ of them, and
//! every pixel finite.

use std::path::Path;

use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};
use stochray::render::{render, RenderConfig};

/// A small deterministic generator for the scene text (proptest picks the seed).
struct Words {
    state: u64,
    text: String,
    names: Vec<String>,
}

impl Words {
    fn next(&mut self) -> u64 {
        self.state = self
            .state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        self.state >> 33
    }
    fn below(&mut self, n: u64) -> u64 {
        self.next() % n
    }
    fn num(&mut self, lo: f64, hi: f64) -> String {
        let u = self.next() as f64 / (1u64 << 31) as f64;
        format!("{:.4}", lo + (hi - lo) * u)
    }
    fn point(&mut self, spread: f64) -> String {
        format!(
            "{} {} {}",
            self.num(-spread, spread),
            self.num(-spread, spread),
            self.num(-spread, spread)
        )
    }
    fn surface(&mut self) -> &'static str {
        ["", "matte ", "mirror ", "glass ", "milky "][self.below(5) as usize]
    }

    /// A closed primitive (CSG wants solids), or any primitive.
    fn primitive(&mut self, closed: bool) -> String {
        let s = self.surface();
        let kinds = if closed { 4 } else { 11 };
        match self.below(kinds) {
            0 => format!("sphere {s}{} {}", self.num(0.2, 1.5), self.point(2.0)),
            1 => {
                let (a, b) = (self.point(2.0), self.point(2.0));
                format!("box {s}{a} {b}")
            }
            2 => format!(
                "torus {s}{} {} {} {}",
                self.num(0.8, 1.5),
                self.num(0.1, 0.5),
                self.point(1.5),
                self.point(1.0)
            ),
            3 => {
                // A closed cylinder: the tube and its two caps, as real files build it.
                let r = self.num(0.2, 1.0);
                let h = self.num(0.5, 2.0);
                format!(
                    "list cylinder {s}{r} 0 0 -{h} 0 0 {h} disc {s}{r} 0 0 {h} 0 0 1 disc {s}{r} 0 0 -{h} 0 0 -1 end"
                )
            }
            4 => format!(
                "cylinder {s}{} {} {}",
                self.num(0.05, 1.0),
                self.point(2.0),
                self.point(2.0)
            ),
            5 => format!(
                "cone {s}{} {} {} {}",
                self.num(0.0, 1.0),
                self.point(2.0),
                self.num(0.0, 1.0),
                self.point(2.0)
            ),
            6 => format!(
                "disc {s}{} {} {}",
                self.num(0.1, 1.5),
                self.point(2.0),
                self.point(1.0)
            ),
            7 => format!(
                "triangle {s}{} {} {}",
                self.point(2.0),
                self.point(2.0),
                self.point(2.0)
            ),
            8 => format!(
                "polygon {s}{} {} {} {}",
                self.point(2.0),
                self.point(2.0),
                self.point(2.0),
                self.point(2.0)
            ),
            9 => format!(
                "blob {s}0.5 1 {} {} 1 {} {}",
                self.num(0.5, 1.2),
                self.point(0.8),
                self.num(0.5, 1.2),
                self.point(0.8)
            ),
            _ => format!("plane {s}{} {}", self.point(3.0), self.point(1.0)),
        }
    }

    fn transform(&mut self) -> String {
        match self.below(5) {
            0 => String::new(),
            1 => format!(" translate {}", self.point(1.5)),
            2 => format!(" rotate {} {}", self.point(1.0), self.num(-180.0, 180.0)),
            3 => format!(
                " scale {} {} {}",
                self.num(0.3, 2.0),
                self.num(0.3, 2.0),
                self.num(0.3, 2.0)
            ),
            _ => format!(
                " rotate 0 0 1 {} scale {} {} {} translate {}",
                self.num(0.0, 90.0),
                self.num(0.5, 1.5),
                self.num(0.5, 1.5),
                self.num(0.5, 1.5),
                self.point(1.0)
            ),
        }
    }

    /// A closed solid for CSG: a primitive, an instance of a named solid, or CSG.
    fn solid(&mut self, depth: u32) -> String {
        let t = self.transform();
        match self.below(if depth == 0 { 1 } else { 4 }) {
            0 => format!("{}{t}", self.primitive(true)),
            1 if !self.names.is_empty() && self.text.contains("name solid") => {
                format!(
                    "object solid{}{t}",
                    self.below(3).min(self.solid_count() - 1)
                )
            }
            _ => {
                let op = ["union", "intersect", "difference"][self.below(3) as usize];
                let (a, b) = (self.solid(depth - 1), self.solid(depth - 1));
                format!("{op} {a} {b} end{t}")
            }
        }
    }

    fn solid_count(&self) -> u64 {
        self.text.matches("name solid").count() as u64
    }

    /// Any object: primitive, list, grid, instance, CSG.
    fn object(&mut self, depth: u32) -> String {
        let t = self.transform();
        match self.below(if depth == 0 { 1 } else { 6 }) {
            0 => format!("{}{t}", self.primitive(false)),
            1 => {
                let n = 1 + self.below(4);
                let parts: Vec<String> = (0..n).map(|_| self.object(depth - 1)).collect();
                format!("list {} end{t}", parts.join(" "))
            }
            2 => {
                let n = 1 + self.below(4);
                let parts: Vec<String> = (0..n).map(|_| self.object(depth - 1)).collect();
                format!("grid 3 3 3 {} end{t}", parts.join(" "))
            }
            3 if !self.names.is_empty() => {
                let pick = self.below(self.names.len() as u64) as usize;
                let name = self.names[pick].clone();
                format!("object {}{name}{t}", self.surface())
            }
            _ => self.solid(2),
        }
    }

    fn scene(seed: u64) -> String {
        let mut w = Words {
            state: seed,
            text: String::new(),
            names: Vec::new(),
        };
        w.text.push_str(
            "screen 24 24\nmaxdepth 4\nlight 1 point 4 -5 6\nlight 0.6 extended 0.5 -4 -4 5\n\
             surface matte diffuse 0.6 0.5 0.4\n\
             surface mirror diffuse 0.1 0.1 0.1 specular 0.8 0.8 0.8 specpow 40 reflect 0.8\n\
             surface glass diffuse 0.05 0.05 0.05 specular 0.5 0.5 0.5 transp 0.9 index 1.5\n\
             surface milky diffuse 0.3 0.3 0.3 transp 0.5 index 1.2 translu 0.5 0.5 0.5 0.5 5\n",
        );
        let eye = if w.below(4) == 0 {
            w.point(1.0)
        } else {
            format!(
                "{} {} {}",
                w.num(-6.0, 6.0),
                w.num(-12.0, -6.0),
                w.num(-3.0, 6.0)
            )
        };
        let look = w.point(0.5);
        w.text
            .push_str(&format!("eyep {eye}\nlookp {look}\nfov 60\n"));
        for i in 0..3 {
            let solid = w.solid(2);
            w.text.push_str(&format!("name solid{i} {solid}\n"));
        }
        for i in 0..3 {
            let object = w.object(3);
            let name = format!("thing{i}");
            w.text.push_str(&format!("name {name} {object}\n"));
            w.names.push(name);
        }
        for _ in 0..4 {
            let object = w.object(3);
            w.text.push_str(&object);
            w.text.push('\n');
        }
        w.text
    }
}

#[test]
fn random_nested_geometry_never_panics() {
    let rays = std::cell::Cell::new(0u64);
    let scenes = std::cell::Cell::new(0u32);
    let mut runner = TestRunner::new(Config {
        cases: 160,
        failure_persistence: None,
        ..Config::default()
    });
    runner
        .run(&any::<u64>(), |seed| {
            let text = Words::scene(seed);
            // A scene may be refused (a degenerate random shape is an error
            // with a location); what it may not do is panic.
            let Ok(desc) = stochray::lang::parse_str(&text, "random.ray", Path::new(".")) else {
                return Ok(());
            };
            let Ok((mut scene, _)) = stochray::scene::build(&desc) else {
                return Ok(());
            };
            scene.settings.samples = 4;
            let out = render(
                &scene,
                &RenderConfig {
                    threads: 1,
                    ..RenderConfig::default()
                },
                &|_| {},
            )
            .unwrap();
            prop_assert!(
                out.image.pixels.iter().all(|c| c.is_finite()),
                "a non-finite pixel in\n{text}"
            );
            rays.set(rays.get() + out.stats.total());
            scenes.set(scenes.get() + 1);
            Ok(())
        })
        .unwrap();
    let (rays, scenes) = (rays.get(), scenes.get());
    assert!(scenes >= 100, "only {scenes} random scenes built");
    assert!(rays > 1_000_000, "only {rays} rays traced");
}
