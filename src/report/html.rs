//! HTML pieces: escaping, tables, inlined SVG.

use crate::table::Table;
use std::fmt::Write as _;

/// `text` with `& < > "` escaped.
pub fn escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// An HTML table of `header` and `rows` (cells escaped); `marks[i]` is a
/// CSS class for row `i` (empty: none).
pub fn html_table(header: &[String], rows: &[Vec<String>], marks: &[String]) -> String {
    let mut s = String::from("<div class=\"scroll\"><table>\n<thead><tr>");
    for h in header {
        let _ = write!(s, "<th>{}</th>", escape(h));
    }
    s.push_str("</tr></thead>\n<tbody>\n");
    for (i, row) in rows.iter().enumerate() {
        match marks.get(i).filter(|m| !m.is_empty()) {
            Some(m) => {
                let _ = write!(s, "<tr class=\"{}\">", escape(m));
            }
            None => s.push_str("<tr>"),
        }
        for c in row {
            let num = crate::table::parse_cell(c).is_finite();
            if num {
                let _ = write!(s, "<td class=\"num\">{}</td>", escape(c));
            } else {
                let _ = write!(s, "<td>{}</td>", escape(c));
            }
        }
        s.push_str("</tr>\n");
    }
    s.push_str("</tbody></table></div>\n");
    s
}

/// The first `limit` rows of a table as HTML, with a note if cut.
pub fn table_html(t: &Table, limit: usize, marks: &[String]) -> String {
    let rows: Vec<Vec<String>> = t.cells.iter().take(limit).cloned().collect();
    let mut s = html_table(&t.header, &rows, marks);
    if t.len() > limit {
        let _ = writeln!(s, "<p class=\"note\">first {limit} of {} rows</p>", t.len());
    }
    s
}

/// An SVG document made fit to inline in HTML: the XML declaration,
/// doctype and comments removed.
pub fn inline_svg(svg: &str) -> String {
    let mut s = svg.trim();
    loop {
        if let Some(rest) = s.strip_prefix("<?") {
            s = rest.split_once("?>").map_or("", |(_, r)| r).trim_start();
        } else if let Some(rest) = s.strip_prefix("<!--") {
            s = rest.split_once("-->").map_or("", |(_, r)| r).trim_start();
        } else if s.starts_with("<!DOCTYPE") || s.starts_with("<!doctype") {
            s = s.split_once('>').map_or("", |(_, r)| r).trim_start();
        } else {
            break;
        }
    }
    s.to_string()
}

/// The page's style sheet.
pub const STYLE: &str = "
body { font-family: system-ui, sans-serif; margin: 0 auto; max-width: 1600px; padding: 1em 2em; color: #222; }
h1 { margin-bottom: 0.2em; } h2 { border-bottom: 1px solid #ccc; padding-bottom: 0.2em; margin-top: 1.6em; }
table { border-collapse: collapse; font-size: 0.85em; }
th, td { border: 1px solid #ddd; padding: 0.2em 0.5em; } th { background: #f3f3f3; position: sticky; top: 0; }
td.num { text-align: right; font-variant-numeric: tabular-nums; }
tr.knee td { background: #fff3c4; } tr.best td { background: #e6f2ff; }
.scroll { overflow: auto; max-height: 32em; }
.warnings li { margin: 0.3em 0; } .warn { color: #8a4b00; }
.ok { color: #1a6e1a; } .note { color: #555; font-size: 0.9em; }
figure { margin: 1em 0; overflow-x: auto; } figcaption { font-weight: bold; margin-bottom: 0.3em; }
pre { background: #f7f7f7; padding: 0.8em; overflow: auto; font-size: 0.85em; }
dl.summary { display: grid; grid-template-columns: max-content auto; gap: 0.2em 1em; }
dl.summary dt { font-weight: bold; }
";
