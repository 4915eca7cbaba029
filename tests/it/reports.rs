//! The reports: snapshots of every format on both samples, determinism, the JSON
//! against its schema (`schemas/report.schema.json`, checked by the `jsonschema` crate), the HTML's escaping and
//! self-containment, `--print-diff` and `--color`, and the HTML in headless Chromium.

use crate::common::{
    bin, read_json, render, root, run_ok, sample_copy, snapshot_settings, SampleJob as Job,
};
use approx::abs_diff_eq;
use holecomp::correct::{correct, Models};
use holecomp::report::Report;
use serde_json::Value;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

/// Every shipped sample: (folder name, program file name).
fn sample_list() -> Vec<(String, String)> {
    crate::common::samples()
        .into_iter()
        .map(|p| {
            let file = p.path.file_name().unwrap().to_string_lossy().into_owned();
            (p.name, file)
        })
        .collect()
}

#[test]
fn every_format_on_every_sample_is_snapshotted_and_deterministic() {
    for (name, program) in &sample_list() {
        let a = Job::new(name, program);
        let b = Job::new(name, program);
        for ext in ["diff", "md", "json", "csv", "html"] {
            let text = a.render(ext);
            assert_eq!(text, b.render(ext), "{name}.{ext}: not deterministic");
            assert!(
                !text.contains(&*root().to_string_lossy()),
                "{name}.{ext}: absolute path"
            );
            // The diff's snapshot is the one the correction test also checks.
            let snap = match ext {
                "diff" => format!("diff__{name}"),
                _ => format!("report__{name}.{ext}"),
            };
            snapshot_settings().bind(|| insta::assert_snapshot!(snap, text));
        }
    }
}

#[test]
fn csv_and_tables_agree_with_the_json() {
    for (name, program) in &sample_list() {
        let job = Job::new(name, program);
        let v: Value = serde_json::from_str(&job.render("json")).unwrap();
        let csv = job.render("csv");
        let html = job.render("html");
        let holes = v["holes"].as_array().unwrap();
        assert_eq!(csv.lines().count(), holes.len() + 1, "{name}");
        let table = &html[html.find("id=\"holes-table\"").unwrap()..];
        let table = &table[..table.find("</table>").unwrap()];
        assert_eq!(table.matches("<tr").count(), holes.len() + 1, "{name}");
        for (h, row) in holes.iter().zip(csv.lines().skip(1)) {
            let cells: Vec<&str> = row.split(',').collect();
            let x: f64 = cells[8].parse().unwrap();
            let m: f64 = cells[21].parse().unwrap();
            let (want_x, want_m) = (h["corrected"]["x"].as_f64(), h["magnitude"].as_f64());
            assert!(
                abs_diff_eq!(x, want_x.unwrap(), epsilon = 1e-4),
                "{name}: {row}"
            );
            assert!(
                abs_diff_eq!(m, want_m.unwrap(), epsilon = 1e-4),
                "{name}: {row}"
            );
        }
    }
}

/// A report path in no known format is a `ReportError` naming the file and the formats.
#[test]
fn an_unknown_report_format_is_an_error_naming_the_file() {
    use holecomp::report::{diff::Color, ReportError};
    let job = Job::new("launch-container", "launch-container.nc");
    let report = job.report("-");
    for (path, ext) in [("r.txt", "txt"), ("R.TXT", "txt"), ("report", "")] {
        let e = report
            .render_for(Path::new(path), Color::Never)
            .unwrap_err();
        assert!(
            matches!(&e, ReportError::UnknownFormat { ext: x, .. } if x == ext),
            "{e:?}"
        );
        assert_eq!(
            e.to_string(),
            format!("{path}: unknown report format `.{ext}`: use .diff (or .patch), .md, .html, .json or .csv")
        );
    }
    assert!(report.render_for(Path::new("R.HTM"), Color::Never).is_ok());
}

/// The CSV report quotes a field only where it must (a comma, a quote, a CR or an LF),
/// doubling its quotes, and a CSV reader gets every field back as it was.
#[test]
fn csv_quotes_only_the_fields_that_need_it() {
    let mut job = Job::new("launch-container", "launch-container.nc");
    let flags = ["a, b", "say \"x\"", "cr\rhere", "lf\nhere", "plain", ""];
    for (h, f) in job.corrected.holes.iter_mut().zip(flags) {
        h.flags = if f.is_empty() {
            Vec::new()
        } else {
            vec![f.into()]
        };
    }
    let text = job.render("csv");
    for quoted in [
        ",\"a, b\",",
        ",\"say \"\"x\"\"\",",
        ",\"cr\rhere\",",
        ",\"lf\nhere\",",
        ",plain,",
    ] {
        assert!(text.contains(quoted), "no {quoted:?} in\n{text}");
    }
    let mut rd = csv::Reader::from_reader(text.as_bytes());
    let col = rd
        .headers()
        .unwrap()
        .iter()
        .position(|c| c == "flags")
        .unwrap();
    let rows: Vec<csv::StringRecord> = rd.records().map(Result::unwrap).collect();
    assert_eq!(rows.len(), job.corrected.holes.len());
    for (row, f) in rows.iter().zip(flags) {
        assert_eq!(&row[col], f);
    }
}

// ---- JSON Schema ------------------------------------------------------------------------

fn schema() -> Value {
    let text = fs::read_to_string(root().join("schemas/report.schema.json")).unwrap();
    serde_json::from_str(&text).expect("the schema is JSON")
}

/// Every way `v` breaks the report's schema (draft 2020-12, by the `jsonschema` crate),
/// each as `instance path: message`.
fn errors_of(v: &Value) -> Vec<String> {
    let s = schema();
    let validator = jsonschema::draft202012::new(&s)
        .unwrap_or_else(|e| panic!("schemas/report.schema.json is no valid schema: {e}"));
    validator
        .iter_errors(v)
        .map(|e| format!("{}: {e}", e.instance_path))
        .collect()
}

/// The schema is a valid draft 2020-12 schema, and every key of every (sub)schema is a
/// keyword of that draft: a validator ignores an unknown key, so a misspelt `requried`
/// would silently check nothing.
#[test]
fn the_schema_is_a_valid_draft_2020_12_schema() {
    let s = schema();
    if let Err(e) = jsonschema::draft202012::meta::validate(&s) {
        panic!("schemas/report.schema.json breaks the 2020-12 meta-schema: {e}");
    }
    let mut unknown = Vec::new();
    unknown_keywords(&s, "$", &mut unknown);
    assert!(unknown.is_empty(), "not 2020-12 keywords: {unknown:?}");
}

/// Every key of the schema `s` (at `at`) and of its subschemas that draft 2020-12 does
/// not define.
fn unknown_keywords(s: &Value, at: &str, out: &mut Vec<String>) {
    const KEYWORDS: &[&str] = &[
        "$schema",
        "$id",
        "$ref",
        "$defs",
        "$comment",
        "$anchor",
        "$dynamicRef",
        "$dynamicAnchor",
        "$vocabulary",
        "title",
        "description",
        "default",
        "examples",
        "deprecated",
        "readOnly",
        "writeOnly",
        "type",
        "enum",
        "const",
        "multipleOf",
        "maximum",
        "exclusiveMaximum",
        "minimum",
        "exclusiveMinimum",
        "maxLength",
        "minLength",
        "pattern",
        "format",
        "maxItems",
        "minItems",
        "uniqueItems",
        "maxContains",
        "minContains",
        "maxProperties",
        "minProperties",
        "required",
        "dependentRequired",
        "properties",
        "patternProperties",
        "additionalProperties",
        "propertyNames",
        "items",
        "prefixItems",
        "contains",
        "unevaluatedItems",
        "unevaluatedProperties",
        "allOf",
        "anyOf",
        "oneOf",
        "not",
        "if",
        "then",
        "else",
        "dependentSchemas",
        "contentEncoding",
        "contentMediaType",
        "contentSchema",
    ];
    let Some(obj) = s.as_object() else {
        return;
    };
    for (k, sub) in obj {
        let here = format!("{at}/{k}");
        if !KEYWORDS.contains(&k.as_str()) {
            out.push(here.clone());
        }
        match k.as_str() {
            "$defs" | "properties" | "patternProperties" | "dependentSchemas" => {
                for (name, s) in sub.as_object().into_iter().flatten() {
                    unknown_keywords(s, &format!("{here}/{name}"), out);
                }
            }
            "allOf" | "anyOf" | "oneOf" | "prefixItems" => {
                for (i, s) in sub.as_array().into_iter().flatten().enumerate() {
                    unknown_keywords(s, &format!("{here}/{i}"), out);
                }
            }
            "items"
            | "additionalProperties"
            | "propertyNames"
            | "contains"
            | "not"
            | "if"
            | "then"
            | "else"
            | "unevaluatedItems"
            | "unevaluatedProperties"
            | "contentSchema" => unknown_keywords(sub, &here, out),
            _ => {}
        }
    }
}

#[test]
fn json_reports_of_every_sample_validate_against_the_schema() {
    let s = schema();
    assert_eq!(
        s["properties"]["schema_version"]["const"],
        holecomp::report::json::SCHEMA_VERSION,
        "bump the schema with SCHEMA_VERSION"
    );
    assert_eq!(s["$schema"], "https://json-schema.org/draft/2020-12/schema");
    let (mut checked, mut no_model, mut samples) = (0, 0, 0);
    for p in crate::common::samples() {
        samples += 1;
        let rel = p.rel.clone();
        let path = PathBuf::from(&rel);
        let side = holecomp::sidecar::load(&path.with_extension("holecomp.toml")).unwrap();
        let models = Models::fit(&side).unwrap();
        let d = p.dialect();
        let src = p.src();
        let c = match correct(&src, &d, &side, &models, false) {
            Ok(c) => c,
            // A sample whose sidecar enables no model is refused (it has no report).
            Err(holecomp::correct::Refusal::NoModel(_)) => {
                no_model += 1;
                continue;
            }
            Err(e) => panic!("{rel}: {e}"),
        };
        let r = Report {
            program: rel.clone(),
            output: "-".into(),
            dialect: d.name.clone(),
            source: &src,
            sidecar: &side,
            models: &models,
            corrected: &c,
        };
        let v: Value = serde_json::from_str(&render(&r, "json")).unwrap();
        let e = errors_of(&v);
        assert!(e.is_empty(), "{rel}:\n{}", e.join("\n"));
        checked += 1;
    }
    assert_eq!(checked + no_model, samples);
    assert!(checked >= 2, "only {checked} samples checked");
}

#[test]
fn the_schema_rejects_what_it_should() {
    let job = Job::new("launch-container", "launch-container.nc");
    let good: Value = serde_json::from_str(&job.render("json")).unwrap();
    assert!(errors_of(&good).is_empty());
    let bad = |f: &dyn Fn(&mut Value)| {
        let mut v = good.clone();
        f(&mut v);
        assert!(
            !errors_of(&v).is_empty(),
            "accepted: {}",
            &v.to_string()[..200]
        );
    };
    bad(&|v| v["schema_version"] = 1.into());
    bad(&|v| v["holes"][0]["units"] = "furlong".into());
    bad(&|v| {
        v["holes"][0].as_object_mut().unwrap().remove("magnitude");
    });
    bad(&|v| v["holes"][3]["ds"] = serde_json::json!([1.0, 2.0]));
    bad(&|v| v["summary"]["extra"] = 1.into());
    bad(&|v| v["models"]["workpiece"]["gravity"]["chosen"] = "guess".into());
    bad(&|v| v["units"]["models"] = Value::Null);
    bad(&|v| v["program"]["sha256"] = "abc".into());
    let fj = Job::new("fuselage-joint", "fuselage-joint.ngc");
    let mut v: Value = serde_json::from_str(&fj.render("json")).unwrap();
    assert!(errors_of(&v).is_empty());
    v["models"]["axis"]["components"][0]["order"] = 7.into();
    assert!(!errors_of(&v).is_empty());
}

// ---- HTML ------------------------------------------------------------------------------

#[test]
fn html_escapes_every_text_and_needs_no_network() {
    let mut job = Job::new("launch-container", "launch-container.nc");
    job.corrected
        .warnings
        .push(holecomp::syntax::Diagnostic::warning(
            0..1,
            "a <script>alert('x')</script> & \"quoted\" warning",
        ));
    job.corrected.holes[5].flags.push("outside <b>".into());
    let mut r = job.report(&job.default_output());
    r.program = "samples/<img src=x onerror=alert(1)>&.nc".into();
    let html = render(&r, "html");
    assert!(!html.contains("<img"), "unescaped program path");
    assert!(html.contains("samples/&lt;img src=x onerror=alert(1)&gt;&amp;.nc"));
    assert!(!html.contains("<script>alert"), "unescaped warning");
    assert!(html.contains(
        "a &lt;script&gt;alert(&#39;x&#39;)&lt;/script&gt; &amp; &quot;quoted&quot; warning"
    ));
    assert!(html.contains("outside &lt;b&gt;"));
    assert!(!html.contains("outside <b>"));
    // One <script>, inline; nothing loaded from anywhere.
    assert_eq!(html.matches("<script").count(), 1);
    for bad in [
        "<script src",
        "<link",
        "@import",
        "@font-face",
        "<img",
        "<iframe",
        "https://",
        "href=\"http",
    ] {
        assert!(!html.contains(bad), "the report contains {bad}");
    }
    for u in html.match_indices("http://") {
        assert!(
            html[u.0..].starts_with("http://www.w3.org/2000/svg"),
            "a URL other than the SVG namespace: {}",
            &html[u.0..u.0 + 60]
        );
    }
    for u in html.match_indices("url(") {
        assert!(
            html[u.0..].starts_with("url(#"),
            "a url() other than a fragment"
        );
    }
    // The flagged hole is highlighted in the plot and the table.
    assert!(html.contains("class=\"flagged\""));
    assert!(html.contains("<tr class=\"flag\">"));
    assert!(html.contains("exaggerated ×"));
}

/// `html` (of `name`) has every section, with `model` the fit section of its model.
fn assert_sections(html: &str, name: &str, model: &str) {
    for id in [
        "summary",
        "part",
        model,
        "holes-section",
        "diff",
        "fit-details",
    ] {
        assert!(
            html.contains(&format!("<section id=\"{id}\">")),
            "{name}: {id}"
        );
    }
}

#[test]
fn html_has_every_section() {
    let lc = Job::new("launch-container", "launch-container.nc").render("html");
    assert_sections(&lc, "launch-container", "workpiece-fit");
    assert!(lc.contains("id=\"workpiece-residuals\""));
    assert!(!lc.contains("id=\"axis-heatmap\""));
    // Every reference hole by role.
    assert_eq!(lc.matches("class=\"ref-corner\"").count(), 4);
    assert_eq!(lc.matches("class=\"ref-interior\"").count(), 10);
    assert_eq!(lc.matches("class=\"ref-check\"").count(), 4);
    let fj = Job::new("fuselage-joint", "fuselage-joint.ngc").render("html");
    assert_sections(&fj, "fuselage-joint", "axis-fit");
    assert!(fj.contains("id=\"axis-heatmap\""));
    assert!(fj.contains("id=\"axis-residuals\""));
    // 180 tracker points, one point each on the residual map.
    assert_eq!(fj.matches("class=\"res-pt\"").count(), 180);
}

fn chromium() -> Option<PathBuf> {
    for p in ["/usr/bin/chromium", "/usr/bin/chromium-browser"] {
        if Path::new(p).is_file() {
            return Some(PathBuf::from(p));
        }
    }
    None
}

fn run_chromium(bin: &Path, dir: &Path, extra: &[String], page: &Path) -> std::process::Output {
    let profile = tempfile::tempdir_in(dir).unwrap();
    let mut cmd = Command::new(bin);
    cmd.args([
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--enable-logging=stderr",
        "--v=0",
    ])
    .arg(format!("--user-data-dir={}", profile.path().display()))
    .args(extra)
    .arg(format!("file://{}", page.display()));
    cmd.output().expect("chromium runs")
}

#[test]
fn html_renders_in_headless_chromium_without_console_errors() {
    let Some(bin) = chromium() else {
        crate::common::external_tool_missing(
            "chromium",
            "run apt-get install -y chromium (.ci/test does)",
        );
        return;
    };
    let keep = std::env::var_os("HOLECOMP_KEEP_SCREENSHOTS").map(PathBuf::from);
    for (name, program) in &sample_list() {
        let dir = tempfile::tempdir().unwrap();
        let page = dir.path().join(format!("{name}.html"));
        fs::write(&page, Job::new(name, program).render("html")).unwrap();
        let shot = dir.path().join("shot.png");
        let out = run_chromium(
            &bin,
            dir.path(),
            &[
                format!("--screenshot={}", shot.display()),
                "--window-size=1280,2000".into(),
            ],
            &page,
        );
        let stderr = String::from_utf8_lossy(&out.stderr);
        let png = fs::read(&shot).unwrap_or_default();
        assert!(
            png.starts_with(b"\x89PNG\r\n\x1a\n") && png.len() > 10_000,
            "{name}: no screenshot written\n{stderr}"
        );
        let console: Vec<&str> = stderr
            .lines()
            .filter(|l| l.contains("Uncaught") || l.contains("CONSOLE") || l.contains("console"))
            .collect();
        assert!(
            console.is_empty(),
            "{name}: console messages:\n{}",
            console.join("\n")
        );
        // The script ran to its end: it marks the document.
        let out = run_chromium(&bin, dir.path(), &["--dump-dom".into()], &page);
        let dom = String::from_utf8_lossy(&out.stdout);
        assert!(
            dom.contains("data-report-script=\"ok\""),
            "{name}: the report's script did not finish\n{}",
            String::from_utf8_lossy(&out.stderr)
        );
        if let Some(k) = &keep {
            fs::create_dir_all(k).unwrap();
            fs::copy(&shot, k.join(format!("{name}.png"))).unwrap();
        }
    }
}

// ---- CLI: --print-diff and --color -----------------------------------------------------

#[test]
fn print_diff_follows_color_and_report_files_are_never_coloured() {
    let dir = sample_copy("fuselage-joint");
    let run = |color: &str| {
        let out = run_ok(
            bin()
                .current_dir(dir.path())
                .args([
                    "correct",
                    "fuselage-joint.ngc",
                    "-q",
                    "--print-diff",
                    "--color",
                    color,
                ])
                .args(["--report", "f.diff", "--report", "f.html"]),
        );
        String::from_utf8(out.stdout).unwrap()
    };
    let never = run("never");
    let auto = run("auto"); // standard output is a pipe here
    let always = run("always");
    let file = fs::read_to_string(dir.path().join("f.diff")).unwrap();
    assert!(never.starts_with("--- a/fuselage-joint.ngc\n+++ b/fuselage-joint.corrected.ngc\n@@ "));
    assert_eq!(never, file, "the printed diff is the report's");
    assert_eq!(auto, never, "auto on a pipe is plain");
    assert!(!file.contains('\x1b'));
    assert!(always.contains("\x1b[32m+"));
    assert!(always.contains("\x1b[31m-"));
    let html = fs::read_to_string(dir.path().join("f.html")).unwrap();
    assert!(!html.contains('\x1b'));
    // Both the program and the diff on standard output: refused, nothing written.
    let out = bin()
        .current_dir(dir.path())
        .args(["correct", "fuselage-joint.ngc", "-o", "-", "--print-diff"])
        .output()
        .unwrap();
    // A usage error: exit status 2.
    assert_eq!(out.status.code(), Some(2));
    assert!(out.stdout.is_empty());
    assert!(String::from_utf8_lossy(&out.stderr).contains("--print-diff"));
}

#[test]
fn batch_accepts_html_reports() {
    let dir = sample_copy("fuselage-joint");
    let out_dir = dir.path().join("out");
    run_ok(
        bin()
            .current_dir(dir.path())
            .args([
                "batch",
                "fuselage-joint.ngc",
                "--report-ext",
                "html",
                "--out-dir",
            ])
            .arg(&out_dir),
    );
    let html = fs::read_to_string(out_dir.join("fuselage-joint.html")).unwrap();
    assert!(html.starts_with("<!DOCTYPE html>"));
}

/// Whether an external program runs; when it does not, the test fails with how to
/// install it, unless `HOLECOMP_SKIP_EXTERNAL=1` says to skip it.
fn external_tool(name: &str, install: &str) -> bool {
    let found = Command::new(name)
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    if !found {
        assert!(
            std::env::var("HOLECOMP_SKIP_EXTERNAL").as_deref() == Ok("1"),
            "`{name}` is not installed: {install}, or set HOLECOMP_SKIP_EXTERNAL=1 to skip this test"
        );
        eprintln!("notice: {name} not installed, skipped (HOLECOMP_SKIP_EXTERNAL=1)");
    }
    found
}

/// The `.diff` report applies: `patch -p1` (to the program, by its old name) and
/// `git apply` (which takes the new name: the original is copied there first) turn the
/// original into the corrected program byte for byte, for LF, CR-LF, CR-only and mixed
/// line ends and for a program without a final line end. A CR-only program is one line
/// to both tools (they split at `\n` only), so its diff replaces that one line.
#[test]
fn diff_report_applies_with_patch_and_git_for_every_line_end() {
    if !external_tool("patch", "apt-get install patch")
        || !external_tool("git", "apt-get install git")
    {
        return;
    }
    let dir = sample_copy("launch-container");
    let d = dir.path();
    let crlf = fs::read(d.join("launch-container.nc")).unwrap();
    assert!(crlf.windows(2).any(|w| w == b"\r\n"), "the sample is CR-LF");
    let lf: Vec<u8> = String::from_utf8(crlf.clone())
        .unwrap()
        .replace("\r\n", "\n")
        .into_bytes();
    let lines: Vec<&[u8]> = lf.split(|&b| b == b'\n').collect();
    let mut mixed = Vec::new();
    for (i, l) in lines[..lines.len() - 1].iter().enumerate() {
        mixed.extend_from_slice(l);
        mixed.extend_from_slice([&b"\n"[..], b"\r\n", b"\r"][i % 3]);
    }
    let variants: [(&str, Vec<u8>); 5] = [
        ("lf", lf.clone()),
        ("crlf", crlf.clone()),
        (
            "cr",
            lf.iter()
                .map(|&b| if b == b'\n' { b'\r' } else { b })
                .collect(),
        ),
        ("mixed", mixed),
        ("unterminated", lf.strip_suffix(b"\n").unwrap().to_vec()),
    ];
    let sidecar = fs::read(d.join("launch-container.holecomp.toml")).unwrap();
    for (name, bytes) in &variants {
        fs::write(d.join(format!("{name}.nc")), bytes).unwrap();
        fs::write(d.join(format!("{name}.holecomp.toml")), &sidecar).unwrap();
        let out = bin()
            .current_dir(d)
            .args([
                "correct",
                &format!("{name}.nc"),
                "--report",
                &format!("{name}.diff"),
            ])
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let want = fs::read(d.join(format!("{name}.corrected.nc"))).unwrap();
        assert_ne!(&want, bytes, "{name}: the correction changes the program");
        let diff = d.join(format!("{name}.diff"));
        for tool in ["patch", "git"] {
            let work = d.join(format!("{tool}-{name}"));
            fs::create_dir(&work).unwrap();
            let target = if tool == "patch" {
                format!("{name}.nc")
            } else {
                format!("{name}.corrected.nc")
            };
            fs::write(work.join(&target), bytes).unwrap();
            let mut cmd = if tool == "patch" {
                let mut c = Command::new("patch");
                c.args(["-p1", "--input"]).arg(&diff);
                c
            } else {
                let mut c = Command::new("git");
                c.arg("apply").arg(&diff);
                c
            };
            let out = cmd.current_dir(&work).output().unwrap();
            assert!(
                out.status.success(),
                "{tool} on {name}: {}{}",
                String::from_utf8_lossy(&out.stdout),
                String::from_utf8_lossy(&out.stderr)
            );
            let got = fs::read(work.join(&target)).unwrap();
            assert!(
                got == want,
                "{tool} on {name}: the patched program differs from the corrected one"
            );
        }
    }
}

/// Every report gives a corrected position as the corrected program holds it (read back
/// from the output: the written, rounded number or the modal value in force), and JSON
/// the computed target beside it, within half a unit.
#[test]
fn reports_show_the_corrected_position_as_written() {
    let job = Job::new("launch-container", "launch-container.nc");
    let d = &job.dialect;
    let (back, _) = holecomp::interp::holes(&job.corrected.output, d);
    let r = job.report("-");
    let json: Value = serde_json::from_str(&render(&r, "json")).unwrap();
    let csv = render(&r, "csv");
    let md = render(&r, "md");
    let rows: Vec<&str> = csv.lines().skip(1).collect();
    assert_eq!(rows.len(), back.len());
    for (k, a) in back.iter().enumerate() {
        let h = &json["holes"][k];
        let got = [a.x, a.y, a.z, a.r];
        for (i, axis) in ["x", "y", "z", "r"].iter().enumerate() {
            let w = h["corrected"][axis].as_f64().unwrap();
            let t = h["computed"][axis].as_f64().unwrap();
            assert!(
                abs_diff_eq!(w, got[i], epsilon = 1e-9),
                "hole {k} {axis}: json {w}, program {}",
                got[i]
            );
            assert!(
                crate::common::within_half_unit(d, a.units, w, t),
                "hole {k} {axis}"
            );
        }
        let f: Vec<&str> = rows[k].split(',').collect();
        for i in 0..4 {
            let v: f64 = f[8 + i].parse().unwrap();
            assert!(
                abs_diff_eq!(v, got[i], epsilon = 1e-9),
                "hole {k}: csv {v}, program {}",
                got[i]
            );
        }
        let cell = format!("| {:.3} | {:.3} | {:.3} |", a.x, a.y, a.z);
        assert!(
            md.contains(&cell),
            "hole {k}: {cell} not in the markdown table"
        );
    }
}

/// Every warning carries program:line:column, in the `correct` summary, the Markdown,
/// HTML and JSON reports, and batch's JSON lines.
#[test]
fn warnings_carry_their_place_everywhere() {
    let dir = sample_copy("launch-container");
    let d = dir.path();
    let program = "%\nO0001\nG21 G17 G90 G80\nG0 X0. Y0. Z50.\nG99 G81 X100. Y150. Z-6. R2. F200.\n/X200.\nX300.\nG80\nM30\n%\n";
    fs::write(d.join("bd.nc"), program).unwrap();
    fs::copy(
        d.join("launch-container.holecomp.toml"),
        d.join("bd.holecomp.toml"),
    )
    .unwrap();
    let out = bin()
        .current_dir(d)
        .args([
            "correct", "bd.nc", "--report", "bd.md", "--report", "bd.json", "--report", "bd.html",
        ])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    let place = "bd.nc:6:1: hole on a block-delete line";
    assert!(err.contains(&format!("warning: {place}")), "{err}");
    assert!(fs::read_to_string(d.join("bd.md"))
        .unwrap()
        .contains(&format!("- {place}")));
    assert!(fs::read_to_string(d.join("bd.html"))
        .unwrap()
        .contains(&format!("<li>{place}")));
    let json: Value = read_json(d.join("bd.json"));
    assert!(
        json["warnings"][0].as_str().unwrap().starts_with(place),
        "{json}"
    );
    fs::remove_file(d.join("bd.corrected.nc")).unwrap();
    let out = bin()
        .current_dir(d)
        .args(["batch", "bd.nc"])
        .output()
        .unwrap();
    let line: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(
        line["warnings"][0].as_str().unwrap().starts_with(place),
        "{line}"
    );
}
