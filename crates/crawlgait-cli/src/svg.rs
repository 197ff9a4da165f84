//! Side views of crawl poses as SVG: pure string building, no dependency.
//!
//! The drawing is the sagittal (x-z) plane of the world: x to the right is the direction of
//! travel, z is up, the floor is the line z = 0. One millimetre is [`PIXELS_PER_METRE`] / 1000
//! pixels, and a scale bar in millimetres is drawn under the floor.

use std::fmt::Write;

use crawlgait_core::units::rad_to_deg;

/// Drawing scale: pixels per metre (2 px per mm).
pub const PIXELS_PER_METRE: f64 = 2000.0;

/// Names of the five planar links, toe to elbow.
pub const LINK_LABELS: [&str; 5] = ["l1 foot", "l2 tibia", "l3 thigh", "l4 trunk", "l5 humerus"];

/// Names of the six planar points, toe to elbow.
pub const POINT_LABELS: [&str; 6] = ["toe", "ankle", "knee", "hip", "shoulder", "elbow"];

const MARGIN: f64 = 70.0;
const TITLE_HEIGHT: f64 = 30.0;
const CAPTION_HEIGHT: f64 = 80.0;

/// What a side view shows. Every position is world `[x, z]` in metres.
#[derive(Debug, Clone, PartialEq)]
pub struct SideView {
    /// A title line (robot and profile, for example).
    pub title: String,
    /// Toe, ankle, knee, hip, shoulder and elbow.
    pub points: [[f64; 2]; 6],
    /// The far end of the forearm (the wrist), drawn from the elbow.
    pub forearm_end: [f64; 2],
    /// Points touching the floor.
    pub contacts: Vec<[f64; 2]>,
    /// The whole-body centre of mass.
    pub center_of_mass: [f64; 2],
    /// The highest point of the body (m), drawn as a dashed line when given.
    pub highest_point: Option<f64>,
    /// Planar angles theta1..theta5 (rad).
    pub theta: [f64; 5],
    /// Humerus angle below the floor (rad).
    pub alpha: f64,
    /// Horizontal toe-to-elbow distance d_e (m).
    pub elbow_distance: f64,
}

/// Escapes text for an XML text node or attribute.
pub fn escape_xml(text: &str) -> String {
    crawlgait_core::io::escape_markup(text)
}

/// The largest of 10, 20, 50, 100, 200, 500 mm not longer than `max_length` (m); 10 mm at least.
fn scale_bar_length(max_length: f64) -> f64 {
    [0.5, 0.2, 0.1, 0.05, 0.02, 0.01]
        .into_iter()
        .find(|&l| l <= max_length)
        .unwrap_or(0.01)
}

/// Maps world `[x, z]` (m) to SVG pixels.
struct Frame {
    x_min: f64,
    z_max: f64,
}

impl Frame {
    fn x(&self, x: f64) -> f64 {
        MARGIN + (x - self.x_min) * PIXELS_PER_METRE
    }
    fn y(&self, z: f64) -> f64 {
        TITLE_HEIGHT + MARGIN + (self.z_max - z) * PIXELS_PER_METRE
    }
    fn point(&self, p: [f64; 2]) -> (f64, f64) {
        (self.x(p[0]), self.y(p[1]))
    }
}

/// The caption: the planar angles and alpha in degrees, and d_e in millimetres.
pub fn caption(view: &SideView) -> [String; 2] {
    let t = view.theta.map(rad_to_deg);
    [
        format!(
            "theta1 = {:.2} deg, theta2 = {:.2} deg, theta3 = {:.2} deg, theta4 = {:.2} deg, \
             theta5 = {:.2} deg",
            t[0], t[1], t[2], t[3], t[4]
        ),
        format!(
            "alpha = {:.2} deg (humerus below the floor), d_e = {:.1} mm (toe to elbow)",
            rad_to_deg(view.alpha),
            view.elbow_distance * 1000.0
        ),
    ]
}

/// The side view as a standalone SVG document.
pub fn side_view_svg(view: &SideView) -> String {
    let mut xs: Vec<f64> = view.points.iter().map(|p| p[0]).collect();
    let mut zs: Vec<f64> = view.points.iter().map(|p| p[1]).collect();
    for p in view
        .contacts
        .iter()
        .chain([&view.forearm_end, &view.center_of_mass])
    {
        xs.push(p[0]);
        zs.push(p[1]);
    }
    zs.push(0.0);
    zs.extend(view.highest_point);
    let finite = |v: &[f64], f: fn(f64, f64) -> f64, start: f64| {
        v.iter().copied().filter(|x| x.is_finite()).fold(start, f)
    };
    let x_min = finite(&xs, f64::min, f64::INFINITY).min(0.0) - 0.02;
    let x_max = finite(&xs, f64::max, f64::NEG_INFINITY).max(0.0) + 0.02;
    let z_min = finite(&zs, f64::min, 0.0);
    let z_max = finite(&zs, f64::max, 0.0) + 0.01;
    let frame = Frame { x_min, z_max };
    let width = 2.0 * MARGIN + (x_max - x_min) * PIXELS_PER_METRE;
    let floor_y = frame.y(0.0);
    let bottom = frame.y(z_min.min(0.0)) + 50.0;
    let height = bottom + CAPTION_HEIGHT;

    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{width:.0}" height="{height:.0}" viewBox="0 0 {width:.1} {height:.1}" font-family="sans-serif" font-size="13">"#
    );
    let _ = writeln!(
        s,
        r#"<defs><marker id="arrow" viewBox="0 0 10 10" refX="9" refY="5" markerWidth="7" markerHeight="7" orient="auto-start-reverse"><path d="M 0 0 L 10 5 L 0 10 z" fill="black"/></marker></defs>"#
    );
    let _ = writeln!(
        s,
        r#"<rect x="0" y="0" width="{width:.1}" height="{height:.1}" fill="white"/>"#
    );
    let _ = writeln!(
        s,
        r#"<text x="{MARGIN}" y="22" font-size="15" font-weight="bold">{}</text>"#,
        escape_xml(&view.title)
    );

    // Floor with hatching, and the axes.
    let (left, right) = (MARGIN * 0.5, width - MARGIN * 0.5);
    let _ = writeln!(
        s,
        r#"<line x1="{left:.1}" y1="{floor_y:.1}" x2="{right:.1}" y2="{floor_y:.1}" stroke="black" stroke-width="1.5"/>"#
    );
    let mut hatch = String::new();
    let mut x = left;
    while x < right {
        let _ = write!(hatch, "M {:.1} {:.1} l -8 10 ", x + 8.0, floor_y);
        x += 12.0;
    }
    let _ = writeln!(
        s,
        r##"<path d="{hatch}" stroke="#888" stroke-width="1" fill="none"/>"##
    );
    let _ = writeln!(
        s,
        r##"<text x="{:.1}" y="{:.1}" text-anchor="end" fill="#555">floor z = 0</text>"##,
        right,
        floor_y - 6.0
    );
    let (ax, ay) = (MARGIN * 0.5, TITLE_HEIGHT + 25.0);
    let _ = writeln!(
        s,
        r#"<g stroke="black" stroke-width="1.2"><line x1="{ax:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}" marker-end="url(#arrow)"/><line x1="{ax:.1}" y1="{:.1}" x2="{ax:.1}" y2="{ay:.1}" marker-end="url(#arrow)"/></g>"#,
        ay + 40.0,
        ax + 40.0,
        ay + 40.0,
        ay + 40.0
    );
    let _ = writeln!(
        s,
        r#"<text x="{:.1}" y="{:.1}">x (travel)</text><text x="{:.1}" y="{:.1}">z</text>"#,
        ax + 45.0,
        ay + 44.0,
        ax + 5.0,
        ay + 5.0
    );

    // Profile height.
    if let Some(top) = view.highest_point.filter(|z| z.is_finite()) {
        let y = frame.y(top);
        let _ = writeln!(
            s,
            r##"<line x1="{left:.1}" y1="{y:.1}" x2="{right:.1}" y2="{y:.1}" stroke="#c60" stroke-width="1" stroke-dasharray="6 4"/>"##
        );
        let _ = writeln!(
            s,
            r##"<text x="{right:.1}" y="{:.1}" text-anchor="end" fill="#c60">highest point {:.1} mm</text>"##,
            y - 5.0,
            top * 1000.0
        );
    }

    // Forearm, then the five planar links with their labels.
    let (ex, ey) = frame.point(view.points[5]);
    let (wx, wy) = frame.point(view.forearm_end);
    let _ = writeln!(
        s,
        r##"<line x1="{ex:.1}" y1="{ey:.1}" x2="{wx:.1}" y2="{wy:.1}" stroke="#2a7" stroke-width="5" stroke-linecap="round"/>"##
    );
    let _ = writeln!(
        s,
        r##"<text x="{:.1}" y="{:.1}" text-anchor="middle" fill="#2a7">forearm</text>"##,
        0.5 * (ex + wx),
        0.5 * (ey + wy) - 10.0
    );
    for (i, label) in LINK_LABELS.iter().enumerate() {
        let (x1, y1) = frame.point(view.points[i]);
        let (x2, y2) = frame.point(view.points[i + 1]);
        let _ = writeln!(
            s,
            r##"<line x1="{x1:.1}" y1="{y1:.1}" x2="{x2:.1}" y2="{y2:.1}" stroke="#235" stroke-width="4" stroke-linecap="round"/>"##
        );
        let (dx, dy) = (x2 - x1, y2 - y1);
        let length = dx.hypot(dy).max(1e-9);
        // The label sits beside the link's middle, on the side away from the floor.
        let (mut nx, mut ny) = (dy / length, -dx / length);
        if ny > 0.0 {
            (nx, ny) = (-nx, -ny);
        }
        // Beside a steep link the text starts (or ends) at the offset point instead of centring
        // on it, so it does not cross the link.
        let anchor = if nx > 0.5 {
            "start"
        } else if nx < -0.5 {
            "end"
        } else {
            "middle"
        };
        let _ = writeln!(
            s,
            r##"<text x="{:.1}" y="{:.1}" text-anchor="{anchor}" fill="#235" font-weight="bold">{label}</text>"##,
            0.5 * (x1 + x2) + 10.0 * nx,
            0.5 * (y1 + y2) + 14.0 * ny + 4.0
        );
    }
    for (p, name) in view.points.iter().zip(POINT_LABELS) {
        let (x, y) = frame.point(*p);
        let _ = writeln!(
            s,
            r##"<circle cx="{x:.1}" cy="{y:.1}" r="4.5" fill="white" stroke="#235" stroke-width="2"/><text x="{:.1}" y="{:.1}" font-size="11" fill="#666">{name}</text>"##,
            x + 7.0,
            y + 14.0
        );
    }
    for c in &view.contacts {
        let (x, y) = frame.point(*c);
        let _ = writeln!(
            s,
            r##"<circle cx="{x:.1}" cy="{y:.1}" r="3" fill="#d22"/>"##
        );
    }

    // Centre of mass: the quartered-circle symbol, and its projection on the floor.
    let (cx, cy) = frame.point(view.center_of_mass);
    let r = 7.0;
    let _ = writeln!(
        s,
        r##"<line x1="{cx:.1}" y1="{cy:.1}" x2="{cx:.1}" y2="{floor_y:.1}" stroke="#a0a" stroke-width="1" stroke-dasharray="3 3"/>"##
    );
    let _ = writeln!(
        s,
        r##"<g stroke="#a0a" stroke-width="1.5"><circle cx="{cx:.1}" cy="{cy:.1}" r="{r}" fill="white"/><path d="M {cx:.1} {cy:.1} h {r} a {r} {r} 0 0 0 -{r} -{r} z M {cx:.1} {cy:.1} h -{r} a {r} {r} 0 0 0 {r} {r} z" fill="#a0a"/></g>"##
    );
    let _ = writeln!(
        s,
        r##"<text x="{:.1}" y="{:.1}" fill="#a0a">CoM</text>"##,
        cx + 10.0,
        cy - 8.0
    );

    // Scale bar under the floor.
    let bar = scale_bar_length(0.25 * (x_max - x_min));
    let (bx, by) = (MARGIN, bottom - 18.0);
    let bw = bar * PIXELS_PER_METRE;
    let _ = writeln!(
        s,
        r#"<path d="M {bx:.1} {:.1} v 6 h {bw:.1} v -6" stroke="black" stroke-width="1.5" fill="none"/><text x="{:.1}" y="{:.1}">{:.0} mm</text>"#,
        by - 6.0,
        bx + bw + 8.0,
        by + 4.0,
        bar * 1000.0
    );

    // Caption.
    for (k, line) in caption(view).iter().enumerate() {
        let _ = writeln!(
            s,
            r#"<text x="{MARGIN}" y="{:.1}">{}</text>"#,
            bottom + 22.0 + 20.0 * k as f64,
            escape_xml(line)
        );
    }
    s.push_str("</svg>\n");
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn view() -> SideView {
        SideView {
            title: "nao <test> & co".into(),
            points: [
                [0.0, 0.0],
                [0.05, 0.08],
                [0.1, 0.16],
                [0.2, 0.2],
                [0.35, 0.15],
                [0.4, 0.05],
            ],
            forearm_end: [0.46, 0.05],
            contacts: vec![[0.0, 0.0], [0.4, 0.0], [0.46, 0.0]],
            center_of_mass: [0.25, 0.15],
            highest_point: Some(0.23),
            theta: [1.0, -0.5, 0.3, -0.1, -1.2],
            alpha: -1.0,
            elbow_distance: 0.4,
        }
    }

    #[test]
    fn is_one_svg_element_with_every_label() {
        let svg = side_view_svg(&view());
        assert!(svg.starts_with("<svg ") && svg.trim_end().ends_with("</svg>"));
        assert_eq!(svg.matches("<svg").count(), 1);
        for label in LINK_LABELS.iter().chain(POINT_LABELS.iter()) {
            assert!(svg.contains(label), "{label}");
        }
        for text in [
            "CoM",
            "forearm",
            "theta3 = 17.19 deg",
            "alpha = -57.30 deg",
            "mm",
        ] {
            assert!(svg.contains(text), "{text}");
        }
        assert!(svg.contains("nao &lt;test&gt; &amp; co"));
        assert!(!svg.contains("NaN") && !svg.contains("inf"));
    }

    #[test]
    fn the_floor_is_at_z_zero_and_up_is_up() {
        let frame = Frame {
            x_min: -0.02,
            z_max: 0.3,
        };
        assert!(frame.y(0.1) < frame.y(0.0));
        assert!(frame.x(0.1) > frame.x(0.0));
        approx::assert_relative_eq!(
            frame.y(0.0) - frame.y(0.001),
            PIXELS_PER_METRE / 1000.0,
            epsilon = 1e-9
        );
    }

    #[test]
    fn scale_bar_fits() {
        approx::assert_relative_eq!(scale_bar_length(0.12), 0.1);
        approx::assert_relative_eq!(scale_bar_length(0.001), 0.01);
    }
}
