//! The HTML report as a reviewer reads it: the part plot's geometry (arrow lengths,
//! label boxes), the holes table's default order and legend contents, and, in headless
//! Chromium driven through the DevTools protocol, sorting by a click, no console error,
//! no horizontal scrolling at 1280 px, and a print to PDF that holds every hole row, the
//! whole diff and the verdict on page 1.

use crate::common::{bin, read_json, run_ok, sample_copy, SampleJob as Job};
use serde_json::{json, Value};
use std::fs;
use std::path::{Path, PathBuf};

const SAMPLES: [(&str, &str); 2] = [
    ("launch-container", "launch-container.nc"),
    ("fuselage-joint", "fuselage-joint.ngc"),
];

/// A sample's job; its HTML report names the corrected program `out.nc`.
trait Html {
    fn html(&self) -> String;
}

impl Html for Job {
    fn html(&self) -> String {
        crate::common::render(&self.report("out.nc"), "html")
    }
}

/// The opening tags `<name ...>` of an element kind whose text contains `has`.
fn tags<'a>(html: &'a str, name: &str, has: &str) -> Vec<&'a str> {
    let open = format!("<{name} ");
    html.match_indices(&open)
        .map(|(i, _)| &html[i..i + html[i..].find('>').unwrap() + 1])
        .filter(|t| t.contains(has))
        .collect()
}

fn attr(tag: &str, name: &str) -> f64 {
    let key = format!(" {name}=\"");
    let i = tag
        .find(&key)
        .unwrap_or_else(|| panic!("no {name} in {tag}"))
        + key.len();
    tag[i..i + tag[i..].find('"').unwrap()].parse().unwrap()
}

/// The part plot's SVG alone.
fn part_plot(html: &str) -> &str {
    let a = html.find("<svg id=\"part-plot\"").expect("a part plot");
    &html[a..a + html[a..].find("</svg>").unwrap()]
}

#[derive(Clone, Copy, Debug)]
struct Rect {
    x0: f64,
    y0: f64,
    x1: f64,
    y1: f64,
}

impl Rect {
    fn hits(&self, o: &Rect) -> bool {
        self.x0 < o.x1 && o.x0 < self.x1 && self.y0 < o.y1 && o.y0 < self.y1
    }
    /// Sampled along the segment: fine enough for boxes a few px wide.
    fn hits_segment(&self, a: (f64, f64), b: (f64, f64)) -> bool {
        (0..=64).any(|k| {
            let t = k as f64 / 64.0;
            let (x, y) = (a.0 + (b.0 - a.0) * t, a.1 + (b.1 - a.1) * t);
            x > self.x0 && x < self.x1 && y > self.y0 && y < self.y1
        })
    }
}

/// Checks the plot: no arrow longer than 0.8 of the smallest hole spacing (both in px on
/// the drawing), and no label box touching another label, a hole, an arrow or a marker.
/// Label boxes are measured from the text's position, size and length (0.62 em per
/// character, 0.9 em above the baseline and 0.25 below; the browser test measures the
/// real boxes).
fn check_part_plot(name: &str, html: &str) {
    let svg = part_plot(html);
    let holes: Vec<(f64, f64)> = tags(svg, "circle", "r=\"2.5\"")
        .iter()
        .map(|t| (attr(t, "cx"), attr(t, "cy")))
        .collect();
    assert!(!holes.is_empty(), "{name}: no holes drawn");
    let mut spacing = f64::INFINITY;
    for (i, a) in holes.iter().enumerate() {
        for b in &holes[i + 1..] {
            let d = (a.0 - b.0).hypot(a.1 - b.1);
            if d > 1e-6 {
                spacing = spacing.min(d);
            }
        }
    }
    let arrows: Vec<((f64, f64), (f64, f64))> = tags(svg, "line", "class=\"arrow\"")
        .iter()
        .map(|t| {
            (
                (attr(t, "x1"), attr(t, "y1")),
                (attr(t, "x2"), attr(t, "y2")),
            )
        })
        .collect();
    assert!(!arrows.is_empty(), "{name}: no arrows");
    for (a, b) in &arrows {
        let len = (b.0 - a.0).hypot(b.1 - a.1);
        // 0.01 px: the coordinates are written with 2 decimals.
        assert!(
            len <= 0.8 * spacing + 0.02,
            "{name}: an arrow of {len:.2} px against a hole spacing of {spacing:.2} px"
        );
    }
    let labels: Vec<(Rect, String)> = svg
        .match_indices("<text class=\"label\" ")
        .map(|(i, _)| {
            let tag = &svg[i..i + svg[i..].find('>').unwrap() + 1];
            let text = &svg[i + tag.len()..i + svg[i..].find("</text>").unwrap()];
            let (x, y, fs) = (attr(tag, "x"), attr(tag, "y"), attr(tag, "font-size"));
            let w = 0.62 * fs * text.chars().count() as f64;
            (
                Rect {
                    x0: x,
                    y0: y - 0.9 * fs,
                    x1: x + w,
                    y1: y + 0.25 * fs,
                },
                text.to_string(),
            )
        })
        .collect();
    let markers: Vec<Rect> = tags(svg, "rect", "class=\"ref-corner\"")
        .iter()
        .map(|t| Rect {
            x0: attr(t, "x"),
            y0: attr(t, "y"),
            x1: attr(t, "x") + 10.0,
            y1: attr(t, "y") + 10.0,
        })
        .chain(
            tags(svg, "circle", "class=\"ref-check\"")
                .iter()
                .map(|t| Rect {
                    x0: attr(t, "cx") - 6.0,
                    y0: attr(t, "cy") - 6.0,
                    x1: attr(t, "cx") + 6.0,
                    y1: attr(t, "cy") + 6.0,
                }),
        )
        .chain(
            svg.match_indices("class=\"ref-interior\" d=\"M")
                .map(|(i, _)| {
                    let rest = &svg[i + "class=\"ref-interior\" d=\"M".len()..];
                    let mut it = rest.split(['l', ' ']);
                    let x: f64 = it.next().unwrap().parse().unwrap();
                    let y: f64 = it.next().unwrap().parse().unwrap();
                    Rect {
                        x0: x - 6.0,
                        y0: y,
                        x1: x + 6.0,
                        y1: y + 12.0,
                    }
                }),
        )
        .collect();
    let n_refs = markers.len();
    assert!(
        labels.len() == n_refs || html.contains("No room for the label of"),
        "{name}: {} labels for {n_refs} reference holes, and no word on the missing ones",
        labels.len()
    );
    for (i, (b, t)) in labels.iter().enumerate() {
        for (o, u) in &labels[i + 1..] {
            assert!(!b.hits(o), "{name}: labels {t} and {u} overlap");
        }
        for h in &holes {
            let hb = Rect {
                x0: h.0 - 2.5,
                y0: h.1 - 2.5,
                x1: h.0 + 2.5,
                y1: h.1 + 2.5,
            };
            assert!(!b.hits(&hb), "{name}: label {t} covers a hole at {h:?}");
        }
        for (p, q) in &arrows {
            assert!(
                !b.hits_segment(*p, *q),
                "{name}: label {t} crosses an arrow {p:?}→{q:?}"
            );
        }
        for m in &markers {
            assert!(!b.hits(m), "{name}: label {t} covers a marker {m:?}");
        }
    }
}

#[test]
fn part_plot_arrows_stay_within_the_hole_spacing_and_labels_touch_nothing() {
    for (name, program) in SAMPLES {
        let job = Job::new(name, program);
        let html = job.html();
        check_part_plot(name, &html);
        // Ticks: at least 3 labelled ticks per axis, in program units.
        let svg = part_plot(&html);
        assert!(svg.matches("class=\"tick\"").count() >= 6, "{name}");
        assert!(svg.contains(">X (mm)</text>") && svg.contains(">Y (mm)</text>"));
    }
    // Flagged holes get rings, which labels avoid too.
    let mut job = Job::new("launch-container", "launch-container.nc");
    for k in [0, 1, 2, 20, 40] {
        job.corrected.holes[k].flags.push("test flag".into());
    }
    check_part_plot("launch-container, flagged", &job.html());
}

#[test]
fn flagged_holes_come_first_in_the_table_and_the_legend_lists_only_what_is_there() {
    let mut job = Job::new("launch-container", "launch-container.nc");
    job.corrected.holes[7].flags.push("outside".into());
    job.corrected.holes[100].flags.push("outside".into());
    let html = job.html();
    let table = &html[html.find("id=\"holes-table\"").unwrap()..];
    let body = &table[table.find("<tbody>").unwrap()..];
    let firsts: Vec<&str> = body
        .match_indices("<tr")
        .take(3)
        .map(|(i, _)| {
            let cell = &body[i..];
            let a = cell.find("<td>").unwrap() + 4;
            &cell[a..a + cell[a..].find('<').unwrap()]
        })
        .collect();
    assert_eq!(firsts, ["7", "100", "0"]);
    assert!(html.contains("flagged hole</span>"));
    assert!(html.contains("corner reference hole</span>"));
    // The axis-only report has no reference holes: none in the legend or the caption.
    let fj = Job::new("fuselage-joint", "fuselage-joint.ngc").html();
    for absent in [
        "corner reference hole",
        "interior reference hole",
        "check reference hole",
        "flagged hole</span>",
        "reference holes (",
    ] {
        assert!(!fj.contains(absent), "axis-only report shows {absent}");
    }
}

#[test]
fn the_residual_chart_has_both_means_and_the_tolerance_clear_of_the_bars() {
    let html = Job::new("launch-container", "launch-container.nc").html();
    let a = html.find("<svg id=\"workpiece-residuals\"").unwrap();
    let svg = &html[a..a + html[a..].find("</svg>").unwrap()];
    for l in [
        ">interior mean 0.0375 mm<",
        ">check mean 0.0468 mm<",
        ">tolerance 0.1000 mm<",
    ] {
        assert!(svg.contains(l), "no `{l}`");
    }
    // Every line label lies right of every bar.
    let bar_right = tags(svg, "rect", "class=\"bar-")
        .iter()
        .map(|t| attr(t, "x") + attr(t, "width"))
        .fold(0.0, f64::max);
    for t in tags(svg, "text", "class=\"line-label\"") {
        assert!(attr(t, "x") > bar_right, "{t} overlaps the bars");
    }
}

// ---- headless Chromium through the DevTools protocol -----------------------------------

/// An external tool the test needs: missing is a failure, unless
/// `HOLECOMP_SKIP_EXTERNAL=1` says to skip (CI always has it: .ci/test installs it).
fn external(paths: &[&str], what: &str) -> Option<PathBuf> {
    if let Some(p) = paths.iter().map(PathBuf::from).find(|p| p.is_file()) {
        return Some(p);
    }
    if std::env::var("HOLECOMP_SKIP_EXTERNAL").as_deref() == Ok("1") {
        eprintln!("notice: {what} is not installed; skipped (HOLECOMP_SKIP_EXTERNAL=1)");
        return None;
    }
    panic!(
        "{what} is missing: `bash .ci/test` installs it (apt-get install -y chromium poppler-utils), or set HOLECOMP_SKIP_EXTERNAL=1 to skip"
    );
}

/// Chromium with `--remote-debugging-pipe`: requests go to its fd 3, answers and events
/// come from its fd 4, as NUL-terminated JSON.
struct Browser {
    child: std::process::Child,
    to: std::io::PipeWriter,
    from: std::sync::mpsc::Receiver<Value>,
    next: u64,
    events: Vec<Value>,
    _profile: tempfile::TempDir,
}

impl Browser {
    fn launch(bin: &Path) -> Browser {
        use std::io::{BufRead, BufReader};
        use std::os::fd::AsRawFd;
        use std::os::unix::process::CommandExt;
        let profile = tempfile::tempdir().unwrap();
        let (their_in, to) = std::io::pipe().unwrap();
        let (from, their_out) = std::io::pipe().unwrap();
        let (fd_in, fd_out) = (their_in.as_raw_fd(), their_out.as_raw_fd());
        let mut cmd = std::process::Command::new(bin);
        cmd.args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--no-first-run",
            "--disable-extensions",
            "--remote-debugging-pipe",
        ])
        .arg(format!("--user-data-dir={}", profile.path().display()))
        .stdin(std::process::Stdio::null())
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null());
        // SAFETY: only async-signal-safe fcntl/dup2 calls between fork and exec. Both
        // ends are first moved above fd 10, so neither can be overwritten by the other's
        // dup2 when the pipes happened to get fds 3 or 4.
        unsafe {
            cmd.pre_exec(move || {
                let a = libc::fcntl(fd_in, libc::F_DUPFD_CLOEXEC, 10);
                let b = libc::fcntl(fd_out, libc::F_DUPFD_CLOEXEC, 10);
                if a < 0 || b < 0 || libc::dup2(a, 3) < 0 || libc::dup2(b, 4) < 0 {
                    return Err(std::io::Error::last_os_error());
                }
                Ok(())
            });
        }
        let child = cmd.spawn().expect("chromium starts");
        drop(their_in);
        drop(their_out);
        let (tx, rx) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            let mut r = BufReader::new(from);
            let mut buf = Vec::new();
            while r.read_until(0, &mut buf).is_ok_and(|n| n > 0) {
                if buf.last() == Some(&0) {
                    buf.pop();
                }
                if let Ok(v) = serde_json::from_slice::<Value>(&buf) {
                    if tx.send(v).is_err() {
                        return;
                    }
                }
                buf.clear();
            }
        });
        Browser {
            child,
            to,
            from: rx,
            next: 1,
            events: Vec::new(),
            _profile: profile,
        }
    }

    fn recv(&mut self) -> Value {
        self.from
            .recv_timeout(std::time::Duration::from_secs(60))
            .expect("chromium answers within 60 s")
    }

    /// Sends a command (on a target's session when given) and waits for its answer;
    /// events that arrive meanwhile are kept.
    fn call(&mut self, session: Option<&str>, method: &str, params: Value) -> Value {
        use std::io::Write;
        let id = self.next;
        self.next += 1;
        let mut msg = json!({"id": id, "method": method, "params": params});
        if let Some(s) = session {
            msg["sessionId"] = json!(s);
        }
        let mut bytes = serde_json::to_vec(&msg).unwrap();
        bytes.push(0);
        self.to.write_all(&bytes).unwrap();
        loop {
            let v = self.recv();
            if v["id"] == json!(id) {
                assert!(v.get("error").is_none(), "{method}: {v}");
                return v["result"].clone();
            }
            self.events.push(v);
        }
    }

    fn wait_event(&mut self, method: &str) {
        if self.events.iter().any(|e| e["method"] == method) {
            return;
        }
        loop {
            let v = self.recv();
            let done = v["method"] == method;
            self.events.push(v);
            if done {
                return;
            }
        }
    }

    /// Evaluates a JavaScript expression that returns a JSON string; the parsed value.
    fn eval(&mut self, session: &str, expr: &str) -> Value {
        let r = self.call(
            Some(session),
            "Runtime.evaluate",
            json!({"expression": expr, "returnByValue": true}),
        );
        assert!(r.get("exceptionDetails").is_none(), "{expr}: {r}");
        serde_json::from_str(r["result"]["value"].as_str().unwrap_or("null")).unwrap()
    }

    /// Every console error, uncaught exception and error log entry so far.
    fn errors(&self) -> Vec<String> {
        self.events
            .iter()
            .filter(|e| {
                e["method"] == "Runtime.exceptionThrown"
                    || (e["method"] == "Runtime.consoleAPICalled"
                        && (e["params"]["type"] == "error" || e["params"]["type"] == "warning"))
                    || (e["method"] == "Log.entryAdded" && e["params"]["entry"]["level"] == "error")
            })
            .map(|e| e.to_string())
            .collect()
    }
}

impl Drop for Browser {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn base64_decode(s: &str) -> Vec<u8> {
    let val = |c: u8| match c {
        b'A'..=b'Z' => c - b'A',
        b'a'..=b'z' => c - b'a' + 26,
        b'0'..=b'9' => c - b'0' + 52,
        b'+' => 62,
        b'/' => 63,
        _ => panic!("not base64: {c}"),
    };
    let bytes: Vec<u8> = s.bytes().filter(|&c| c != b'=' && c != b'\n').collect();
    let mut out = Vec::with_capacity(bytes.len() * 3 / 4);
    for chunk in bytes.chunks(4) {
        let v: Vec<u32> = chunk.iter().map(|&c| val(c) as u32).collect();
        let n = v.iter().fold(0u32, |a, &x| (a << 6) | x) << (6 * (4 - v.len()));
        let b = n.to_be_bytes();
        out.extend_from_slice(&b[1..v.len()]);
    }
    out
}

#[test]
fn base64_decodes() {
    assert_eq!(base64_decode("aGVsbG8gd29ybGQ="), b"hello world");
    assert_eq!(base64_decode("YQ=="), b"a");
    assert_eq!(base64_decode("YWI="), b"ab");
}

const TABLE_STATE: &str = r##"(() => {
  const t = document.getElementById("holes-table");
  const heads = Array.from(t.tHead.rows[0].cells);
  const at = (name) => heads.findIndex((h) => h.textContent.trim() === name);
  const rows = Array.from(t.tBodies[0].rows);
  const right = (name) => heads[at(name)].getBoundingClientRect().right;
  return JSON.stringify({
    index: rows.map((r) => r.cells[at("#")].textContent),
    magnitude: rows.map((r) => parseFloat(r.cells[at("|Δ|")].textContent)),
    wrapScroll: t.parentElement.scrollWidth,
    wrapClient: t.parentElement.clientWidth,
    docScroll: document.documentElement.scrollWidth,
    viewport: document.documentElement.clientWidth,
    magnitudeRight: right("|Δ|"),
    flagsRight: right("flags"),
    script: document.documentElement.getAttribute("data-report-script"),
  });
})()"##;

const HEADER_CENTRE: &str = r##"(() => {
  const th = Array.from(document.querySelectorAll("#holes-table th")).find((h) => h.textContent.trim() === "|Δ|");
  th.scrollIntoView({block: "center"});
  const r = th.getBoundingClientRect();
  return JSON.stringify({x: r.left + r.width / 2, y: r.top + r.height / 2});
})()"##;

const LABEL_BOXES: &str = r##"(() => {
  const svg = document.getElementById("part-plot");
  const box = (e) => { const b = e.getBBox(); return [b.x, b.y, b.x + b.width, b.y + b.height]; };
  return JSON.stringify({
    labels: Array.from(svg.querySelectorAll("text.label")).map((e) => ({text: e.textContent, box: box(e)})),
    obstacles: Array.from(svg.querySelectorAll("#holes circle, .ref-corner, .ref-interior, .ref-check")).map(box),
    arrows: Array.from(svg.querySelectorAll("line.arrow")).map((e) => [+e.getAttribute("x1"), +e.getAttribute("y1"), +e.getAttribute("x2"), +e.getAttribute("y2")]),
  });
})()"##;

#[test]
fn html_report_in_headless_chromium_sorts_prints_and_logs_no_error() {
    let Some(chromium) = external(
        &["/usr/bin/chromium", "/usr/bin/chromium-browser"],
        "chromium",
    ) else {
        return;
    };
    let Some(pdftotext) = external(&["/usr/bin/pdftotext"], "pdftotext (poppler-utils)") else {
        return;
    };
    let mut browser = Browser::launch(&chromium);
    for (name, program) in SAMPLES {
        let dir = sample_copy(name);
        run_ok(bin().current_dir(dir.path()).args([
            "correct", program, "--report", "r.html", "--report", "r.json",
        ]));
        let page = dir.path().join("r.html");
        let report: Value = read_json(dir.path().join("r.json"));
        let target = browser.call(None, "Target.createTarget", json!({"url": "about:blank"}));
        let attached = browser.call(
            None,
            "Target.attachToTarget",
            json!({"targetId": target["targetId"], "flatten": true}),
        );
        let s = attached["sessionId"].as_str().unwrap().to_string();
        let s = s.as_str();
        for m in ["Runtime.enable", "Log.enable", "Page.enable"] {
            browser.call(Some(s), m, json!({}));
        }
        browser.call(
            Some(s),
            "Emulation.setDeviceMetricsOverride",
            json!({"width": 1280, "height": 900, "deviceScaleFactor": 1, "mobile": false}),
        );
        browser.events.clear();
        browser.call(
            Some(s),
            "Page.navigate",
            json!({"url": format!("file://{}", page.display())}),
        );
        browser.wait_event("Page.loadEventFired");

        // At 1280 px the table needs no horizontal scrolling; |Δ| and flags are visible.
        let st = browser.eval(s, TABLE_STATE);
        assert_eq!(st["script"], "ok", "{name}: the script did not finish");
        assert!(
            st["wrapScroll"].as_f64() <= st["wrapClient"].as_f64(),
            "{name}: the holes table scrolls sideways: {st}"
        );
        assert!(
            st["docScroll"].as_f64() <= st["viewport"].as_f64(),
            "{name}: the page scrolls sideways: {st}"
        );
        for k in ["magnitudeRight", "flagsRight"] {
            assert!(
                st[k].as_f64().unwrap() <= st["viewport"].as_f64().unwrap(),
                "{name}: {k} is off screen: {st}"
            );
        }
        let holes = report["holes"].as_array().unwrap();
        assert_eq!(st["index"].as_array().unwrap().len(), holes.len());

        // A real click on the |Δ| header sorts ascending, a second descending.
        for (round, ascending) in [(1, true), (2, false)] {
            let at = browser.eval(s, HEADER_CENTRE);
            for kind in ["mousePressed", "mouseReleased"] {
                browser.call(
                    Some(s),
                    "Input.dispatchMouseEvent",
                    json!({"type": kind, "x": at["x"], "y": at["y"], "button": "left", "clickCount": 1}),
                );
            }
            let st = browser.eval(s, TABLE_STATE);
            let m: Vec<f64> = st["magnitude"]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_f64().unwrap())
                .collect();
            let mut want = m.clone();
            want.sort_by(|a, b| {
                if ascending {
                    a.total_cmp(b)
                } else {
                    b.total_cmp(a)
                }
            });
            assert_eq!(m, want, "{name}: click {round} did not sort by |Δ|");
            let mut by_json: Vec<(f64, String)> = holes
                .iter()
                .map(|h| (h["magnitude"].as_f64().unwrap(), h["index"].to_string()))
                .collect();
            by_json.sort_by(|a, b| {
                let d = a.0.total_cmp(&b.0);
                if ascending {
                    d
                } else {
                    d.reverse()
                }
            });
            let got: Vec<String> = st["index"]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_str().unwrap().to_string())
                .collect();
            // Equal magnitudes may come in either order; the smallest and largest agree.
            assert_eq!(got.len(), by_json.len());
            assert_eq!(
                m.first().copied(),
                by_json.first().map(|b| (b.0 * 1e4).round() / 1e4),
                "{name}"
            );
        }

        // The label boxes as laid out by the browser touch nothing.
        let lb = browser.eval(s, LABEL_BOXES);
        let rect = |v: &Value| {
            let a: Vec<f64> = v
                .as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect();
            Rect {
                x0: a[0],
                y0: a[1],
                x1: a[2],
                y1: a[3],
            }
        };
        let labels: Vec<(Rect, String)> = lb["labels"]
            .as_array()
            .unwrap()
            .iter()
            .map(|l| (rect(&l["box"]), l["text"].as_str().unwrap().to_string()))
            .collect();
        let obstacles: Vec<Rect> = lb["obstacles"]
            .as_array()
            .unwrap()
            .iter()
            .map(rect)
            .collect();
        for (i, (b, t)) in labels.iter().enumerate() {
            for (o, u) in &labels[i + 1..] {
                assert!(
                    !b.hits(o),
                    "{name}: labels {t} and {u} overlap in the browser"
                );
            }
            for o in &obstacles {
                assert!(!b.hits(o), "{name}: label {t} covers {o:?} in the browser");
            }
            for a in lb["arrows"].as_array().unwrap() {
                let a: Vec<f64> = a
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|x| x.as_f64().unwrap())
                    .collect();
                assert!(
                    !b.hits_segment((a[0], a[1]), (a[2], a[3])),
                    "{name}: label {t} crosses an arrow in the browser"
                );
            }
        }

        // Printed: every hole row, the whole diff, the verdict on page 1.
        let pdf = browser.call(
            Some(s),
            "Page.printToPDF",
            json!({"printBackground": true, "preferCSSPageSize": true}),
        );
        let pdf_path = dir.path().join("r.pdf");
        fs::write(&pdf_path, base64_decode(pdf["data"].as_str().unwrap())).unwrap();
        let text = |first: Option<u32>| {
            let mut cmd = std::process::Command::new(&pdftotext);
            cmd.arg("-layout");
            if let Some(p) = first {
                cmd.args(["-f", &p.to_string(), "-l", &p.to_string()]);
            }
            let out = cmd
                .arg(&pdf_path)
                .arg("-")
                .output()
                .expect("pdftotext runs");
            assert!(
                out.status.success(),
                "{}",
                String::from_utf8_lossy(&out.stderr)
            );
            String::from_utf8_lossy(&out.stdout).into_owned()
        };
        let page1 = text(Some(1));
        assert!(
            page1.contains(&format!(
                "Verdict: {}",
                report["verdict"]["level"].as_str().unwrap()
            )) || page1.contains(&format!(
                "Verdict: {}",
                report["verdict"]["level"].as_str().unwrap().to_uppercase()
            )),
            "{name}: no verdict on page 1:\n{page1}"
        );
        // Sections start on a new page: page 1 is the verdict and the summary.
        assert!(page1.contains("Summary"), "{name}: no summary on page 1");
        assert!(
            !page1.contains("Part: holes and their corrections"),
            "{name}: the part plot shares page 1 (no page break before sections)"
        );
        let all = text(None);
        assert!(
            all.matches('\u{c}').count() >= 4,
            "{name}: fewer pages than sections"
        );
        let rows: std::collections::HashSet<(String, String, String)> = all
            .lines()
            .filter_map(|l| {
                let w: Vec<&str> = l.split_whitespace().collect();
                (w.len() >= 4).then(|| (w[0].to_string(), w[1].to_string(), w[2].to_string()))
            })
            .collect();
        for h in holes {
            let key = (
                h["index"].to_string(),
                h["line"].to_string(),
                h["cycle"].as_str().unwrap().to_string(),
            );
            assert!(
                rows.contains(&key),
                "{name}: hole row {key:?} is not in the PDF"
            );
        }
        let diff = holecomp_diff_lines(dir.path(), program);
        let flat: String = all.split_whitespace().collect();
        for line in &diff {
            let want: String = line.split_whitespace().collect();
            assert!(
                flat.contains(&want),
                "{name}: diff line `{line}` is not in the PDF"
            );
        }
        let errors = browser.errors();
        assert!(
            errors.is_empty(),
            "{name}: console errors:\n{}",
            errors.join("\n")
        );
        browser.call(
            None,
            "Target.closeTarget",
            json!({"targetId": target["targetId"]}),
        );
    }
}

/// The lines of the program's diff, as `correct --report X.diff` writes it.
fn holecomp_diff_lines(dir: &Path, program: &str) -> Vec<String> {
    run_ok(bin().current_dir(dir).args([
        "correct",
        program,
        "-o",
        "again.out",
        "--report",
        "r.diff",
    ]));
    fs::read_to_string(dir.join("r.diff"))
        .unwrap()
        .lines()
        .filter(|l| !l.starts_with("---") && !l.starts_with("+++") && !l.trim().is_empty())
        .map(|l| l.to_string())
        .collect()
}
