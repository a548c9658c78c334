//! Markdown to the page's HTML body: anchors on headings, a contents list of the `##`
//! headings, wide tables in a scrolling wrapper, local images checked, `.md` links pointed
//! at their rendered `.html` siblings.

use std::collections::HashSet;
use std::path::{Path, PathBuf};

use pulldown_cmark::{html, CowStr, Event, HeadingLevel, Options, Parser, Tag, TagEnd};

use crate::error::{Error, Result};

/// The rendered body and what it holds.
pub(crate) struct Body {
    /// The text of the first `#` heading.
    pub title: Option<String>,
    pub html: String,
    pub tables: usize,
    pub images: usize,
    pub headings: usize,
}

struct Heading {
    level: HeadingLevel,
    text: String,
    id: String,
}

/// Renders `text`, the contents of the file `markdown` (whose folder relative image and link
/// paths are resolved against).
pub(crate) fn render(text: &str, markdown: &Path) -> Result<Body> {
    let folder = markdown.parent().unwrap_or(Path::new("."));
    let mut events: Vec<Event> =
        Parser::new_ext(text, Options::ENABLE_TABLES | Options::ENABLE_STRIKETHROUGH).collect();
    let headings = assign_heading_ids(&mut events);
    let toc = contents(&headings);
    let title = headings
        .iter()
        .find(|h| h.level == HeadingLevel::H1)
        .map(|h| h.text.clone());

    let mut out = Vec::with_capacity(events.len() + 8);
    let mut toc = Some(toc).filter(|t| !t.is_empty()).map(CowStr::from);
    // The contents go after the title, or first when there is no `#` heading.
    if title.is_none() {
        out.extend(toc.take().map(Event::Html));
    }
    let (mut tables, mut images) = (0, 0);
    for event in events {
        match event {
            Event::Start(Tag::Table(alignments)) => {
                tables += 1;
                out.push(Event::Html(r#"<div class="table-wrap">"#.into()));
                out.push(Event::Start(Tag::Table(alignments)));
            }
            Event::End(TagEnd::Table) => {
                out.push(Event::End(TagEnd::Table));
                out.push(Event::Html("</div>\n".into()));
            }
            Event::Start(Tag::Image {
                link_type,
                dest_url,
                title,
                id,
            }) => {
                images += 1;
                check_image(&dest_url, folder, markdown)?;
                out.push(Event::Start(Tag::Image {
                    link_type,
                    dest_url,
                    title,
                    id,
                }));
            }
            Event::Start(Tag::Link {
                link_type,
                dest_url,
                title,
                id,
            }) => out.push(Event::Start(Tag::Link {
                link_type,
                dest_url: rewrite_md_link(dest_url, folder),
                title,
                id,
            })),
            Event::End(TagEnd::Heading(HeadingLevel::H1)) => {
                out.push(event);
                out.extend(toc.take().map(Event::Html));
            }
            other => out.push(other),
        }
    }
    let mut html = String::with_capacity(text.len() * 2);
    html::push_html(&mut html, out.into_iter());
    Ok(Body {
        title,
        html,
        tables,
        images,
        headings: headings.len(),
    })
}

/// Gives every heading an id made from its text (unique on the page) and returns them all.
fn assign_heading_ids(events: &mut [Event]) -> Vec<Heading> {
    let mut taken = HashSet::new();
    let mut headings = Vec::new();
    for i in 0..events.len() {
        let Event::Start(Tag::Heading { level, .. }) = events[i] else {
            continue;
        };
        let mut text = String::new();
        for event in &events[i + 1..] {
            match event {
                Event::End(TagEnd::Heading(_)) => break,
                Event::Text(t) | Event::Code(t) => text.push_str(t),
                Event::SoftBreak | Event::HardBreak => text.push(' '),
                _ => {}
            }
        }
        let id = unique(slug(&text), &mut taken);
        if let Event::Start(Tag::Heading { id: slot, .. }) = &mut events[i] {
            *slot = Some(id.clone().into());
        }
        headings.push(Heading { level, text, id });
    }
    headings
}

/// Lower-case letters and digits, runs of spaces, `-` and `_` as one `-`, the rest dropped.
fn slug(text: &str) -> String {
    let mut slug = String::new();
    for c in text.chars().flat_map(char::to_lowercase) {
        if c.is_alphanumeric() {
            slug.push(c);
        } else if (c.is_whitespace() || c == '-' || c == '_') && !slug.ends_with('-') {
            slug.push('-');
        }
    }
    let slug = slug.trim_matches('-');
    if slug.is_empty() {
        "section".to_owned()
    } else {
        slug.to_owned()
    }
}

fn unique(base: String, taken: &mut HashSet<String>) -> String {
    let mut id = base.clone();
    let mut n = 1;
    while !taken.insert(id.clone()) {
        n += 1;
        id = format!("{base}-{n}");
    }
    id
}

/// The contents list of the `##` headings, empty when there are none.
fn contents(headings: &[Heading]) -> String {
    let items: Vec<String> = headings
        .iter()
        .filter(|h| h.level == HeadingLevel::H2)
        .map(|h| {
            format!(
                "<li><a href=\"#{}\">{}</a></li>",
                escape(&h.id),
                escape(&h.text)
            )
        })
        .collect();
    if items.is_empty() {
        return String::new();
    }
    format!(
        "<nav class=\"toc\"><p class=\"toc-title\">Contents</p><ul>\n{}\n</ul></nav>\n",
        items.join("\n")
    )
}

/// Refuses an image the page could not show offline from its own folder.
fn check_image(dest: &str, folder: &Path, markdown: &Path) -> Result<()> {
    let refuse = |reason| Error::NonLocalImage {
        markdown: markdown.to_path_buf(),
        image: dest.to_owned(),
        reason,
    };
    if let Some(scheme) = scheme(dest) {
        return Err(refuse(if scheme == "http" || scheme == "https" {
            "a network URL; report pages load nothing from the network"
        } else {
            "a URL"
        }));
    }
    if dest.starts_with('/') {
        return Err(refuse(
            "an absolute path; the page must work wherever its folder is copied",
        ));
    }
    let resolved = local_path(dest, folder);
    if resolved.is_file() {
        Ok(())
    } else {
        Err(Error::MissingImage {
            markdown: markdown.to_path_buf(),
            image: dest.to_owned(),
            resolved,
        })
    }
}

/// `x/report.md#part` becomes `x/report.html#part` when `x/report.html` is beside the markdown.
fn rewrite_md_link<'a>(dest: CowStr<'a>, folder: &Path) -> CowStr<'a> {
    if scheme(&dest).is_some() || dest.starts_with('/') {
        return dest;
    }
    let split = dest.find(['#', '?']).unwrap_or(dest.len());
    let (path, rest) = dest.split_at(split);
    let Some(stem) = path.strip_suffix(".md") else {
        return dest;
    };
    let target = format!("{stem}.html");
    if local_path(&target, folder).is_file() {
        format!("{target}{rest}").into()
    } else {
        dest
    }
}

/// The URL scheme of `dest` (`https` in `https://…`), if it has one.
fn scheme(dest: &str) -> Option<&str> {
    if dest.starts_with("//") {
        return Some("");
    }
    let (scheme, _) = dest.split_once(':')?;
    let mut chars = scheme.chars();
    let valid = chars.next().is_some_and(|c| c.is_ascii_alphabetic())
        && chars.all(|c| c.is_ascii_alphanumeric() || "+-.".contains(c));
    valid.then_some(scheme)
}

/// The file a relative URL path names (query and fragment dropped, `%XX` decoded).
fn local_path(dest: &str, folder: &Path) -> PathBuf {
    let path = &dest[..dest.find(['#', '?']).unwrap_or(dest.len())];
    folder.join(percent_decode(path))
}

fn percent_decode(s: &str) -> String {
    let bytes = s.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        let hex = bytes
            .get(i + 1..i + 3)
            .and_then(|h| std::str::from_utf8(h).ok());
        match hex.and_then(|h| u8::from_str_radix(h, 16).ok()) {
            Some(b) if bytes[i] == b'%' => {
                out.push(b);
                i += 3;
            }
            _ => {
                out.push(bytes[i]);
                i += 1;
            }
        }
    }
    String::from_utf8_lossy(&out).into_owned()
}

/// Escapes text for HTML content and double-quoted attributes.
pub(crate) fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slugs_read_like_the_heading() {
        assert_eq!(
            slug("Results, `study` protocol, stratum `total`"),
            "results-study-protocol-stratum-total"
        );
        assert_eq!(slug("  --  "), "section");
        let mut taken = HashSet::new();
        assert_eq!(unique("a".into(), &mut taken), "a");
        assert_eq!(unique("a".into(), &mut taken), "a-2");
    }

    #[test]
    fn schemes_are_recognised() {
        assert_eq!(scheme("https://x/y.png"), Some("https"));
        assert_eq!(scheme("//cdn/y.png"), Some(""));
        assert_eq!(scheme("data:image/png;base64,AAAA"), Some("data"));
        assert_eq!(scheme("figs/a:b.png"), None);
        assert_eq!(scheme("a.png"), None);
    }

    #[test]
    fn percent_escapes_are_decoded() {
        assert_eq!(percent_decode("a%20b.png"), "a b.png");
        assert_eq!(percent_decode("100%"), "100%");
    }
}
