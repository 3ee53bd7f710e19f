//! `--preview-http`: a small web page on 127.0.0.1 showing the render as it
//! converges. One self-contained page (no external assets) polls `/status`
//! every 250 ms and reloads `/image.png` and `/samples.png` when a new
//! snapshot is there; its stop button posts `/stop`, which interrupts the
//! render as Ctrl-C does. std's TcpListener is enough for a handful of
//! requests a second from one browser.

use std::io::{BufRead, BufReader, Read, Write};
use std::net::{Ipv4Addr, SocketAddr, TcpListener, TcpStream};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use stochray::image_io::png_bytes;

use super::LiveImage;

const PAGE: &str = include_str!("page.html");

/// Connections served at once; more are closed unanswered (a thread each:
/// a few thousand idle ones ran out of threads and ended the server).
const MAX_CONNECTIONS: usize = 32;
/// The longest request or header line read, in bytes (a line without an
/// end grew until memory ran out and ended the render).
const MAX_LINE: u64 = 8 * 1024;
/// Header lines read at most (the rest are not read).
const MAX_HEADERS: usize = 100;
/// A client silent (or not reading) this long is dropped, and so is one
/// whose request is not all there this long after it connected (a byte
/// every few seconds held a connection for as long as the sender liked).
const IDLE: Duration = Duration::from_secs(10);
/// The longest a response may take to send (a 16384² image is about 1 GB
/// of PNG, a second or two to a browser on this machine).
const SEND: Duration = Duration::from_secs(60);

/// What the page is told beside the image.
pub struct PageInfo {
    pub scene: String,
    pub gamma: f32,
}

/// Listens on 127.0.0.1:`port` (0: any free port) and serves from a thread;
/// returns the address it listens on.
pub fn start(port: u16, info: PageInfo, live: Arc<LiveImage>) -> std::io::Result<SocketAddr> {
    let listener = TcpListener::bind((Ipv4Addr::LOCALHOST, port))?;
    let address = listener.local_addr()?;
    let info = Arc::new(info);
    let open = Arc::new(AtomicUsize::new(0));
    std::thread::Builder::new()
        .name("preview-http".into())
        .spawn(move || {
            for stream in listener.incoming().flatten() {
                let Some(slot) = Slot::take(&open) else {
                    continue;
                };
                if stream.set_read_timeout(Some(IDLE)).is_err()
                    || stream.set_write_timeout(Some(IDLE)).is_err()
                {
                    continue;
                }
                let (info, live) = (info.clone(), live.clone());
                // A connection per thread: a slow client does not hold up the
                // next. A thread that cannot start drops its connection.
                let _ = std::thread::Builder::new().spawn(move || {
                    let _slot = slot;
                    let _ = serve(stream, address, &info, &live);
                });
            }
        })?;
    Ok(address)
}

/// One of the [`MAX_CONNECTIONS`], given back when dropped.
struct Slot(Arc<AtomicUsize>);

impl Slot {
    fn take(open: &Arc<AtomicUsize>) -> Option<Slot> {
        open.fetch_update(Ordering::AcqRel, Ordering::Acquire, |n| {
            (n < MAX_CONNECTIONS).then_some(n + 1)
        })
        .ok()
        .map(|_| Slot(open.clone()))
    }
}

impl Drop for Slot {
    fn drop(&mut self) {
        self.0.fetch_sub(1, Ordering::AcqRel);
    }
}

/// A connection read until a deadline: each read waits only for what is left
/// of the time (the socket's timeout alone is per read).
struct UntilDeadline {
    stream: TcpStream,
    deadline: Instant,
}

impl Read for UntilDeadline {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let left = self.deadline.saturating_duration_since(Instant::now());
        if left.is_zero() {
            return Err(std::io::Error::new(
                std::io::ErrorKind::TimedOut,
                "the request took too long",
            ));
        }
        self.stream.set_read_timeout(Some(left))?;
        self.stream.read(buf)
    }
}

/// Reads one line of at most [`MAX_LINE`] bytes; a longer one is an error.
fn read_line(reader: &mut impl BufRead, line: &mut String) -> std::io::Result<usize> {
    let read = reader.take(MAX_LINE).read_line(line)?;
    if read as u64 == MAX_LINE && !line.ends_with('\n') {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            "request line too long",
        ));
    }
    Ok(read)
}

/// True for the host names this machine's page is asked for by:
/// `127.0.0.1` and `localhost`, with or without a port.
fn is_local_name(host: &str) -> bool {
    let name = host.rsplit_once(':').map_or(host, |(name, _)| name);
    matches!(name, "127.0.0.1" | "localhost")
}

fn serve(
    stream: TcpStream,
    address: SocketAddr,
    info: &PageInfo,
    live: &LiveImage,
) -> std::io::Result<()> {
    let mut reader = BufReader::new(UntilDeadline {
        stream: stream.try_clone()?,
        deadline: Instant::now() + IDLE,
    });
    let mut request_line = String::new();
    read_line(&mut reader, &mut request_line)?;
    let (mut host, mut origin) = (None, None);
    // A request naming its host twice is refused: which one counts is what
    // a rebinding page would play on.
    let mut names_twice = false;
    for _ in 0..=MAX_HEADERS {
        let mut line = String::new();
        if read_line(&mut reader, &mut line)? == 0 || line.trim().is_empty() {
            break;
        }
        if let Some((name, value)) = line.split_once(':') {
            let slot = if name.eq_ignore_ascii_case("host") {
                &mut host
            } else if name.eq_ignore_ascii_case("origin") {
                &mut origin
            } else {
                continue;
            };
            names_twice |= slot.is_some();
            *slot = Some(value.trim().to_owned());
        }
    }
    let mut words = request_line.split_whitespace();
    let (method, target) = (words.next().unwrap_or(""), words.next().unwrap_or(""));
    let path = target.split('?').next().unwrap_or("");
    // Only pages asked for by this machine's name for itself: another site's
    // page in the browser that points a name of its own at 127.0.0.1 must
    // not read the image or stop the render. Nor may another site's page
    // post to 127.0.0.1 itself: its request names that site as its Origin.
    let local_host = host.as_deref().is_some_and(is_local_name);
    let foreign_origin = origin.as_deref().is_some_and(|o| {
        o.strip_prefix("http://")
            .is_none_or(|rest| !is_local_name(rest))
    });
    let mut out = stream;
    if names_twice {
        return respond(
            &mut out,
            "400 Bad Request",
            "text/plain",
            b"Host or Origin given twice\n",
        );
    }
    if !local_host || foreign_origin {
        return respond(&mut out, "403 Forbidden", "text/plain", b"forbidden host\n");
    }
    match (method, path) {
        ("GET", "/") => respond(
            &mut out,
            "200 OK",
            "text/html; charset=utf-8",
            PAGE.as_bytes(),
        ),
        ("GET", "/status") => {
            let json = status_json(info, live, address);
            respond(&mut out, "200 OK", "application/json", json.as_bytes())
        }
        ("GET", "/image.png") | ("GET", "/samples.png") => {
            let frame = live.frame();
            let png = if path == "/image.png" {
                png_bytes(&frame.image, info.gamma)
            } else {
                png_bytes(&scaled_counts(&frame.samples), 1.0)
            };
            match png {
                Ok(png) => respond(&mut out, "200 OK", "image/png", &png),
                Err(e) => respond(
                    &mut out,
                    "500 Internal Server Error",
                    "text/plain",
                    e.to_string().as_bytes(),
                ),
            }
        }
        ("POST", "/stop") => {
            live.request_stop();
            respond(&mut out, "200 OK", "text/plain", b"stopping\n")
        }
        _ => respond(&mut out, "404 Not Found", "text/plain", b"not found\n"),
    }
}

fn respond(
    out: &mut TcpStream,
    status: &str,
    content_type: &str,
    body: &[u8],
) -> std::io::Result<()> {
    // One write for the head (`write!` on the socket sent it in pieces).
    let head = format!(
        "HTTP/1.1 {status}\r\nContent-Type: {content_type}\r\nContent-Length: {}\r\n\
         Cache-Control: no-store\r\nConnection: close\r\n\r\n",
        body.len()
    );
    out.set_write_timeout(Some(IDLE))?;
    out.write_all(head.as_bytes())?;
    // In pieces, each given what is left of the time: a client that reads
    // a byte now and then would otherwise hold its connection for as long
    // as a large image takes it.
    let deadline = Instant::now() + SEND;
    for piece in body.chunks(64 * 1024) {
        let left = deadline.saturating_duration_since(Instant::now());
        if left.is_zero() {
            return Err(std::io::Error::new(
                std::io::ErrorKind::TimedOut,
                "the client took too long to read the response",
            ));
        }
        out.set_write_timeout(Some(left))?;
        out.write_all(piece)?;
    }
    out.flush()
}

/// The counts scaled so that the largest is white.
fn scaled_counts(samples: &stochray::image_io::RgbImage) -> stochray::image_io::RgbImage {
    let most = samples.pixels.iter().map(|c| c.x).fold(1.0, f32::max);
    let mut scaled = samples.clone();
    for c in &mut scaled.pixels {
        *c = *c / most;
    }
    scaled
}

/// The page's `/status`: the snapshot's version and size, the progress, the
/// range of the sample counts, and whether the render is over.
fn status_json(info: &PageInfo, live: &LiveImage, address: SocketAddr) -> String {
    let frame = live.frame();
    let (least, most) = frame
        .samples
        .pixels
        .iter()
        .fold((f32::MAX, 0.0f32), |(lo, hi), c| (lo.min(c.x), hi.max(c.x)));
    let least = if frame.samples.pixels.is_empty() {
        0.0
    } else {
        least
    };
    format!(
        "{{\"scene\":{},\"address\":\"{address}\",\"version\":{},\"width\":{},\"height\":{},\
         \"pixels_done\":{},\"pixels_total\":{},\"spp_min\":{least},\"spp_max\":{most},\
         \"finished\":{},\"stopped\":{}}}",
        json_string(&info.scene),
        frame.version,
        frame.image.width,
        frame.image.height,
        frame.pixels_done,
        frame.pixels_total,
        frame.finished,
        live.stop_requested()
    )
}

/// `text` as a JSON string literal.
fn json_string(text: &str) -> String {
    let mut out = String::from("\"");
    for c in text.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if (c as u32) < 0x20 => out.push_str(&format!("\\u{:04x}", c as u32)),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn json_strings_escape_quotes_backslashes_and_controls() {
        assert_eq!(json_string("a\"b\\c\n"), "\"a\\\"b\\\\c\\u000a\"");
    }

    #[test]
    fn the_page_needs_nothing_from_elsewhere() {
        for outside in ["http://", "https://", "//cdn", "@import"] {
            assert!(!PAGE.contains(outside), "the page refers to {outside}");
        }
        for endpoint in ["/status", "/image.png", "/samples.png", "/stop"] {
            assert!(PAGE.contains(endpoint), "the page uses {endpoint}");
        }
    }
}
