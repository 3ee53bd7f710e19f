//! `--preview-http`: a small web page on 127.0.0.1 showing the render as it
//! converges. One self-contained page (no external assets) polls `/status`
//! every 250 ms and reloads `/image.png` and `/samples.png` when a new
//! snapshot is there; its stop button posts `/stop`, which interrupts the
//! render as Ctrl-C does. std's TcpListener is enough for a handful of
//! requests a second from one browser.

use std::io::{BufRead, BufReader, Write};
use std::net::{Ipv4Addr, SocketAddr, TcpListener, TcpStream};
use std::sync::Arc;

use stochray::image_io::png_bytes;

use super::LiveImage;

const PAGE: &str = include_str!("page.html");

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
    std::thread::spawn(move || {
        for stream in listener.incoming().flatten() {
            let (info, live) = (info.clone(), live.clone());
            // A connection per thread: a slow client does not hold up the next.
            std::thread::spawn(move || {
                let _ = serve(stream, address, &info, &live);
            });
        }
    });
    Ok(address)
}

fn serve(
    stream: TcpStream,
    address: SocketAddr,
    info: &PageInfo,
    live: &LiveImage,
) -> std::io::Result<()> {
    let mut reader = BufReader::new(stream.try_clone()?);
    let mut request_line = String::new();
    reader.read_line(&mut request_line)?;
    let mut host = None;
    loop {
        let mut line = String::new();
        if reader.read_line(&mut line)? == 0 || line.trim().is_empty() {
            break;
        }
        if let Some((name, value)) = line.split_once(':') {
            if name.eq_ignore_ascii_case("host") {
                host = Some(value.trim().to_owned());
            }
        }
    }
    let mut words = request_line.split_whitespace();
    let (method, target) = (words.next().unwrap_or(""), words.next().unwrap_or(""));
    let path = target.split('?').next().unwrap_or("");
    // Only pages asked for by this machine's name for itself: another site's
    // page in the browser that points a name of its own at 127.0.0.1 must
    // not read the image or stop the render.
    let local_host = host.as_deref().is_some_and(|h| {
        let name = h.rsplit_once(':').map_or(h, |(name, _)| name);
        matches!(name, "127.0.0.1" | "localhost")
    });
    let mut out = stream;
    if !local_host {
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
    write!(
        out,
        "HTTP/1.1 {status}\r\nContent-Type: {content_type}\r\nContent-Length: {}\r\n\
         Cache-Control: no-store\r\nConnection: close\r\n\r\n",
        body.len()
    )?;
    out.write_all(body)?;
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
