//! A client of the tev image viewer's TCP protocol (`--display-server`): the
//! image is created once, then the tiles that changed are sent at most every
//! [`SNAPSHOT_EVERY`](super::SNAPSHOT_EVERY).
//!
//! The protocol, from tev's `Ipc.h`: each packet is its total length in
//! bytes (u32, counting these four) followed by a type byte and the fields,
//! little-endian; strings end with a NUL, booleans are one byte.
//! - CreateImage (4): grab focus, name, width, height (i32), channel count
//!   (i32), the channel names.
//! - UpdateImage v3 (6): grab focus, name, channel count, the channel names,
//!   x, y, width, height of the tile (i32), then per channel an offset and a
//!   stride (i64, in floats) into the f32 pixel data that follows.

use std::io::{BufWriter, ErrorKind, Write};
use std::net::{TcpStream, ToSocketAddrs};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use super::{Frame, LiveImage, SNAPSHOT_EVERY};

/// Packet types (tev's `IpcPacket::EType`).
pub const CREATE_IMAGE: u8 = 4;
pub const UPDATE_IMAGE_V3: u8 = 6;

/// The tiles the image is sent in, in pixels a side.
const TILE: u32 = 64;

/// The channels always sent: the colour and each pixel's sample count; the
/// film's AOVs, when it keeps them, follow (`albedo.R`, ..., `depth.Z`).
pub const CHANNELS: [&str; 4] = ["R", "G", "B", "samples"];

/// Every channel `frame` has.
fn channels(frame: &Frame) -> Vec<&'static str> {
    let mut names = CHANNELS.to_vec();
    for (aov, _) in &frame.aovs {
        names.extend(aov.channel_names());
    }
    names
}

/// One packet being written: fields appended, the length filled in at the end.
struct Packet(Vec<u8>);

impl Packet {
    fn new(kind: u8) -> Packet {
        let mut bytes = vec![0u8; 4];
        bytes.push(kind);
        Packet(bytes)
    }

    fn flag(mut self, value: bool) -> Packet {
        self.0.push(u8::from(value));
        self
    }

    fn text(mut self, value: &str) -> Packet {
        self.0.extend(value.bytes().filter(|&b| b != 0));
        self.0.push(0);
        self
    }

    fn int(mut self, value: i32) -> Packet {
        self.0.extend(value.to_le_bytes());
        self
    }

    fn long(mut self, value: i64) -> Packet {
        self.0.extend(value.to_le_bytes());
        self
    }

    fn floats(mut self, values: impl Iterator<Item = f32>) -> Packet {
        for v in values {
            self.0.extend(v.to_le_bytes());
        }
        self
    }

    fn finish(mut self) -> Vec<u8> {
        let length = u32::try_from(self.0.len()).expect("tiles are far below 4 GB");
        self.0[..4].copy_from_slice(&length.to_le_bytes());
        self.0
    }
}

fn create_image(name: &str, width: u32, height: u32, channels: &[&str]) -> Vec<u8> {
    let mut packet = Packet::new(CREATE_IMAGE)
        .flag(true)
        .text(name)
        .int(width as i32)
        .int(height as i32)
        .int(channels.len() as i32);
    for &channel in channels {
        packet = packet.text(channel);
    }
    packet.finish()
}

/// The tile (x0, y0, width, height) of `frame`, its channels interleaved.
fn update_tile(name: &str, frame: &Frame, (x0, y0, w, h): (u32, u32, u32, u32)) -> Vec<u8> {
    let channels = channels(frame);
    let n = channels.len() as i64;
    let mut packet = Packet::new(UPDATE_IMAGE_V3)
        .flag(false)
        .text(name)
        .int(channels.len() as i32);
    for channel in channels {
        packet = packet.text(channel);
    }
    packet = packet
        .int(x0 as i32)
        .int(y0 as i32)
        .int(w as i32)
        .int(h as i32);
    for c in 0..n {
        packet = packet.long(c);
    }
    for _ in 0..n {
        packet = packet.long(n);
    }
    let pixels = (y0..y0 + h).flat_map(|y| (x0..x0 + w).map(move |x| (x, y)));
    packet
        .floats(pixels.flat_map(|(x, y)| {
            let c = frame.image.pixel(x, y);
            let mut values = vec![c.x, c.y, c.z, frame.samples.pixel(x, y).x];
            for (aov, image) in &frame.aovs {
                let v = image.pixel(x, y);
                values.extend(&[v.x, v.y, v.z][..aov.channel_names().len()]);
            }
            values
        }))
        .finish()
}

/// The tiles of a `width × height` image: (x0, y0, width, height).
fn tiles(width: u32, height: u32) -> Vec<(u32, u32, u32, u32)> {
    let mut tiles = Vec::new();
    for y0 in (0..height).step_by(TILE as usize) {
        for x0 in (0..width).step_by(TILE as usize) {
            tiles.push((x0, y0, TILE.min(width - x0), TILE.min(height - y0)));
        }
    }
    tiles
}

/// True if the tile's pixels differ between `a` and `b`.
fn tile_changed(a: &Frame, b: &Frame, (x0, y0, w, h): (u32, u32, u32, u32)) -> bool {
    (y0..y0 + h).any(|y| {
        (x0..x0 + w).any(|x| {
            a.image.pixel(x, y) != b.image.pixel(x, y)
                || a.samples.pixel(x, y).x != b.samples.pixel(x, y).x
                || a.aovs
                    .iter()
                    .zip(&b.aovs)
                    .any(|((_, p), (_, q))| p.pixel(x, y) != q.pixel(x, y))
        })
    })
}

/// Connects to tev at `address` (HOST:PORT) now, so a wrong address is
/// reported before the render, and sends `live`'s image as `name` from a
/// thread until the render finishes.
pub fn start(address: &str, name: String, live: Arc<LiveImage>) -> std::io::Result<JoinHandle<()>> {
    let stream = connect(address)?;
    stream.set_nodelay(true)?;
    // A viewer that stops reading would block the sender, and the render
    // waits for the sender at its end.
    stream.set_write_timeout(Some(STALLED))?;
    std::thread::Builder::new().spawn(move || match send_until_finished(stream, &name, &live) {
        Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => say!(
            "stochray: the display server read nothing for {} s; rendering goes on without it",
            STALLED.as_secs()
        ),
        Err(e) => say!("stochray: the display server went away ({e}); rendering goes on"),
        Ok(()) => {}
    })
}

/// How long a viewer may leave the image unread, or take to answer a connection.
const STALLED: Duration = Duration::from_secs(10);

/// The first of `address`'s addresses that answers within [`STALLED`] (a
/// host that drops the connection request kept the render waiting minutes).
fn connect(address: &str) -> std::io::Result<TcpStream> {
    let mut last = None;
    for candidate in address.to_socket_addrs()? {
        match TcpStream::connect_timeout(&candidate, STALLED) {
            Ok(stream) => return Ok(stream),
            Err(e) => last = Some(e),
        }
    }
    Err(last.unwrap_or_else(|| std::io::Error::new(ErrorKind::NotFound, "no address")))
}

fn send_until_finished(stream: TcpStream, name: &str, live: &LiveImage) -> std::io::Result<()> {
    let mut out = BufWriter::new(stream);
    let mut sent: Option<Frame> = None;
    loop {
        let seen = sent.as_ref().map_or(0, |f| f.version);
        let Some(frame) = live.wait_past(seen, Duration::from_secs(1)) else {
            continue;
        };
        let tick = Instant::now();
        let (width, height) = (frame.image.width, frame.image.height);
        let same_size = sent.as_ref().is_some_and(|s| {
            (s.image.width, s.image.height) == (width, height) && channels(s) == channels(&frame)
        });
        if !same_size {
            out.write_all(&create_image(name, width, height, &channels(&frame)))?;
        }
        for tile in tiles(width, height) {
            if !same_size || tile_changed(sent.as_ref().expect("sent before"), &frame, tile) {
                out.write_all(&update_tile(name, &frame, tile))?;
            }
        }
        out.flush()?;
        let finished = frame.finished;
        sent = Some(frame);
        if finished {
            return Ok(());
        }
        std::thread::sleep(SNAPSHOT_EVERY.saturating_sub(tick.elapsed()));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_packet_starts_with_its_whole_length_and_its_type() {
        let bytes = create_image("a", 3, 2, &CHANNELS);
        assert_eq!(
            u32::from_le_bytes(bytes[..4].try_into().unwrap()) as usize,
            bytes.len()
        );
        assert_eq!(bytes[4], CREATE_IMAGE);
        // focus, "a\0", 3, 2, 4 channels, "R\0G\0B\0samples\0".
        let mut expected = vec![1, b'a', 0];
        for v in [3i32, 2, 4] {
            expected.extend(v.to_le_bytes());
        }
        expected.extend(b"R\0G\0B\0samples\0");
        assert_eq!(&bytes[5..], &expected[..]);
    }

    #[test]
    fn tiles_cover_the_image_once() {
        let tiles = tiles(130, 65);
        assert_eq!(tiles.len(), 3 * 2);
        let area: u32 = tiles.iter().map(|t| t.2 * t.3).sum();
        assert_eq!(area, 130 * 65);
        assert_eq!(tiles.last(), Some(&(128, 64, 2, 1)));
    }
}
