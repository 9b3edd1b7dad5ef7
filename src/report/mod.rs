//! Reports: SVG plots, the paper reproduction and design reviews.

pub mod orbits;
pub mod output_file;
pub mod paper;
pub mod plot;
pub mod recommendation;
pub mod review;

/// User text (a design name) made safe for one line of Markdown: line breaks
/// and control characters become spaces, HTML and Markdown markup
/// characters are escaped, and the text is cut to 200 characters.
pub fn md_text(text: &str) -> String {
    let mut out = String::new();
    for (i, c) in text.chars().enumerate() {
        if i == 200 {
            out.push_str("...");
            break;
        }
        match c {
            c if c.is_control() => out.push(' '),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '&' => out.push_str("&amp;"),
            '\\' | '`' | '*' | '_' | '[' | ']' | '#' | '|' | '!' => {
                out.push('\\');
                out.push(c);
            }
            c => out.push(c),
        }
    }
    out
}

/// The input torque as the report states it, N m: the value, and where it
/// came from when the design gave the power (`input_power_kw`) instead.
pub fn torque_text(design: &crate::input::Design, torque_nm: f64) -> String {
    match (design.operating.input_power_kw, design.operating.speed_rpm) {
        (Some(kw), Some([_, hi])) => {
            format!("{torque_nm:.2} N m (from P = {kw} kW at the top speed, {hi} rpm)")
        }
        _ => format!("{torque_nm} N m"),
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn md_text_neutralises_markup() {
        let t = super::md_text("EV\n# <img src=x onerror=alert(1)> | a_b");
        assert!(!t.contains('\n') && !t.contains('<') && !t.contains("\n#"));
        assert_eq!(t, "EV \\# &lt;img src=x onerror=alert(1)&gt; \\| a\\_b");
        assert_eq!(super::md_text(&"x".repeat(500)).len(), 203);
        assert_eq!(
            super::md_text("Spur reducer, 2 stages, 120 N m"),
            "Spur reducer, 2 stages, 120 N m"
        );
    }
}
