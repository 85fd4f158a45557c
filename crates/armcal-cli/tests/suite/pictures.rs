//! Pictures: plan drawings, accuracy maps and reports are well-formed, contain what they
//! promise, and render to a non-blank page in a real browser (headless Chromium).

use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command as Proc;

use assert_cmd::Command;

fn armcal() -> Command {
    Command::cargo_bin("armcal").unwrap()
}

const ROBOT: &str = "name = \"scara\"\nlengths = [260.0, 180.0, 120.0, 100.0]\njoint_min = [-180, -60, -60, -60]\njoint_max = [180, 60, 60, 60]\nsigma = 0.1\n[region]\nx = [-300.0, 600.0]\ny = [0.0, 650.0]\n";
const ERRORS: &str = "dl = [1.5, -0.6, -0.4, 0.7]\ndq = [0.5, -0.5, 0.7, -0.3]\n";

fn parse_xml(text: &str) -> roxmltree::Document<'_> {
    let o = roxmltree::ParsingOptions {
        allow_dtd: true,
        ..Default::default()
    };
    roxmltree::Document::parse_with_options(text, o).unwrap()
}

fn texts(doc: &roxmltree::Document<'_>) -> Vec<String> {
    doc.descendants()
        .filter(|n| n.has_tag_name("text"))
        .map(|n| n.text().unwrap_or("").trim().to_string())
        .collect()
}

struct Files {
    _d: tempfile::TempDir,
    dir: PathBuf,
}

fn make_pictures() -> Files {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path().to_path_buf();
    fs::write(dir.join("r.toml"), ROBOT).unwrap();
    fs::write(dir.join("e.toml"), ERRORS).unwrap();
    let r = dir.join("r.toml");
    armcal()
        .args(["plan", "--robot"])
        .arg(&r)
        .args(["--points", "100", "--method", "random", "--svg"])
        .arg(dir.join("plan100.svg"))
        .assert()
        .success();
    armcal()
        .args(["plan", "--robot"])
        .arg(&r)
        .args(["--points", "20", "--starts", "3", "--output"])
        .arg(dir.join("p.csv"))
        .arg("--svg")
        .arg(dir.join("plan20.svg"))
        .assert()
        .success();
    armcal()
        .args(["evaluate", "--robot"])
        .arg(&r)
        .arg("--plan")
        .arg(dir.join("p.csv"))
        .arg("--svg")
        .arg(dir.join("eval.svg"))
        .arg("--map")
        .arg(dir.join("map.svg"))
        .assert()
        .success();
    armcal()
        .args(["synth", "--robot"])
        .arg(&r)
        .arg("--plan")
        .arg(dir.join("p.csv"))
        .arg("--errors")
        .arg(dir.join("e.toml"))
        .arg("--output")
        .arg(dir.join("m.csv"))
        .assert()
        .success();
    armcal()
        .args(["identify", "--robot"])
        .arg(&r)
        .arg("--data")
        .arg(dir.join("m.csv"))
        .arg("--report")
        .arg(dir.join("report.html"))
        .assert()
        .success();
    armcal()
        .args(["reproduce", "--trials", "300", "--random-plans", "300", "--out"])
        .arg(dir.join("rep"))
        .assert()
        .success();
    Files { _d: d, dir }
}

#[test]
fn svg_and_html_are_well_formed_and_complete() {
    let f = make_pictures();
    // Plan drawing with 100 poses: every pose numbered, a title, axis labels with units.
    let t = fs::read_to_string(f.dir.join("plan100.svg")).unwrap();
    let doc = parse_xml(&t);
    let labels = texts(&doc);
    for k in 1..=100 {
        assert!(labels.iter().any(|s| s == &k.to_string()), "pose {k} is not numbered");
    }
    assert!(
        labels.iter().any(|s| s.contains("length unit")),
        "axis labels name the unit"
    );
    assert!(labels.iter().any(|s| s.contains("100 poses")), "title");
    assert!(labels.iter().any(|s| s.contains("region")), "legend names the region");
    // Accuracy map: a colour bar with its unit, the legend's note on redundancy.
    let t = fs::read_to_string(f.dir.join("map.svg")).unwrap();
    let doc = parse_xml(&t);
    let labels = texts(&doc);
    assert!(labels.iter().any(|s| s.contains("√E|δp|²")), "colour bar label");
    assert!(labels.iter().any(|s| s.contains("worst over")), "redundancy note");
    assert!(
        doc.descendants().filter(|n| n.has_tag_name("rect")).count() > 1000,
        "heat map cells"
    );
    // Calibration report: self-contained, with its sections.
    let t = fs::read_to_string(f.dir.join("report.html")).unwrap();
    let doc = parse_xml(&t);
    assert!(doc.descendants().filter(|n| n.has_tag_name("svg")).count() >= 4);
    for section in [
        "Identified errors",
        "Correlation matrix",
        "Residuals",
        "Before and after calibration",
        "Warnings",
    ] {
        assert!(t.contains(section), "{section}");
    }
    assert!(
        !t.contains("src=\"http") && !t.contains("<link") && !t.contains("<script"),
        "self-contained"
    );
    // Reproduce report.
    let t = fs::read_to_string(f.dir.join("rep/index.html")).unwrap();
    let doc = parse_xml(&t);
    assert_eq!(doc.descendants().filter(|n| n.has_tag_name("svg")).count(), 2);
    assert!(t.contains("Paper's caption") && t.contains("Errata"));
    // New output files are readable by others (0644), not private temporaries.
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let mode = fs::metadata(f.dir.join("report.html")).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode, 0o644);
    }
}

fn chromium() -> Option<PathBuf> {
    ["chromium", "chromium-browser", "google-chrome"]
        .iter()
        .filter_map(|c| {
            let out = Proc::new("sh").arg("-c").arg(format!("command -v {c}")).output().ok()?;
            let p = String::from_utf8_lossy(&out.stdout).trim().to_string();
            (!p.is_empty()).then(|| PathBuf::from(p))
        })
        .next()
}

/// Share of pixels that differ from the page's background (its most common colour).
fn ink_share(png_path: &Path) -> f64 {
    let decoder = png::Decoder::new(std::io::BufReader::new(fs::File::open(png_path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    let ch = info.color_type.samples();
    let px: Vec<&[u8]> = buf[..info.buffer_size()].chunks(ch).collect();
    let mut counts = std::collections::HashMap::new();
    for p in &px {
        *counts.entry(&p[..3.min(ch)]).or_insert(0usize) += 1;
    }
    let bg = counts.iter().max_by_key(|(_, &c)| c).map(|(k, _)| k.to_vec()).unwrap();
    let ink = px.iter().filter(|p| p[..3.min(ch)] != bg[..]).count();
    ink as f64 / px.len() as f64
}

#[test]
fn reports_render_in_a_headless_browser() {
    // The test is required: without Chromium it fails, unless the user opts out
    // explicitly with ARMCAL_SKIP_BROWSER=1 (never set by .ci/run, which installs it).
    let Some(browser) = chromium() else {
        assert!(
            std::env::var_os("ARMCAL_SKIP_BROWSER").is_some_and(|v| v == "1"),
            "the browser test needs chromium (apt-get install chromium), or ARMCAL_SKIP_BROWSER=1 to skip it"
        );
        eprintln!("chromium not found: browser test skipped because ARMCAL_SKIP_BROWSER=1");
        return;
    };
    let f = make_pictures();
    let profile = tempfile::tempdir().unwrap();
    for (page, min_ink) in [
        ("report.html", 0.05),
        ("rep/index.html", 0.05),
        ("plan20.svg", 0.03),
        ("map.svg", 0.08),
    ] {
        let png = f.dir.join(format!("{}.png", page.replace('/', "_")));
        let url = format!("file://{}", f.dir.join(page).display());
        let st = Proc::new(&browser)
            .args([
                "--headless",
                "--no-sandbox",
                "--disable-gpu",
                "--disable-quic",
                "--no-first-run",
                "--disable-background-networking",
                "--disable-component-update",
                "--disable-sync",
                "--hide-scrollbars",
                "--window-size=1240,2400",
            ])
            .arg(format!("--user-data-dir={}", profile.path().display()))
            .arg(format!("--screenshot={}", png.display()))
            .arg(&url)
            .output()
            .unwrap();
        assert!(
            png.exists(),
            "{page}: no screenshot ({})",
            String::from_utf8_lossy(&st.stderr)
        );
        let ink = ink_share(&png);
        assert!(
            ink > min_ink,
            "{page} renders nearly blank: {:.1}% of pixels drawn",
            100.0 * ink
        );
    }
}
