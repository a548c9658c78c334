//! Opens a page in a real headless Chromium: one run dumps the DOM after `load` (where the
//! page's health script has left its counts on `<body>`) and takes a screenshot, and the
//! browser's log on stderr gives the console errors.

use std::collections::{BTreeMap, HashSet};
use std::fs::File;
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use crate::error::{Error, Result};

/// How long the browser may take before it is killed.
pub const TIMEOUT: Duration = Duration::from_secs(60);

/// A screenshot smaller than this cannot show a rendered report.
pub const MIN_SCREENSHOT_BYTES: u64 = 2_000;

const CANDIDATES: [&str; 3] = [
    "/usr/bin/chromium",
    "/usr/bin/chromium-browser",
    "/usr/bin/google-chrome",
];

/// What the browser saw of a page.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BrowserCheck {
    /// `<table>` elements after load.
    pub tables: usize,
    /// `<img>` elements after load.
    pub images: usize,
    /// Images that loaded and decoded (`complete` with a non-zero natural width).
    pub images_loaded: usize,
    /// Script errors and failed resource loads the page counted.
    pub js_errors: usize,
    /// Console errors and uncaught exceptions from the browser's log.
    pub console_errors: Vec<String>,
    /// Size of the screenshot file.
    pub screenshot_bytes: u64,
    /// Distinct colours in a grid of pixels sampled from the screenshot (1 = blank).
    pub screenshot_colours: usize,
    /// Every attribute of `<body>` after load, by name (`data-tables`, …).
    pub body_attributes: BTreeMap<String, String>,
}

impl BrowserCheck {
    /// Everything wrong with the page, empty when it rendered cleanly.
    pub fn problems(&self) -> Vec<String> {
        let mut problems = Vec::new();
        if self.tables == 0 {
            problems.push("no table on the page".to_owned());
        }
        if self.images_loaded < self.images {
            problems.push(format!(
                "{} of {} images did not load",
                self.images - self.images_loaded,
                self.images
            ));
        }
        if self.js_errors > 0 {
            problems.push(format!(
                "{} script or resource errors on the page",
                self.js_errors
            ));
        }
        problems.extend(
            self.console_errors
                .iter()
                .map(|e| format!("console error: {e}")),
        );
        if self.screenshot_bytes < MIN_SCREENSHOT_BYTES {
            problems.push(format!(
                "screenshot is only {} bytes",
                self.screenshot_bytes
            ));
        }
        if self.screenshot_colours <= 1 {
            problems.push("screenshot is blank (one colour)".to_owned());
        }
        problems
    }
}

/// The browser named by the `CHROMIUM` environment variable, else the first of
/// `/usr/bin/chromium`, `/usr/bin/chromium-browser`, `/usr/bin/google-chrome` that exists.
pub fn find() -> Option<PathBuf> {
    if let Some(path) = std::env::var_os("CHROMIUM").filter(|p| !p.is_empty()) {
        return Some(PathBuf::from(path));
    }
    CANDIDATES.iter().map(PathBuf::from).find(|p| p.is_file())
}

/// Opens `html` in `browser` (headless, a fresh profile, no network), reads the page's health
/// after load and writes a 1280×2400 screenshot to `screenshot`. An error means the check could
/// not be made (the browser failed or timed out, the page has no health script, the screenshot
/// is not a PNG); what is wrong with the page itself is in [`BrowserCheck::problems`].
pub fn check_page(browser: &Path, html: &Path, screenshot: &Path) -> Result<BrowserCheck> {
    let fail = |reason: String| Error::Browser {
        browser: browser.to_path_buf(),
        page: html.to_path_buf(),
        reason,
    };
    let page = html
        .canonicalize()
        .map_err(|e| fail(format!("cannot resolve the page's path: {e}")))?;
    let shot = absolute(screenshot).map_err(|e| fail(format!("screenshot path: {e}")))?;
    // A stale screenshot must not pass for this run's.
    let _ = std::fs::remove_file(&shot);
    let work = tempfile::tempdir().map_err(|e| fail(format!("temp dir: {e}")))?;
    let (stdout_path, stderr_path) = (work.path().join("dom.html"), work.path().join("log.txt"));
    let file =
        |path: &Path| File::create(path).map_err(|e| fail(format!("{}: {e}", path.display())));

    let mut command = Command::new(browser);
    command
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--disable-dev-shm-usage",
            "--allow-file-access-from-files",
            "--hide-scrollbars",
            "--enable-logging=stderr",
            "--v=0",
            "--virtual-time-budget=5000",
            "--window-size=1280,2400",
            "--dump-dom",
        ])
        .arg(format!(
            "--user-data-dir={}",
            work.path().join("profile").display()
        ))
        .arg(format!("--screenshot={}", shot.display()))
        .arg(file_url(&page))
        .stdin(Stdio::null())
        .stdout(file(&stdout_path)?)
        .stderr(file(&stderr_path)?)
        // Its own process group, so a timeout can kill the browser's helper processes too.
        .process_group(0);
    let mut child = command
        .spawn()
        .map_err(|e| fail(format!("cannot start: {e}")))?;
    let started = Instant::now();
    let status = loop {
        match child.try_wait() {
            Ok(Some(status)) => break status,
            Ok(None) if started.elapsed() < TIMEOUT => {
                std::thread::sleep(Duration::from_millis(50))
            }
            Ok(None) => {
                kill_group(child.id());
                let _ = child.kill();
                let _ = child.wait();
                return Err(fail(format!("killed after {} s", TIMEOUT.as_secs())));
            }
            Err(e) => return Err(fail(format!("cannot wait for it: {e}"))),
        }
    };
    let read = |path: &Path| {
        std::fs::read(path)
            .map(|b| String::from_utf8_lossy(&b).into_owned())
            .map_err(|e| fail(format!("{}: {e}", path.display())))
    };
    let (dom, log) = (read(&stdout_path)?, read(&stderr_path)?);
    if !status.success() {
        return Err(fail(format!(
            "exited with {status}; log tail:\n{}",
            tail(&log, 20)
        )));
    }

    let attributes = body_attributes(&dom);
    if attributes.get("data-ready").map(String::as_str) != Some("1") {
        return Err(fail(
            "no data-ready=\"1\" on <body> after load: not a report_page page, or its health script did not run"
                .to_owned(),
        ));
    }
    let count = |name: &str| -> Result<usize> {
        let value = attributes.get(name).map(String::as_str).unwrap_or("");
        value
            .parse()
            .map_err(|_| fail(format!("<body {name}=\"{value}\"> is not a count")))
    };
    let (screenshot_bytes, screenshot_colours) = inspect_screenshot(&shot)?;
    Ok(BrowserCheck {
        tables: count("data-tables")?,
        images: count("data-images")?,
        images_loaded: count("data-images-loaded")?,
        js_errors: count("data-errors")?,
        console_errors: console_errors(&log),
        screenshot_bytes,
        screenshot_colours,
        body_attributes: attributes,
    })
}

fn absolute(path: &Path) -> std::io::Result<PathBuf> {
    if path.is_absolute() {
        Ok(path.to_path_buf())
    } else {
        Ok(std::env::current_dir()?.join(path))
    }
}

fn kill_group(pid: u32) {
    if let Ok(pid) = i32::try_from(pid) {
        // SAFETY: kill(2) with a negative pid signals that process group; it touches no memory.
        unsafe {
            libc::kill(-pid, libc::SIGKILL);
        }
    }
}

/// `file://` URL of an absolute path, bytes outside the unreserved set percent-encoded.
fn file_url(path: &Path) -> String {
    let mut url = String::from("file://");
    for &b in path.as_os_str().as_encoded_bytes() {
        if b.is_ascii_alphanumeric() || b"/-._~".contains(&b) {
            url.push(char::from(b));
        } else {
            url.push_str(&format!("%{b:02X}"));
        }
    }
    url
}

fn tail(text: &str, lines: usize) -> String {
    let all: Vec<&str> = text.lines().collect();
    all[all.len().saturating_sub(lines)..].join("\n")
}

/// The attributes of the first `<body …>` tag in serialized HTML, entities decoded.
fn body_attributes(dom: &str) -> BTreeMap<String, String> {
    let mut attributes = BTreeMap::new();
    let Some(start) = dom.find("<body") else {
        return attributes;
    };
    let mut rest = &dom[start + "<body".len()..];
    loop {
        rest = rest.trim_start();
        if rest.is_empty() || rest.starts_with('>') || rest.starts_with("/>") {
            break;
        }
        let name_end = rest
            .find(|c: char| c == '=' || c == '>' || c.is_whitespace())
            .unwrap_or(rest.len());
        let name = rest[..name_end].to_ascii_lowercase();
        rest = &rest[name_end..];
        let mut value = String::new();
        if let Some(after) = rest.strip_prefix('=') {
            // Chromium quotes every attribute value with `"`.
            if let Some(quoted) = after.strip_prefix('"') {
                let end = quoted.find('"').unwrap_or(quoted.len());
                value = decode_entities(&quoted[..end]);
                rest = quoted.get(end + 1..).unwrap_or("");
            } else {
                let end = after
                    .find(|c: char| c == '>' || c.is_whitespace())
                    .unwrap_or(after.len());
                value = decode_entities(&after[..end]);
                rest = &after[end..];
            }
        }
        if name.is_empty() {
            break;
        }
        attributes.insert(name, value);
    }
    attributes
}

fn decode_entities(text: &str) -> String {
    text.replace("&quot;", "\"")
        .replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&nbsp;", "\u{a0}")
        .replace("&#39;", "'")
        .replace("&amp;", "&")
}

/// Console errors in Chromium's stderr log. It logs every console message at INFO whatever its
/// level (`[…:INFO:CONSOLE:12] "message", source: file:///… (12)`), so errors are told apart by
/// their text: uncaught exceptions start with `Uncaught`, and the page's health script tags
/// `console.error` output with `console.error:`. Lines logged at ERROR are kept too, for
/// builds that do map the level.
fn console_errors(log: &str) -> Vec<String> {
    log.lines()
        .filter_map(|line| {
            let (prefix, message) = line.split_once("CONSOLE")?;
            let message = message.split_once("] ").map_or(message, |(_, m)| m);
            let text = message.trim_start_matches('"');
            let is_error = prefix.ends_with(":ERROR:")
                || text.starts_with("Uncaught")
                || text.starts_with(CONSOLE_ERROR_TAG);
            is_error.then(|| message.to_owned())
        })
        .collect()
}

/// How the page's health script prefixes what `console.error` prints.
pub(crate) const CONSOLE_ERROR_TAG: &str = "console.error:";

/// The screenshot's size and the distinct colours in a grid of its pixels.
fn inspect_screenshot(path: &Path) -> Result<(u64, usize)> {
    let fail = |reason: String| Error::Screenshot {
        path: path.to_path_buf(),
        reason,
    };
    let bytes = std::fs::read(path).map_err(|e| fail(format!("not written: {e}")))?;
    if !bytes.starts_with(b"\x89PNG\r\n\x1a\n") {
        return Err(fail("not a PNG (wrong magic bytes)".to_owned()));
    }
    let mut decoder = png::Decoder::new(bytes.as_slice());
    decoder.set_transformations(png::Transformations::EXPAND);
    let mut reader = decoder
        .read_info()
        .map_err(|e| fail(format!("undecodable PNG: {e}")))?;
    let mut pixels = vec![0; reader.output_buffer_size()];
    let frame = reader
        .next_frame(&mut pixels)
        .map_err(|e| fail(format!("undecodable PNG: {e}")))?;
    let (width, height) = (frame.width as usize, frame.height as usize);
    let pixel = frame.line_size / width.max(1);
    let mut colours = HashSet::new();
    const GRID: usize = 64;
    for gy in 0..GRID {
        for gx in 0..GRID {
            let (x, y) = (gx * width / GRID, gy * height / GRID);
            let at = y * frame.line_size + x * pixel;
            if let Some(p) = pixels.get(at..at + pixel) {
                colours.insert(p.to_vec());
            }
        }
    }
    Ok((bytes.len() as u64, colours.len()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn body_attributes_are_parsed() {
        let dom = r#"<html><head></head><body class="x y" data-ready="1" data-note="a &amp; &quot;b&quot; > c" hidden><p>"#;
        let attributes = body_attributes(dom);
        assert_eq!(attributes["class"], "x y");
        assert_eq!(attributes["data-ready"], "1");
        assert_eq!(attributes["data-note"], r#"a & "b" > c"#);
        assert_eq!(attributes["hidden"], "");
        assert_eq!(attributes.len(), 4);
    }

    #[test]
    fn console_errors_are_told_from_other_messages() {
        let log = r#"[1:1:1222/1.1:ERROR:dbus/bus.cc:405] Failed to connect to the bus
[1:1:1222/1.2:INFO:CONSOLE:4] "a log", source: file:///p.html (4)
[1:1:1222/1.3:INFO:CONSOLE:4] "console.error: bad", source: file:///p.html (4)
[1:1:1222/1.4:INFO:CONSOLE:9] "Uncaught Error: boom", source: file:///p.html (9)
[1:1:1222/1.5:ERROR:CONSOLE(3)] "old style", source: file:///p.html (3)"#;
        let errors = console_errors(log);
        assert_eq!(errors.len(), 3, "{errors:?}");
        assert!(errors[0].contains("console.error: bad"));
        assert!(errors[1].contains("Uncaught Error: boom"));
        assert!(errors[2].contains("old style"));
    }

    #[test]
    fn file_urls_are_encoded() {
        assert_eq!(
            file_url(Path::new("/tmp/a b/r#1.html")),
            "file:///tmp/a%20b/r%231.html"
        );
    }

    #[test]
    fn problems_list_everything_wrong() {
        let clean = BrowserCheck {
            tables: 1,
            images: 2,
            images_loaded: 2,
            js_errors: 0,
            console_errors: vec![],
            screenshot_bytes: 50_000,
            screenshot_colours: 40,
            body_attributes: BTreeMap::new(),
        };
        assert!(clean.problems().is_empty());
        let broken = BrowserCheck {
            tables: 0,
            images_loaded: 1,
            js_errors: 2,
            console_errors: vec!["Uncaught x".into()],
            screenshot_bytes: 100,
            screenshot_colours: 1,
            ..clean
        };
        assert_eq!(broken.problems().len(), 6, "{:?}", broken.problems());
    }
}
