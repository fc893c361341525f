//! Escaping text for XML and HTML (element content and attribute values alike): the one escape
//! used by the VTK writers, the SVG charts and the HTML report.

/// `&`, `<`, `>`, `"` and `'` as character references (HTML Living Standard §13.1.2.4; the same
/// references are valid XML).
pub fn escape(text: &str) -> String {
    let mut s = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => s.push_str("&amp;"),
            '<' => s.push_str("&lt;"),
            '>' => s.push_str("&gt;"),
            '"' => s.push_str("&quot;"),
            '\'' => s.push_str("&#39;"),
            _ => s.push(c),
        }
    }
    s
}
