//! `sedof plot` on the real binary (issue 19): the SVG of a run read from an MCAP file in
//! either encoding or from its CSV has one line per `--y` name, its legend entries are
//! those names, and its axes carry the units the file gives.

use crate::common::*;
use std::collections::BTreeSet;
use std::path::Path;

/// The series, legend entries and axis labels of an SVG written by `sedof-plot`.
struct Drawn {
    /// Stroke colours of the clipped data lines (one colour per series).
    series: BTreeSet<String>,
    legend: Vec<String>,
    texts: Vec<String>,
}

fn attr<'a>(line: &'a str, name: &str) -> Option<&'a str> {
    let at = line.find(&format!(" {name}=\""))? + name.len() + 3;
    line[at..].split('"').next()
}

fn inner(line: &str) -> String {
    let body = line.split_once('>').map_or("", |x| x.1);
    body.rsplit_once("</text>").map_or(body, |x| x.0).to_string()
}

fn drawn(svg: &str) -> Drawn {
    let lines: Vec<&str> = svg.lines().collect();
    let series = lines
        .iter()
        .filter(|l| l.starts_with("<polyline") && l.contains("clip-path"))
        .filter_map(|l| attr(l, "stroke").map(str::to_string))
        .collect();
    // A legend entry is its sample mark (an unclipped line) and then its text.
    let legend = lines
        .windows(2)
        .filter(|w| w[0].starts_with("<line") && w[0].contains("stroke-width=\"2\"") && w[1].starts_with("<text"))
        .map(|w| inner(w[1]))
        .collect();
    let texts = lines.iter().filter(|l| l.starts_with("<text")).map(|l| inner(l)).collect();
    Drawn { series, legend, texts }
}

fn plot(dir: &Path, args: &[&str]) -> String {
    let o = sedof(dir, args);
    assert_eq!(o.status.code(), Some(0), "{args:?}: {}", stderr(&o));
    stdout(&o)
}

#[test]
fn plots_of_both_mcap_encodings_and_the_csv_draw_the_named_series_with_units() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    for enc in ["protobuf", "json"] {
        let o =
            sedof(d, &["run", "quick-release", "-o", &format!("qr-{enc}.mcap"), "--encoding", enc, "--csv", "qr.csv"]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    }
    let mut svgs = Vec::new();
    for file in ["qr-protobuf.mcap", "qr-json.mcap", "qr.csv"] {
        let svg = plot(d, &["plot", file, "--y", "f_m,l_se", "-o", "-"]);
        assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"), "{file}");
        let got = drawn(&svg);
        assert_eq!(got.series.len(), 2, "{file}: two series");
        assert_eq!(got.legend, ["f_m", "l_se"], "{file}: legend = the names given");
        assert!(got.texts.iter().any(|t| t == "t [s]"), "{file}: x axis with unit: {:?}", got.texts);
        assert!(got.texts.iter().any(|t| t == "f_m [N], l_se [m]"), "{file}: y axis with units: {:?}", got.texts);
        assert!(got.texts.iter().any(|t| t == file), "{file}: titled with the file");
        svgs.push(svg.replace(file, "FILE"));
    }
    // The same numbers from the three files: the same picture.
    assert_eq!(svgs[0], svgs[1]);
    assert_eq!(svgs[0], svgs[2]);

    // One unit for the axis when every series shares it; another x quantity.
    let svg = plot(d, &["plot", "qr.csv", "--y", "f_m,f_se,f_ae", "--x", "l_m", "-o", "-"]);
    let got = drawn(&svg);
    assert_eq!(got.series.len(), 3);
    assert_eq!(got.legend, ["f_m", "f_se", "f_ae"]);
    assert!(got.texts.iter().any(|t| t == "f_m, f_se, f_ae [N]") && got.texts.iter().any(|t| t == "l_m [m]"));

    // Without -o: beside the file, its extension replaced.
    plot(d, &["plot", "qr-json.mcap", "--y", "v_m"]);
    let svg = std::fs::read_to_string(d.join("qr-json.svg")).unwrap();
    assert_eq!(drawn(&svg).legend, ["v_m"]);
}

#[test]
fn unknown_names_and_files_are_invalid_input_with_a_suggestion() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let o = sedof(d, &["run", "quick-release", "--no-output", "--csv", "qr.csv"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let o = sedof(d, &["plot", "qr.csv", "--y", "f_m,l_sr"]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(e.contains("--y \"l_sr\"") && e.contains("did you mean \"l_se\"?") && e.contains("qr.csv"), "{e}");
    let o = sedof(d, &["plot", "qr.csv", "--y", "f_m", "--x", "tt"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("did you mean \"t\"?"), "{}", stderr(&o));
    let o = sedof(d, &["plot", "missing.mcap", "--y", "f_m"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("missing.mcap"), "{}", stderr(&o));
    assert!(!d.join("qr.svg").exists(), "nothing written on a bad name");
}
