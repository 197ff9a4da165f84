//! The page: the sections, the animation's canvas and data, the style and the script, in one
//! HTML file. Its Content-Security-Policy forbids every fetch (`default-src 'none'`) and allows
//! only the inline style and script, so the page cannot reach the network even by mistake.

use crate::input::ReportInput;
use crate::sections::{escape, gait, joints, motion, summary};
use crate::series::frame_series;
use crate::{Result, animation};

/// The page's Content-Security-Policy.
pub const CONTENT_SECURITY_POLICY: &str =
    "default-src 'none'; script-src 'unsafe-inline'; style-src 'unsafe-inline'";

const STYLE: &str = include_str!("assets/report.css");
const SCRIPT: &str = include_str!("assets/report.js");

fn animation_section(input: &ReportInput) -> String {
    format!(
        "<section id=\"animation\"><h2>The crawl</h2>\n<p>{} cycles of the exported motion one \
         after another, drawn from the robot's collision shapes. Red: the contacts that carry \
         the robot in the frame; the floor is z = 0.</p>\n<div class=\"controls\"><button \
         id=\"play\" type=\"button\">Play</button><input id=\"time\" type=\"range\" min=\"0\" \
         value=\"0\" aria-label=\"time\"><span id=\"clock\"></span><span id=\"segment\"></span></div>\n\
         <canvas id=\"side\" width=\"1100\" height=\"330\"></canvas>\n<canvas id=\"top\" \
         width=\"1100\" height=\"380\"></canvas>\n</section>\n",
        input.cycles_shown
    )
}

/// The whole report page.
pub fn render(input: &ReportInput) -> Result<String> {
    let robot = &input.model.robot;
    let series = frame_series(robot, &input.cycle.frames)?;
    let data =
        animation::animation_json(robot, input.cycle, input.cycles_shown)?.replace("</", "<\\/");
    let title = format!("crawlgait report: {}", input.run_name);
    let mut page = format!(
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n<meta \
         http-equiv=\"Content-Security-Policy\" content=\"{CONTENT_SECURITY_POLICY}\">\n<meta \
         name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n<title>{}</title>\n\
         <style>\n{STYLE}</style>\n</head>\n<body>\n<header><h1>{}</h1>\n<nav><a \
         href=\"#summary\">summary</a><a href=\"#animation\">crawl</a><a href=\"#gait\">gait</a>\
         <a href=\"#joints\">joints</a><a href=\"#stability\">stability</a><a \
         href=\"#torso\">torso path</a></nav></header>\n",
        escape(&title),
        escape(&title)
    );
    page += &summary::summary(input);
    page += &animation_section(input);
    page += &gait::closed_chain(input)?;
    page += &joints::joints(input, &series)?;
    page += &motion::stability(&series)?;
    page += &motion::torso_path(input)?;
    page += &format!(
        "<script type=\"application/json\" id=\"animation-data\">{data}</script>\n<script>\n{SCRIPT}</script>\n</body></html>\n"
    );
    Ok(page)
}
