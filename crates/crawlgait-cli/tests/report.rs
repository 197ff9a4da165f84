//! `crawlgait report` and the report `crawlgait run` writes: the page is self-contained, it
//! renders in a real browser (headless Chromium) without a JavaScript error or a network
//! request, its animation moves, and bad run folders are refused without a half report.
//!
//! The browser tests need `chromium` (or `CRAWLGAIT_CHROMIUM=PATH`): without it they pass and
//! say on standard error that they were skipped, unless `CI` is set, where they fail.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::sync::OnceLock;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Duration;

const BIN: &str = env!("CARGO_BIN_EXE_crawlgait");

/// A temporary folder, removed at the end.
struct TempDir(PathBuf);

impl TempDir {
    /// A new folder: unique within the process (the tests run in parallel) and across runs.
    fn new(name: &str) -> Self {
        static COUNT: AtomicUsize = AtomicUsize::new(0);
        let n = COUNT.fetch_add(1, Ordering::Relaxed);
        let dir = std::env::temp_dir().join(format!(
            "crawlgait-report-{name}-{}-{n}",
            std::process::id()
        ));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        TempDir(dir)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn crawlgait(args: &[&str]) -> Output {
    Command::new(BIN)
        .args(args)
        .stdin(Stdio::null())
        .output()
        .unwrap_or_else(|e| panic!("could not run {BIN}: {e}"))
}

/// One run folder shared by the tests of this file (a short optimization: the report, not the
/// gait, is under test).
fn run_folder() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        // In the target's scratch folder, replaced by the next test run, so that it can be
        // looked at after a failure.
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("report-run");
        let _ = std::fs::remove_dir_all(&dir);
        let out = crawlgait(&[
            "run",
            "--max-evaluations",
            "3000",
            "--sim-cycles",
            "1",
            "--sim-friction",
            "0.7",
            "--out",
            dir.to_str().unwrap(),
        ]);
        assert!(
            out.status.success(),
            "crawlgait run failed: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        dir
    })
}

fn report_text() -> String {
    std::fs::read_to_string(run_folder().join("report.html")).expect("run writes report.html")
}

#[test]
fn run_writes_a_self_contained_report() {
    let html = report_text();
    // Everything inline: no file, script, style or image is fetched, and the policy forbids it.
    assert!(html.contains(
        "<meta http-equiv=\"Content-Security-Policy\" content=\"default-src 'none'; \
         script-src 'unsafe-inline'; style-src 'unsafe-inline'\">"
    ));
    for needle in [
        "src=\"http",
        "src='http",
        "href=\"http",
        "url(http",
        "<link",
        "@import",
        "src=\"//",
    ] {
        assert!(!html.contains(needle), "the report refers to {needle}");
    }
    // Every section, and the links of the failed checks into the animation.
    for id in [
        "summary",
        "animation",
        "gait",
        "joints",
        "stability",
        "torso",
    ] {
        assert!(
            html.contains(&format!("<section id=\"{id}\">")),
            "no section {id}"
        );
    }
    assert!(html.contains("href=\"settings.toml\""));
    // The run searched its elbow distance: the search's curves are drawn.
    for id in ["plot-elbow-0", "plot-elbow-1"] {
        assert!(html.contains(&format!("id=\"{id}\"")), "no {id}");
    }
    // The run's physics check reaches the report: simulated torques beside the quasi-static.
    assert!(html.contains("and simulated over the last simulated cycle, from sim.json"));
    let checks: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run_folder().join("checks.json")).unwrap())
            .unwrap();
    for v in checks["violations"].as_array().unwrap() {
        let t = v["time_s"].as_f64().unwrap();
        assert!(
            html.contains(&format!("href=\"#t={t:.3}\"")),
            "no link to the failure at {t} s"
        );
    }
}

#[test]
fn report_rewrites_the_same_page() {
    let tmp = TempDir::new("again");
    let out = tmp.0.join("again.html");
    let o = crawlgait(&[
        "report",
        "--run",
        run_folder().to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let again = std::fs::read_to_string(&out).unwrap();
    // The same page but for the settings link, which points back into the run folder.
    let first = report_text().replace("href=\"settings.toml\"", "");
    let settings = std::fs::canonicalize(run_folder())
        .unwrap()
        .join("settings.toml");
    let again = again.replace(&format!("href=\"file://{}\"", settings.display()), "");
    assert_eq!(
        first, again,
        "the report is not a function of the run folder"
    );
}

#[test]
fn no_report_skips_it() {
    let tmp = TempDir::new("no-report");
    let dir = tmp.0.join("run");
    let o = crawlgait(&[
        "run",
        "--max-evaluations",
        "200",
        "--no-report",
        "--no-simulate",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(dir.join("checks.json").exists());
    assert!(!dir.join("report.html").exists());
}

/// A copy of the run folder, without its report, in `tmp`.
fn copy_of_the_run(tmp: &TempDir) -> PathBuf {
    let dir = tmp.0.join("run");
    std::fs::create_dir_all(&dir).unwrap();
    for entry in std::fs::read_dir(run_folder()).unwrap() {
        let entry = entry.unwrap();
        if entry.file_name() != "report.html" {
            std::fs::copy(entry.path(), dir.join(entry.file_name())).unwrap();
        }
    }
    dir
}

#[test]
fn a_sim_json_is_drawn_against_the_prediction() {
    let tmp = TempDir::new("sim");
    let dir = copy_of_the_run(&tmp);
    // The fields the simulator writes that the report reads (crawlgait-sim's SimFile).
    let sim = r#"{"format": "crawlgait-simulation", "version": 1, "passed": true, "runs": [
        {"cycles": 2, "cycle_duration_s": 1.0, "settings": {"friction": 0.8},
         "summary": {"mean_speed_m_s": 0.0395, "fell": false}, "passed": true,
         "root_path": {"time_s": [0, 1, 2], "x_m": [0, 0.03, 0.07], "y_m": [0, 0, 0.001],
                       "heading_rad": [0, 0, 0.01]},
         "last_cycle": {"time_s": [1.0, 1.5, 2.0], "joints": ["LKneePitch"],
                        "torque_nm": [[0.5], [0.7], [0.4]]}}]}"#;
    std::fs::write(dir.join("sim.json"), sim).unwrap();
    let o = crawlgait(&["report", "--run", dir.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let html = std::fs::read_to_string(dir.join("report.html")).unwrap();
    assert!(html.contains("39.5 mm/s (friction 0.8, every condition holds) (sim.json)"));
    assert!(!html.contains("not simulated"));
    // The torso path and the knee's torque have their simulated lines.
    assert!(html.matches("simulated, friction 0.8").count() >= 4);
}

/// Copies the run folder, lets `spoil` change it, and checks that `report` refuses it with
/// exit code 2 and a message with every needle, and writes nothing.
fn refused(spoil: impl FnOnce(&Path), needles: &[&str]) {
    let tmp = TempDir::new("bad");
    let dir = copy_of_the_run(&tmp);
    spoil(&dir);
    let o = crawlgait(&["report", "--run", dir.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    for needle in needles {
        assert!(stderr.contains(needle), "{needle:?} not in: {stderr}");
    }
    assert!(!dir.join("report.html").exists(), "a report was written");
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains("report"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

#[test]
fn a_missing_file_is_named() {
    refused(
        |d| std::fs::remove_file(d.join("gait.json")).unwrap(),
        &["gait.json"],
    );
    refused(
        |d| std::fs::remove_file(d.join("settings.toml")).unwrap(),
        &["settings.toml"],
    );
    refused(
        |d| std::fs::remove_file(d.join("torque-table.bin")).unwrap(),
        &["torque-table.bin"],
    );
}

#[test]
fn a_corrupt_file_is_named_with_what_is_wrong() {
    refused(
        |d| std::fs::write(d.join("checks.json"), "{\"violations\": [").unwrap(),
        &["checks.json", "not JSON"],
    );
    refused(
        |d| std::fs::write(d.join("gait.json"), "{\"torque_model\": 3}").unwrap(),
        &["gait.json", "torque_model"],
    );
    refused(
        |d| std::fs::write(d.join("sim.json"), "[1, 2").unwrap(),
        &["sim.json", "not JSON"],
    );
    refused(
        |d| std::fs::write(d.join("torque-table.bin"), b"CGTT garbage").unwrap(),
        &["torque-table.bin"],
    );
    refused(
        |d| {
            let p = d.join("settings.toml");
            let text = std::fs::read_to_string(&p).unwrap();
            std::fs::write(&p, text.replace("rate_hz = 50.0", "rate_hz = 25.0")).unwrap();
        },
        &["checks.json", "frames_checked", "not of one run"],
    );
}

#[test]
fn a_long_command_draws_no_progress_bar_when_stderr_is_not_a_terminal() {
    let tmp = TempDir::new("quiet");
    let out = tmp.0.join("t.csv");
    let o = crawlgait(&[
        "table",
        "--theta3",
        "0:10:5",
        "--theta4",
        "0:10:5",
        "--alpha",
        "-60:-50:5",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success());
    assert!(
        o.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(crawlgait(&["--quiet", "robot"]).status.success());
}

// ---- the browser ----

/// The browser, or `None` (with a note) where the browser tests are skipped.
fn chromium() -> Option<PathBuf> {
    let named = std::env::var_os("CRAWLGAIT_CHROMIUM").map(PathBuf::from);
    let found = named.or_else(|| {
        let path = std::env::var_os("PATH")?;
        std::env::split_paths(&path)
            .flat_map(|d| ["chromium", "chromium-browser"].map(|n| d.join(n)))
            .find(|p| p.is_file())
    });
    if found.is_none() {
        assert!(
            std::env::var_os("CI").is_none(),
            "CI is set but chromium is not installed: the browser test is mandatory in CI \
             (.ci/run installs it)"
        );
        // Written to the real stderr, past the test harness's capture, so that it shows.
        let _ = writeln!(
            std::io::stderr(),
            "note: the browser test was skipped: chromium not found (apt-get install chromium)"
        );
    }
    found
}

/// Runs headless Chromium on `url` with `args`; returns stdout and the page's console lines.
fn headless(browser: &Path, args: &[&str], url: &str) -> (Vec<u8>, Vec<String>) {
    let profile = TempDir::new("profile");
    let child = Command::new(browser)
        .args([
            "--headless=new",
            "--no-sandbox",
            "--disable-gpu",
            "--no-first-run",
        ])
        .args([
            "--disable-background-networking",
            "--enable-logging=stderr",
            "--v=0",
        ])
        .arg(format!("--user-data-dir={}", profile.0.display()))
        .args(args)
        .arg(url)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("chromium starts");
    // Read the output while it runs (a page's DOM fills a pipe), and give up after 120 s.
    let pid = child.id();
    let (send, receive) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let _ = send.send(child.wait_with_output());
    });
    let out = match receive.recv_timeout(Duration::from_secs(120)) {
        Ok(out) => out.expect("chromium's output"),
        Err(_) => {
            let _ = Command::new("kill").arg("-9").arg(pid.to_string()).status();
            panic!("chromium did not finish in 120 s on {url}");
        }
    };
    let console = String::from_utf8_lossy(&out.stderr)
        .lines()
        .filter(|l| l.contains(":CONSOLE"))
        .map(str::to_string)
        .collect();
    (out.stdout, console)
}

fn file_url(path: &Path) -> String {
    format!("file://{}", std::fs::canonicalize(path).unwrap().display())
}

/// The DOM after the page's script ran, and every console line: a JavaScript error, a request
/// the page's policy blocked and every message of the page's own self-check are console lines.
fn dom_and_console(browser: &Path, url: &str) -> (String, Vec<String>) {
    let (dom, console) = headless(browser, &["--dump-dom"], url);
    (String::from_utf8_lossy(&dom).into_owned(), console)
}

fn attribute<'a>(dom: &'a str, name: &str) -> Option<&'a str> {
    let body = &dom[dom.find("<body")?..];
    let body = &body[..body.find('>')?];
    let start = body.find(&format!("{name}=\""))? + name.len() + 2;
    Some(&body[start..start + body[start..].find('"')?])
}

#[test]
fn the_browser_check_catches_a_script_error_and_a_request() {
    let Some(browser) = chromium() else { return };
    let tmp = TempDir::new("broken");
    let page = tmp.0.join("broken.html");
    // The report's policy, an image from the network and a script error.
    std::fs::write(
        &page,
        format!(
            "<!DOCTYPE html><html><head><meta http-equiv=\"Content-Security-Policy\" \
             content=\"{}\"></head><body><img src=\"http://crawlgait.invalid/x.png\">\
             <script>undefinedFunction();</script></body></html>",
            crawlgait_report_policy()
        ),
    )
    .unwrap();
    let (_, console) = dom_and_console(&browser, &file_url(&page));
    assert!(
        console
            .iter()
            .any(|l| l.contains("Uncaught ReferenceError")),
        "{console:?}"
    );
    assert!(
        console
            .iter()
            .any(|l| l.contains("crawlgait.invalid") && l.contains("Content Security Policy")),
        "{console:?}"
    );
}

/// The report's policy as the page states it.
fn crawlgait_report_policy() -> String {
    let html = report_text();
    let start = html.find("Content-Security-Policy\" content=\"").unwrap() + 34;
    html[start..start + html[start..].find('"').unwrap()].to_string()
}

fn decode(png_bytes: &[u8]) -> (u32, u32, Vec<u8>) {
    let decoder = png::Decoder::new(std::io::Cursor::new(png_bytes));
    let mut reader = decoder.read_info().expect("a PNG");
    let mut buf = vec![0; reader.output_buffer_size().expect("a PNG size")];
    let info = reader.next_frame(&mut buf).expect("a PNG frame");
    buf.truncate(info.buffer_size());
    // As RGB, whether the screenshot has an alpha channel or not.
    let step = match info.color_type {
        png::ColorType::Rgb => 3,
        png::ColorType::Rgba => 4,
        other => panic!("a screenshot in {other:?}"),
    };
    let rgb = buf.chunks(step).flat_map(|p| [p[0], p[1], p[2]]).collect();
    (info.width, info.height, rgb)
}

fn screenshot(browser: &Path, url: &str, dir: &Path, name: &str) -> (u32, u32, Vec<u8>) {
    let file = dir.join(name);
    let (_, console) = headless(
        browser,
        &[
            &format!("--screenshot={}", file.display()),
            "--window-size=1200,900",
            "--hide-scrollbars",
        ],
        url,
    );
    assert!(console.is_empty(), "console of {url}: {console:?}");
    decode(&std::fs::read(&file).expect("chromium wrote the screenshot"))
}

#[test]
fn the_report_renders_in_chromium_and_its_robot_moves() {
    let Some(browser) = chromium() else { return };
    let url = file_url(&run_folder().join("report.html"));
    let (dom, console) = dom_and_console(&browser, &url);
    assert!(console.is_empty(), "the page logged: {console:#?}");
    assert_eq!(
        attribute(&dom, "data-ready"),
        Some("yes"),
        "the script did not finish"
    );
    assert_eq!(attribute(&dom, "data-error"), None);
    assert_eq!(
        attribute(&dom, "data-empty-plots"),
        Some(""),
        "plots without content"
    );
    let plots: usize = attribute(&dom, "data-plots").unwrap().parse().unwrap();
    // 3 gait, convergence, 4 torque maps, 26 joints x 3 less the mimic's torque, stability,
    // 3 torso.
    assert!(plots >= 80, "{plots} plots");
    assert!(
        attribute(&dom, "data-frames")
            .unwrap()
            .parse::<usize>()
            .unwrap()
            > 10
    );

    let tmp = TempDir::new("shots");
    // The whole page is drawn (not blank).
    let (_, _, page) = screenshot(&browser, &url, &tmp.0, "page.png");
    let inked = page
        .chunks(3)
        .filter(|p| p[0] < 200 || p[1] < 200 || p[2] < 200)
        .count();
    assert!(inked > 10_000, "{inked} dark pixels on the page");
    // The animation alone at two times: the robot moved, so the drawings differ, and not just
    // in the clock's text above them.
    let (w, h, a) = screenshot(
        &browser,
        &format!("{url}#view=animation&t=0.30"),
        &tmp.0,
        "a.png",
    );
    let (w2, h2, b) = screenshot(
        &browser,
        &format!("{url}#view=animation&t=1.20"),
        &tmp.0,
        "b.png",
    );
    assert_eq!((w, h), (w2, h2));
    let differing: Vec<u32> = a
        .chunks(3)
        .zip(b.chunks(3))
        .enumerate()
        .filter(|(_, (p, q))| p != q)
        .map(|(i, _)| i as u32 / w)
        .collect();
    // The canvases start below the controls (about 140 px down at this width).
    let in_drawings = differing.iter().filter(|&&row| row > 160).count();
    assert!(
        in_drawings > 2_000,
        "{in_drawings} pixels differ in the drawings"
    );
    // The same time twice gives the same picture: the difference is the motion.
    let (_, _, a2) = screenshot(
        &browser,
        &format!("{url}#view=animation&t=0.30"),
        &tmp.0,
        "a2.png",
    );
    assert!(a == a2, "two screenshots of one time differ");
}
