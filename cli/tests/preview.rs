//! Watching a render: the packets `--display-server` sends a (fake) tev
//! viewer decode to the image the render writes; `--preview-http` serves a
//! page that headless Chromium sees change, and its stop button interrupts
//! the render, which then writes what it has.

use std::io::{BufRead, BufReader, Read, Write};
use std::net::{TcpListener, TcpStream};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

mod common;
use common::{finishes_within, scratch, stochray};

const SCENE: &str = "screen 96 72\nsamples 3\neyep 0 -8 2.5\nlookp 0 0 0.8\n\
    light 1 extended 1.5 4 -5 8\n\
    surface red ambient 0.1 0.02 0.02 diffuse 0.8 0.1 0.1 specular 0.4 0.4 0.4 specpow 30\n\
    surface floor ambient 0.1 0.1 0.1 diffuse 0.7 0.7 0.7\n\
    sphere red 1 0 0 1\nplane floor 0 0 0 0 0 1\n";

/// A reader of tev packets, by the layout of tev's Ipc.h.
struct Fields<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl Fields<'_> {
    fn byte(&mut self) -> u8 {
        self.at += 1;
        self.bytes[self.at - 1]
    }
    fn int(&mut self) -> i32 {
        self.at += 4;
        i32::from_le_bytes(self.bytes[self.at - 4..self.at].try_into().unwrap())
    }
    fn long(&mut self) -> i64 {
        self.at += 8;
        i64::from_le_bytes(self.bytes[self.at - 8..self.at].try_into().unwrap())
    }
    fn float(&mut self) -> f32 {
        self.at += 4;
        f32::from_le_bytes(self.bytes[self.at - 4..self.at].try_into().unwrap())
    }
    fn text(&mut self) -> String {
        let end = self.at + self.bytes[self.at..].iter().position(|&b| b == 0).unwrap();
        let text = String::from_utf8(self.bytes[self.at..end].to_vec()).unwrap();
        self.at = end + 1;
        text
    }
}

#[test]
fn a_tev_viewer_receives_the_image_as_the_render_writes_it() {
    let dir = scratch("tev");
    std::fs::write(dir.join("s.ray"), SCENE).unwrap();
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let address = listener.local_addr().unwrap().to_string();
    let mut child = stochray()
        .current_dir(&dir)
        .args([
            "render",
            "-q",
            "s.ray",
            "-o",
            "out.exr",
            "--display-server",
            &address,
        ])
        .spawn()
        .unwrap();
    let (mut stream, _) = listener.accept().unwrap();
    let mut received = Vec::new();
    stream.read_to_end(&mut received).unwrap();
    assert!(child.wait().unwrap().success());

    let mut packets = Vec::new();
    let mut at = 0;
    while at < received.len() {
        let length = u32::from_le_bytes(received[at..at + 4].try_into().unwrap()) as usize;
        packets.push(&received[at..at + length]);
        at += length;
    }
    assert_eq!(at, received.len(), "the stream is whole packets");
    // The first creates a 96×72 image of R, G, B and the sample counts.
    let mut create = Fields {
        bytes: packets[0],
        at: 4,
    };
    assert_eq!(create.byte(), 4, "CreateImage");
    assert_eq!(create.byte(), 1, "grab focus");
    assert_eq!(create.text(), "s.ray");
    assert_eq!((create.int(), create.int()), (96, 72));
    let channels = create.int();
    let names: Vec<String> = (0..channels).map(|_| create.text()).collect();
    assert_eq!(names, ["R", "G", "B", "samples"]);
    assert_eq!(create.at, packets[0].len());

    // The updates (v3), applied in order, give the image the render wrote.
    let mut image = vec![[f32::NAN; 4]; 96 * 72];
    for packet in &packets[1..] {
        let mut f = Fields {
            bytes: packet,
            at: 4,
        };
        assert_eq!(f.byte(), 6, "UpdateImage v3");
        f.byte();
        assert_eq!(f.text(), "s.ray");
        let n = f.int() as usize;
        let names: Vec<String> = (0..n).map(|_| f.text()).collect();
        assert_eq!(names, ["R", "G", "B", "samples"]);
        let (x0, y0, w, h) = (f.int(), f.int(), f.int(), f.int());
        let offsets: Vec<i64> = (0..n).map(|_| f.long()).collect();
        let strides: Vec<i64> = (0..n).map(|_| f.long()).collect();
        let data: Vec<f32> =
            std::iter::from_fn(|| (f.at < packet.len()).then(|| f.float())).collect();
        assert_eq!(f.at, packet.len());
        for k in 0..(w * h) as usize {
            let (x, y) = (x0 as usize + k % w as usize, y0 as usize + k / w as usize);
            for c in 0..n {
                image[y * 96 + x][c] = data[(offsets[c] + k as i64 * strides[c]) as usize];
            }
        }
    }
    let written = image::open(dir.join("out.exr")).unwrap().into_rgb32f();
    for (k, (got, want)) in image.iter().zip(written.pixels()).enumerate() {
        assert_eq!(got[..3], want.0[..], "pixel {k}");
        assert_eq!(got[3], 9.0, "pixel {k} has its 3x3 samples");
    }
}

#[test]
fn a_tev_viewer_receives_the_aovs_as_extra_channels() {
    let dir = scratch("tev-aov");
    std::fs::write(dir.join("s.ray"), SCENE).unwrap();
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let address = listener.local_addr().unwrap().to_string();
    let mut child = stochray()
        .current_dir(&dir)
        .args(["render", "-q", "s.ray", "-o", "out.exr"])
        .args(["--aov", "albedo,depth", "--display-server", &address])
        .spawn()
        .unwrap();
    let (mut stream, _) = listener.accept().unwrap();
    let mut received = Vec::new();
    stream.read_to_end(&mut received).unwrap();
    assert!(child.wait().unwrap().success());
    // The last update of each tile wins; collect the albedo's red channel.
    let mut albedo_red = vec![f32::NAN; 96 * 72];
    let mut at = 0;
    let mut names_seen = Vec::new();
    while at < received.len() {
        let length = u32::from_le_bytes(received[at..at + 4].try_into().unwrap()) as usize;
        let packet = &received[at..at + length];
        at += length;
        let mut f = Fields {
            bytes: packet,
            at: 4,
        };
        if f.byte() != 6 {
            continue;
        }
        f.byte();
        f.text();
        let n = f.int() as usize;
        let names: Vec<String> = (0..n).map(|_| f.text()).collect();
        let (x0, y0, w, h) = (f.int(), f.int(), f.int(), f.int());
        let offsets: Vec<i64> = (0..n).map(|_| f.long()).collect();
        let strides: Vec<i64> = (0..n).map(|_| f.long()).collect();
        let data: Vec<f32> =
            std::iter::from_fn(|| (f.at < packet.len()).then(|| f.float())).collect();
        let red = names.iter().position(|c| c == "albedo.R").unwrap();
        for k in 0..(w * h) as usize {
            let (x, y) = (x0 as usize + k % w as usize, y0 as usize + k / w as usize);
            albedo_red[y * 96 + x] = data[(offsets[red] + k as i64 * strides[red]) as usize];
        }
        names_seen = names;
    }
    assert_eq!(
        names_seen,
        [
            "R", "G", "B", "samples", "albedo.R", "albedo.G", "albedo.B", "normal.X", "normal.Y",
            "normal.Z", "depth.Z"
        ]
    );
    // They are the albedo the render wrote beside the image.
    let written = image::open(dir.join("out.albedo.exr"))
        .unwrap()
        .into_rgb32f();
    for (k, (got, want)) in albedo_red.iter().zip(written.pixels()).enumerate() {
        assert_eq!(*got, want.0[0], "pixel {k}");
    }
}

#[test]
fn a_display_server_that_is_not_there_is_a_clear_error_before_the_render() {
    let dir = scratch("no-tev");
    std::fs::write(dir.join("s.ray"), SCENE).unwrap();
    // A port that was free a moment ago.
    let port = TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let out = stochray()
        .current_dir(&dir)
        .args(["render", "-q", "s.ray", "-o", "out.png"])
        .args(["--display-server", &format!("127.0.0.1:{port}")])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let message = String::from_utf8_lossy(&out.stderr);
    assert!(message.contains("is tev running?"), "{message}");
    assert!(!dir.join("out.png").exists());
}

/// A render of a few seconds serving its page; returns it and the page's port.
fn start_with_page(dir: &Path, seconds: u32) -> (Child, u16) {
    std::fs::write(
        dir.join("s.ray"),
        SCENE.replace("screen 96 72", "screen 160 120"),
    )
    .unwrap();
    let mut child = stochray()
        .current_dir(dir)
        .args([
            "render",
            "-q",
            "s.ray",
            "-o",
            "out.png",
            "--preview-http",
            "0",
        ])
        .args(["--time", &format!("{seconds}s")])
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stderr = BufReader::new(child.stderr.take().unwrap());
    let mut line = String::new();
    stderr.read_line(&mut line).unwrap();
    // The rest is drained, so that the render's messages have somewhere to go.
    std::thread::spawn(move || std::io::copy(&mut stderr, &mut std::io::sink()));
    let port = line
        .trim()
        .strip_prefix("stochray: preview at http://127.0.0.1:")
        .and_then(|rest| rest.strip_suffix('/'))
        .unwrap_or_else(|| panic!("no preview address in {line:?}"))
        .parse()
        .unwrap();
    (child, port)
}

/// One HTTP request; the response's status line and body.
fn request(port: u16, method: &str, path: &str) -> (String, Vec<u8>) {
    request_with(port, method, path, "")
}

/// One HTTP request with `headers` (each line ending in CRLF) after the Host.
fn request_with(port: u16, method: &str, path: &str, headers: &str) -> (String, Vec<u8>) {
    let mut stream = TcpStream::connect(("127.0.0.1", port)).unwrap();
    write!(
        stream,
        "{method} {path} HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\n{headers}\r\n"
    )
    .unwrap();
    let mut response = Vec::new();
    stream.read_to_end(&mut response).unwrap();
    let split = response.windows(4).position(|w| w == b"\r\n\r\n").unwrap();
    let head = String::from_utf8_lossy(&response[..split]).to_string();
    (
        head.lines().next().unwrap().to_owned(),
        response[split + 4..].to_vec(),
    )
}

#[test]
fn the_page_s_stop_interrupts_the_render_which_writes_what_it_has() {
    let dir = scratch("stop");
    let (mut child, port) = start_with_page(&dir, 60);
    let (status, page) = request(port, "GET", "/");
    assert_eq!(status, "HTTP/1.1 200 OK");
    assert!(String::from_utf8_lossy(&page).contains("samples per pixel"));
    let (status, png) = request(port, "GET", "/image.png");
    assert_eq!(status, "HTTP/1.1 200 OK");
    assert_eq!(&png[1..4], b"PNG");
    let started = Instant::now();
    assert_eq!(request(port, "POST", "/stop").0, "HTTP/1.1 200 OK");
    let code = child.wait().unwrap().code();
    assert_eq!(code, Some(130), "stopped as by Ctrl-C");
    assert!(
        started.elapsed() < Duration::from_secs(30),
        "the 60 s render stopped early"
    );
    assert!(dir.join("out.png").exists(), "the image so far is written");
}

#[test]
fn headless_chromium_sees_the_page_change_as_the_render_converges() {
    let Some(chromium) = ["chromium", "chromium-browser", "google-chrome"]
        .into_iter()
        .find(|name| {
            Command::new(name)
                .arg("--version")
                .output()
                .is_ok_and(|o| o.status.success())
        })
    else {
        eprintln!("skipped: no chromium on the PATH (apt-get install chromium)");
        return;
    };
    let dir = scratch("chromium");
    let (mut child, port) = start_with_page(&dir, 40);
    let url = format!("http://127.0.0.1:{port}/");
    let headless = |extra: &[&str]| {
        Command::new(chromium)
            .args([
                "--headless",
                "--no-sandbox",
                "--disable-gpu",
                "--virtual-time-budget=5000",
            ])
            .args(extra)
            .arg(&url)
            .stderr(Stdio::null())
            .output()
            .unwrap()
    };
    // The page counts the new images it has shown in <body data-updates>.
    // Chromium's virtual time runs ahead of the render's real time, so on a
    // loaded machine (the whole test suite beside it) one visit may see a
    // single new image: up to five visits.
    let mut seen = Vec::new();
    for _ in 0..5 {
        let dom = String::from_utf8_lossy(&headless(&["--dump-dom"]).stdout).to_string();
        let updates: u32 = dom
            .split("data-updates=\"")
            .nth(1)
            .and_then(|rest| rest.split('"').next())
            .and_then(|n| n.parse().ok())
            .unwrap_or_else(|| panic!("no update count in the page: {dom}"));
        seen.push(updates);
        if updates >= 2 {
            break;
        }
    }
    assert!(
        seen.iter().any(|&u| u >= 2),
        "the image changed {seen:?} times in five visits"
    );
    let shot = dir.join("page.png");
    let window = "--window-size=760,440".to_owned();
    let screenshot = format!("--screenshot={}", shot.display());
    headless(&[&window, &screenshot]);
    let picture = image::open(&shot).unwrap().into_rgb8();
    assert_eq!(picture.dimensions(), (760, 440));
    // Not a blank page: the render's pixels are in it.
    let distinct: std::collections::HashSet<_> = picture.pixels().map(|p| p.0).collect();
    assert!(distinct.len() > 100, "{} colours", distinct.len());
    request(port, "POST", "/stop");
    child.wait().unwrap();
}

#[test]
fn the_page_serves_no_other_site_and_outlasts_a_line_without_end() {
    let dir = scratch("hostile-http");
    let (mut child, port) = start_with_page(&dir, 60);
    // Another site's page may post to 127.0.0.1 (a form needs no
    // permission): its Origin gives it away, and the render goes on.
    let (status, _) = request_with(port, "POST", "/stop", "Origin: http://evil.example\r\n");
    assert_eq!(status, "HTTP/1.1 403 Forbidden");
    std::thread::sleep(Duration::from_millis(300));
    assert!(
        child.try_wait().unwrap().is_none(),
        "a foreign page stopped the render"
    );
    // A request line that never ends grew until memory ran out: the server
    // now stops reading it and closes the connection.
    let mut stream = TcpStream::connect(("127.0.0.1", port)).unwrap();
    stream
        .set_read_timeout(Some(Duration::from_secs(20)))
        .unwrap();
    let _ = stream.write_all(&vec![b'A'; 1 << 20]);
    let mut rest = Vec::new();
    if let Err(e) = stream.read_to_end(&mut rest) {
        assert!(
            !matches!(
                e.kind(),
                std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
            ),
            "the server was still reading a 1 MB line after 20 s"
        );
    }
    // The page's own origin still stops the render.
    let origin = format!("Origin: http://127.0.0.1:{port}\r\n");
    assert_eq!(
        request_with(port, "POST", "/stop", &origin).0,
        "HTTP/1.1 200 OK"
    );
    assert_eq!(child.wait().unwrap().code(), Some(130));
}

#[test]
fn a_display_server_that_stops_reading_does_not_hold_up_the_render() {
    let dir = scratch("tev-stalled");
    std::fs::write(
        dir.join("s.ray"),
        "screen 1024 1024\neyep 0 -5 0\nlookp 0 0 0\nlight 1 point 0 -5 5\nsphere 1 0 0 0\n",
    )
    .unwrap();
    // Accepts, then reads nothing: the image's megabytes fill the buffers.
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let address = listener.local_addr().unwrap().to_string();
    let holder = std::thread::spawn(move || listener.accept().map(|(stream, _)| stream));
    let o = finishes_within(
        stochray()
            .current_dir(&dir)
            .args(["render", "-q", "s.ray", "-o", "out.png", "-p", "-n"])
            .args(["--display-server", &address]),
        90,
    );
    let message = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{message}");
    assert!(message.contains("read nothing"), "{message}");
    assert!(dir.join("out.png").exists());
    drop(holder.join());
}

#[test]
fn a_client_that_trickles_its_request_is_dropped_and_a_second_host_refused() {
    let dir = scratch("slow-client");
    let (mut child, port) = start_with_page(&dir, 60);
    // Two Host lines: which one counts is what a rebinding page plays on.
    let (status, _) = request_with(port, "GET", "/status", "Host: evil.example\r\n");
    assert_eq!(status, "HTTP/1.1 400 Bad Request");
    // A byte a second, each well within the 10 s a read may wait: the whole
    // request gets 10 s, then the connection is closed.
    let mut stream = TcpStream::connect(("127.0.0.1", port)).unwrap();
    let started = Instant::now();
    let mut closed = false;
    while started.elapsed() < Duration::from_secs(25) {
        if stream.write_all(b"G").is_err() {
            closed = true;
            break;
        }
        std::thread::sleep(Duration::from_millis(500));
    }
    assert!(closed, "a trickling client kept its connection for 25 s");
    assert!(started.elapsed() >= Duration::from_secs(9));
    let _ = child.kill();
    let _ = child.wait();
}
