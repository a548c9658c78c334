//! The page shell around a rendered body: inline CSS, the page-health script (first in
//! `<head>`, so it sees every error) and the table-sorting script. Nothing is loaded from
//! anywhere else.

use crate::markdown::escape;

/// Counts script errors and failed resource loads from the start, and after `load` writes the
/// page's health on `<body>` as `data-*` attributes for the browser check.
const HEALTH_SCRIPT: &str = r#"<script>
(function () {
  var errors = 0;
  // Capture: resource load errors (a broken <img>) do not bubble, but do pass window.
  window.addEventListener('error', function () {
    errors++;
    if (document.body && document.body.dataset.ready) document.body.dataset.errors = errors;
  }, true);
  window.addEventListener('unhandledrejection', function () { errors++; });
  // Chromium's log prints console messages at INFO whatever their level: tag the errors.
  var consoleError = console.error;
  console.error = function () {
    consoleError.apply(console, ['console.error:'].concat(Array.prototype.slice.call(arguments)));
  };
  window.addEventListener('load', function () {
    var data = document.body.dataset, images = Array.prototype.slice.call(document.images);
    data.tables = document.getElementsByTagName('table').length;
    data.images = images.length;
    data.imagesLoaded = images.filter(function (i) { return i.complete && i.naturalWidth > 0; }).length;
    data.errors = errors;
    data.ready = '1';
  });
})();
</script>"#;

/// Click a header cell to sort its table by that column; click again to reverse. A column
/// sorts by number when every filled cell starts with one (`12.3 [10.1, 14.2]`, `3 of 3`,
/// `-1.2`), else as text; empty and `–` cells go last either way.
const SORT_SCRIPT: &str = r#"<script>
(function () {
  var NUMBER = /^[<>~≈]?\s*([-+−]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][-+]?\d+)?)/;
  var MISSING = /^(|–|—|-|n\/a)$/i;
  function key(cell) {
    var text = cell ? cell.textContent.trim() : '';
    if (MISSING.test(text)) return null;
    var m = text.match(NUMBER);
    return { text: text, number: m ? parseFloat(m[1].replace('−', '-')) : NaN };
  }
  function sort(table, header, column) {
    var ascending = header.getAttribute('aria-sort') !== 'ascending';
    var body = table.tBodies[0];
    if (!body) return;
    var rows = Array.prototype.map.call(body.rows, function (row, i) {
      return { row: row, i: i, key: key(row.cells[column]) };
    });
    var numeric = rows.every(function (r) { return r.key === null || !isNaN(r.key.number); });
    rows.sort(function (a, b) {
      if (a.key === null || b.key === null) {
        return a.key === b.key ? a.i - b.i : (a.key === null ? 1 : -1);
      }
      var order = numeric ? a.key.number - b.key.number
        : a.key.text.localeCompare(b.key.text, undefined, { numeric: true });
      return (ascending ? order : -order) || a.i - b.i;
    });
    rows.forEach(function (r) { body.appendChild(r.row); });
    Array.prototype.forEach.call(header.parentNode.cells, function (h) { h.removeAttribute('aria-sort'); });
    header.setAttribute('aria-sort', ascending ? 'ascending' : 'descending');
  }
  Array.prototype.forEach.call(document.querySelectorAll('table'), function (table) {
    if (!table.tHead || !table.tHead.rows.length) return;
    Array.prototype.forEach.call(table.tHead.rows[0].cells, function (header, column) {
      header.tabIndex = 0;
      header.title = 'Sort by this column';
      header.addEventListener('click', function () { sort(table, header, column); });
      header.addEventListener('keydown', function (e) {
        if (e.key === 'Enter' || e.key === ' ') { e.preventDefault(); sort(table, header, column); }
      });
    });
  });
})();
</script>"#;

const STYLE: &str = r#"<style>
:root { color-scheme: light; }
body { margin: 0 auto; max-width: 80rem; padding: 1.5rem 2rem 4rem; color: #1d2126; background: #fff;
  font: 16px/1.55 system-ui, -apple-system, "Segoe UI", Roboto, "DejaVu Sans", sans-serif; }
h1 { font-size: 1.8rem; line-height: 1.25; margin: 0.5rem 0 1rem; }
h2 { font-size: 1.35rem; margin: 2.2rem 0 0.8rem; padding-bottom: 0.25rem; border-bottom: 1px solid #d8dde3; }
h3 { font-size: 1.1rem; margin: 1.6rem 0 0.6rem; }
a { color: #0b5cad; }
code { font: 0.9em/1.4 ui-monospace, "DejaVu Sans Mono", monospace; background: #f1f3f5; padding: 0.1em 0.3em; border-radius: 3px; }
pre { background: #f1f3f5; padding: 0.8rem 1rem; overflow-x: auto; border-radius: 4px; }
pre code { background: none; padding: 0; }
img { max-width: 100%; height: auto; }
.toc { background: #f7f8fa; border: 1px solid #d8dde3; border-radius: 4px; padding: 0.6rem 1.2rem; margin: 1rem 0 1.5rem; }
.toc-title { font-weight: 600; margin: 0 0 0.3rem; }
.toc ul { margin: 0; padding-left: 1.2rem; }
/* Cells stay on one line (report cells are short, e.g. `12.34 [10.1, 14.2]`); wide tables scroll. */
.table-wrap { overflow-x: auto; margin: 1rem 0; }
table { border-collapse: collapse; font-size: 0.9rem; font-variant-numeric: tabular-nums; }
th, td { border: 1px solid #c9d0d8; padding: 0.3rem 0.6rem; text-align: left; vertical-align: top; white-space: nowrap; }
thead th { background: #e9edf1; cursor: pointer; user-select: none; }
thead th:hover { background: #dde3ea; }
thead th[aria-sort=ascending]::after { content: " \25B2"; font-size: 0.75em; }
thead th[aria-sort=descending]::after { content: " \25BC"; font-size: 0.75em; }
tbody tr:nth-child(even) { background: #f6f8fa; }
tbody tr:hover { background: #eef4fb; }
</style>"#;

/// The whole page: `title` as plain text, `body` as rendered HTML.
pub(crate) fn page(title: &str, body: &str) -> String {
    format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n{HEALTH_SCRIPT}\n\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
         <title>{}</title>\n{STYLE}\n</head>\n<body>\n{body}{SORT_SCRIPT}\n</body>\n</html>\n",
        escape(title)
    )
}
