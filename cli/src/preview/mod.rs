//! Watching a render as it converges: the film's snapshots (taken by the
//! render job's snapshot hook every [`SNAPSHOT_EVERY`]) are kept in a
//! [`LiveImage`], which the tev client ([`tev`]) and the local web page
//! ([`http`]) read from their own threads.

pub mod http;
pub mod tev;

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::time::Duration;

use stochray::image_io::RgbImage;
use stochray::render::{sample_count_image, Aov, Film, Progress};

/// How often the film is looked at (pbrt-v4 sends tev its tiles as often).
pub const SNAPSHOT_EVERY: Duration = Duration::from_millis(250);

/// The image so far, what it is worth, and whether the render is over.
#[derive(Clone)]
pub struct Frame {
    /// Bumped by every new snapshot.
    pub version: u64,
    /// The film's pixels (black until the first snapshot).
    pub image: RgbImage,
    /// Each pixel's sample count (R = G = B).
    pub samples: RgbImage,
    /// The film's AOVs, if it keeps them (`--aov`).
    pub aovs: Vec<(Aov, RgbImage)>,
    pub pixels_done: u64,
    pub pixels_total: u64,
    pub finished: bool,
}

/// The latest snapshot, shared between the render and the viewers.
pub struct LiveImage {
    frame: Mutex<Frame>,
    changed: Condvar,
    /// The render's cancel flag: the page's stop button sets it.
    stop: Arc<AtomicBool>,
}

impl LiveImage {
    pub fn new(width: u32, height: u32, stop: Arc<AtomicBool>) -> LiveImage {
        let black = RgbImage::new(width, height, stochray::math::Color::ZERO);
        LiveImage {
            frame: Mutex::new(Frame {
                version: 0,
                image: black.clone(),
                samples: black,
                aovs: Vec::new(),
                pixels_done: 0,
                pixels_total: u64::from(width) * u64::from(height),
                finished: false,
            }),
            changed: Condvar::new(),
            stop,
        }
    }

    fn update(&self, change: impl FnOnce(&mut Frame)) {
        let mut frame = self.frame.lock().expect("no panics holding the frame");
        change(&mut frame);
        frame.version += 1;
        self.changed.notify_all();
    }

    /// The snapshot hook: the film so far.
    pub fn snapshot(&self, film: &Film) {
        // The pixels the film holds: the whole frame, or the crop rendered.
        let image = film.crop_image(&film.area);
        let samples = sample_count_image(film, &film.area);
        let aovs = Aov::ALL
            .into_iter()
            .filter_map(|aov| Some((aov, film.aov_image(aov.channel(), &film.area)?)))
            .collect();
        self.update(|frame| {
            frame.image = image;
            frame.samples = samples;
            frame.aovs = aovs;
        });
    }

    /// The progress hook (the version is not bumped: the image is the same).
    pub fn progress(&self, p: &Progress) {
        let mut frame = self.frame.lock().expect("no panics holding the frame");
        frame.pixels_done = p.pixels_done;
        frame.pixels_total = p.pixels_total;
    }

    /// The render is over: its final film.
    pub fn finish(&self, film: &Film) {
        self.snapshot(film);
        self.update(|frame| {
            frame.finished = true;
            frame.pixels_done = frame.pixels_total;
        });
    }

    /// A copy of the frame now.
    pub fn frame(&self) -> Frame {
        self.frame
            .lock()
            .expect("no panics holding the frame")
            .clone()
    }

    /// The frame once its version is past `seen` (or it is finished), or
    /// `None` after `timeout`.
    pub fn wait_past(&self, seen: u64, timeout: Duration) -> Option<Frame> {
        let frame = self.frame.lock().expect("no panics holding the frame");
        let (frame, _) = self
            .changed
            .wait_timeout_while(frame, timeout, |f| f.version <= seen && !f.finished)
            .expect("no panics holding the frame");
        (frame.version > seen || frame.finished).then(|| frame.clone())
    }

    /// Asks the render to stop (it then writes what it has, or its checkpoint).
    pub fn request_stop(&self) {
        self.stop.store(true, Ordering::Relaxed);
    }

    pub fn stop_requested(&self) -> bool {
        self.stop.load(Ordering::Relaxed)
    }
}
