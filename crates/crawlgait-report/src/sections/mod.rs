//! The report's sections, each an HTML fragment: the summary, the closed-chain gait and how it
//! was found, the joints over the cycle, the body's motion, and the simulation.

pub mod gait;
pub mod joints;
pub mod motion;
pub mod summary;

/// Escapes text for HTML text and attribute values.
pub fn escape(text: &str) -> String {
    crawlgait_core::io::escape_markup(text)
}

/// A plot in its figure, with an id the page's self-check and the tests find it by.
pub fn figure(id: &str, svg: &str, caption: &str) -> String {
    format!(
        "<figure class=\"plot\" id=\"plot-{id}\">{svg}<figcaption>{}</figcaption></figure>\n",
        escape(caption)
    )
}

/// The `#t=...` link that shows the animation at time `t` (s).
pub fn time_link(t: f64, text: &str) -> String {
    format!("<a href=\"#t={t:.3}\">{}</a>", escape(text))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escape_covers_markup_and_quotes() {
        assert_eq!(
            escape("<a href=\"x\">&'</a>"),
            "&lt;a href=&quot;x&quot;&gt;&amp;&#39;&lt;/a&gt;"
        );
    }
}
