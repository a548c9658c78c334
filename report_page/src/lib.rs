//! Self-contained HTML pages for the results folders: [`write_page`] reads a folder's
//! `report.md` (CommonMark with pipe tables) and writes one HTML file beside it with inline
//! CSS and scripts only, a contents list of the `##` headings, sortable tables, and the
//! figures referenced by their relative paths (checked to exist; nothing is fetched from the
//! network). [`chromium`] opens such a page in a real headless Chromium and reports what the
//! browser saw: tables, images loaded, script and console errors, and a screenshot.

#![warn(missing_docs)]

pub mod chromium;
mod error;
mod markdown;
mod template;

use std::path::Path;

pub use chromium::BrowserCheck;
pub use error::{Error, Result};

/// What a written page holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PageSummary {
    /// Tables in the page.
    pub tables: usize,
    /// Images in the page.
    pub images: usize,
    /// Headings of every level.
    pub headings: usize,
    /// Size of the written HTML file.
    pub bytes: usize,
}

/// Renders the markdown file `markdown` into the HTML file `html`, titled with the first `#`
/// heading. Image paths and `.md` links are resolved against the markdown's folder, where the
/// page is meant to live: a missing or non-local image is an error, and a link to `x.md`
/// becomes `x.html` when that file exists there.
pub fn write_page(markdown: &Path, html: &Path) -> Result<PageSummary> {
    let text = std::fs::read_to_string(markdown).map_err(|source| Error::Read {
        path: markdown.to_path_buf(),
        source,
    })?;
    let body = markdown::render(&text, markdown)?;
    let title = body.title.unwrap_or_else(|| {
        markdown
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default()
    });
    let page = template::page(&title, &body.html);
    std::fs::write(html, &page).map_err(|source| Error::Write {
        path: html.to_path_buf(),
        source,
    })?;
    Ok(PageSummary {
        tables: body.tables,
        images: body.images,
        headings: body.headings,
        bytes: page.len(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::fs;

    const REPORT: &str = "\
# Results: run `quick`

Intro with **bold** and `code`; see [the sensitivity run](sens/report.md#results) and
[the missing one](other/report.md).

## Results, `study` protocol

| agent | Collision (%) |
|---|---|
| CQL | 14.46 [11.24, 17.74] |
| BC | – |

### Details

![Collision rates](collision.png)

## Paired effects

- one
- two

| a | b |
|---|---|
| 1 | 2 |
";

    fn setup() -> (tempfile::TempDir, std::path::PathBuf) {
        let dir = tempfile::tempdir().expect("temp dir");
        fs::write(dir.path().join("collision.png"), b"not really a png").expect("image");
        fs::create_dir(dir.path().join("sens")).expect("sens");
        fs::write(dir.path().join("sens/report.html"), "<html></html>").expect("sibling");
        let md = dir.path().join("report.md");
        (dir, md)
    }

    #[test]
    fn renders_tables_contents_images_and_links() {
        let (dir, md) = setup();
        fs::write(&md, REPORT).expect("markdown");
        let html_path = dir.path().join("report.html");
        let summary = write_page(&md, &html_path).expect("page");
        let html = fs::read_to_string(&html_path).expect("read page");

        assert_eq!(summary.tables, 2);
        assert_eq!(summary.images, 1);
        assert_eq!(summary.headings, 4);
        assert_eq!(summary.bytes, html.len());

        assert!(html.contains("<title>Results: run quick</title>"));
        assert_eq!(
            html.matches(r#"<div class="table-wrap"><table>"#).count(),
            2
        );
        assert!(html.contains("<thead>"));
        assert!(html.contains("header.addEventListener('click'"));
        assert!(html.contains(
            r##"<li><a href="#results-study-protocol">Results, study protocol</a></li>"##
        ));
        assert!(html.contains(r##"<li><a href="#paired-effects">Paired effects</a></li>"##));
        assert!(
            !html.contains(r##"href="#details""##),
            "only ## headings are listed"
        );
        assert!(html.contains(r#"<h2 id="results-study-protocol">"#));
        assert!(html.contains(r#"<h3 id="details">"#));
        // The contents follow the title.
        let h1 = html.find("<h1").expect("h1");
        let toc = html.find(r#"<nav class="toc">"#).expect("toc");
        assert!(h1 < toc && toc < html.find("<h2").expect("h2"));

        assert!(html.contains(r#"<img src="collision.png" alt="Collision rates""#));
        assert!(html.contains(r#"href="sens/report.html#results""#));
        assert!(html.contains(r#"href="other/report.md""#));
        assert!(html.contains("<strong>bold</strong>"));
        assert!(html.contains("<code>code</code>"));

        // Inline only: no external script, stylesheet or URL.
        assert!(!html.contains("<script src"));
        assert!(!html.contains("<link"));
        assert!(!html.contains("http://") && !html.contains("https://"));
        let health = html.find("addEventListener('error'").expect("error hook");
        assert!(
            health < html.find("<style>").expect("style"),
            "error hook comes first"
        );
        assert!(html.contains(&format!("'{}'", chromium::CONSOLE_ERROR_TAG)));
    }

    #[test]
    fn a_missing_image_is_an_error_naming_it() {
        let (dir, md) = setup();
        fs::write(&md, "# T\n\n![gone](figs/gone.png)\n").expect("markdown");
        let err = write_page(&md, &dir.path().join("report.html")).expect_err("missing image");
        assert!(matches!(err, Error::MissingImage { .. }), "{err:?}");
        let message = err.to_string();
        assert!(message.contains("figs/gone.png"), "{message}");
        assert!(message.contains("report.md"), "{message}");
        assert!(!dir.path().join("report.html").exists());
    }

    #[test]
    fn network_and_absolute_images_are_refused() {
        let (dir, md) = setup();
        for image in ["https://example.org/a.png", "http://x/a.png", "/tmp/a.png"] {
            fs::write(&md, format!("# T\n\n![x]({image})\n")).expect("markdown");
            let err = write_page(&md, &dir.path().join("report.html")).expect_err(image);
            assert!(matches!(err, Error::NonLocalImage { .. }), "{err:?}");
            assert!(err.to_string().contains(image), "{err}");
        }
    }

    #[test]
    fn a_page_without_a_title_uses_the_file_name() {
        let (dir, md) = setup();
        fs::write(&md, "## Only\n\ntext &\n").expect("markdown");
        let html_path = dir.path().join("report.html");
        write_page(&md, &html_path).expect("page");
        let html = fs::read_to_string(&html_path).expect("read page");
        assert!(html.contains("<title>report</title>"));
        assert!(html.contains(r##"<a href="#only">Only</a>"##));
    }
}
