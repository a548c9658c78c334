//! The pages in a real headless Chromium: a good page loads its images, sorts its tables and
//! raises no error; a broken one is reported as broken. Skipped (with a note) when no browser
//! is installed, unless `REPORT_BROWSER_REQUIRED=1`.

use std::fs;
use std::path::{Path, PathBuf};

use report_page::{chromium, write_page, BrowserCheck};

const NO_BROWSER: &str =
    "no Chromium found at /usr/bin/chromium (set CHROMIUM=…, or apt-get install chromium)";

fn browser() -> Option<PathBuf> {
    let found = chromium::find();
    if found.is_none() {
        assert!(
            std::env::var("REPORT_BROWSER_REQUIRED").as_deref() != Ok("1"),
            "REPORT_BROWSER_REQUIRED=1 but {NO_BROWSER}"
        );
        println!("SKIPPED: {NO_BROWSER}");
    }
    found
}

/// A 32×16 colour gradient.
fn write_png(path: &Path) {
    let file = fs::File::create(path).expect("create png");
    let mut encoder = png::Encoder::new(file, 32, 16);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    let pixels: Vec<u8> = (0..16u8)
        .flat_map(|y| (0..32u8).flat_map(move |x| [x * 8, y * 16, 128]))
        .collect();
    let mut writer = encoder.write_header().expect("png header");
    writer.write_image_data(&pixels).expect("png data");
}

/// The classic 1×1 GIF89a.
const GIF: &[u8] = &[
    0x47, 0x49, 0x46, 0x38, 0x39, 0x61, 0x01, 0x00, 0x01, 0x00, 0x80, 0x00, 0x00, 0x00, 0x00, 0x00,
    0xff, 0xff, 0xff, 0x21, 0xf9, 0x04, 0x01, 0x00, 0x00, 0x00, 0x00, 0x2c, 0x00, 0x00, 0x00, 0x00,
    0x01, 0x00, 0x01, 0x00, 0x00, 0x02, 0x02, 0x44, 0x01, 0x00, 0x3b,
];

const REPORT: &str = "\
# Results: run `browser-test`

Cells read `mean [95 % CI]`; `–` = undefined.

## Results

| agent | Collision (%) |
|---|---|
| BC | 10.50 [9.1, 12.0] |
| CQL | – |
| CQL-H | -2.25 [-3.0, -1.5] |
| IQL | 3 of 3 |

## Figures

![Collision rates](figs/collision.png)

![A pixel](pixel.gif)
";

/// Writes the report and its figures into `dir` and renders the page; returns the page's path.
fn write_report(dir: &Path) -> PathBuf {
    fs::create_dir(dir.join("figs")).expect("figs");
    write_png(&dir.join("figs/collision.png"));
    fs::write(dir.join("pixel.gif"), GIF).expect("gif");
    fs::write(dir.join("report.md"), REPORT).expect("markdown");
    let html = dir.join("report.html");
    let summary = write_page(&dir.join("report.md"), &html).expect("write_page");
    assert_eq!((summary.tables, summary.images), (1, 2));
    html
}

/// Inserts `extra` just before `</body>`.
fn inject(html: &Path, extra: &str) {
    let page = fs::read_to_string(html).expect("read page");
    let at = page.rfind("</body>").expect("</body>");
    fs::write(html, format!("{}{extra}{}", &page[..at], &page[at..])).expect("write page");
}

fn check(browser: &Path, html: &Path, dir: &Path) -> BrowserCheck {
    let screenshot = dir.join("screenshot.png");
    let check = chromium::check_page(browser, html, &screenshot).expect("check_page");
    assert_eq!(
        fs::metadata(&screenshot).expect("screenshot").len(),
        check.screenshot_bytes
    );
    println!("{check:#?}");
    check
}

#[test]
fn a_report_page_renders_cleanly_and_sorts() {
    let Some(browser) = browser() else { return };
    let dir = tempfile::tempdir().expect("temp dir");
    let html = write_report(dir.path());
    // Clicks the numeric column's header twice and records the row order each time.
    inject(
        &html,
        r#"<script>
window.addEventListener('load', function () {
  var table = document.querySelector('table'), header = table.tHead.rows[0].cells[1];
  function order() {
    return Array.prototype.map.call(table.tBodies[0].rows, function (r) { return r.cells[0].textContent; })
      .join(',') + '|' + header.getAttribute('aria-sort');
  }
  header.click();
  document.body.dataset.ascending = order();
  header.click();
  document.body.dataset.descending = order();
});
</script>"#,
    );

    let check = check(&browser, &html, dir.path());
    assert!(check.problems().is_empty(), "{:?}", check.problems());
    assert_eq!(check.tables, 1);
    assert_eq!((check.images, check.images_loaded), (2, 2));
    assert_eq!(check.js_errors, 0);
    assert!(
        check.console_errors.is_empty(),
        "{:?}",
        check.console_errors
    );
    assert!(check.screenshot_colours > 10, "{check:?}");
    // Numbers in order, whatever follows them; `–` last both ways.
    assert_eq!(
        check.body_attributes["data-ascending"],
        "CQL-H,IQL,BC,CQL|ascending"
    );
    assert_eq!(
        check.body_attributes["data-descending"],
        "BC,IQL,CQL-H,CQL|descending"
    );
}

#[test]
fn a_broken_page_is_reported() {
    let Some(browser) = browser() else { return };
    let dir = tempfile::tempdir().expect("temp dir");
    let html = write_report(dir.path());
    inject(
        &html,
        r#"<img src="figs/missing.png" alt="gone">
<script>console.error('bad figure');</script>
<script>throw new Error('boom');</script>"#,
    );

    let check = check(&browser, &html, dir.path());
    let problems = check.problems();
    assert!(!problems.is_empty());
    assert_eq!((check.images, check.images_loaded), (3, 2));
    assert_eq!(check.js_errors, 2, "the missing image and the exception");
    assert_eq!(check.console_errors.len(), 2, "{:?}", check.console_errors);
    assert!(check.console_errors[0].contains("bad figure"));
    assert!(check.console_errors[1].contains("Uncaught Error: boom"));
    assert!(
        problems.iter().any(|p| p.contains("1 of 3 images")),
        "{problems:?}"
    );
}

#[test]
fn a_page_without_the_health_script_is_an_error() {
    let Some(browser) = browser() else { return };
    let dir = tempfile::tempdir().expect("temp dir");
    let html = dir.path().join("plain.html");
    fs::write(
        &html,
        "<!DOCTYPE html><html><body><p>plain</p></body></html>",
    )
    .expect("page");
    let err = chromium::check_page(&browser, &html, &dir.path().join("shot.png"))
        .expect_err("no health script");
    assert!(err.to_string().contains("data-ready"), "{err}");
}
