//! A profile likelihood's outputs ([`crate::profile`]): the `profiles` entry of the fit's
//! JSON, `profile-<path>.csv` (one row per grid value) and `profile-<path>.svg` (Δ over
//! the value, the 3.84 threshold and the interval).

use crate::profile::{Profile, THRESHOLD};
use sedof_output::atomic::AtomicFile;
use sedof_output::write_shortest;
use sedof_plot::{Chart, Series, Style};
use serde_json::{json, Value};
use std::io::{self, Write};
use std::path::Path;

/// The `profiles` list of the fit's JSON.
pub fn to_json(profiles: &[Profile]) -> Value {
    profiles
        .iter()
        .map(|p| {
            json!({
                "path": p.path, "optimum": p.optimum, "threshold": THRESHOLD,
                "lower": p.lower, "upper": p.upper, "flat": p.flat,
                "points": p.points.iter().map(|q| json!({"value": q.value, "delta": q.delta, "weighted_sse": q.weighted_sse})).collect::<Vec<_>>(),
            })
        })
        .collect()
}

/// The chart: Δ over the value, the threshold, and the interval's ends.
pub fn chart(p: &Profile) -> Chart {
    let verdict = match (p.lower, p.upper) {
        (Some(l), Some(u)) => format!("95 % interval [{l:.4e}, {u:.4e}]"),
        _ => "flat: not identifiable within the scanned range".to_string(),
    };
    let mut chart = Chart::new(&format!("profile of {}: {verdict}", p.path), &p.path, "Δ = (S − Ŝ)/s²");
    let pts: Vec<(f64, f64)> = p.points.iter().filter_map(|q| q.delta.map(|d| (q.value, d))).collect();
    let (x0, x1) = (p.points.first().map_or(0.0, |q| q.value), p.points.last().map_or(1.0, |q| q.value));
    chart.push(Series::new("profile", pts.clone(), Style::Line));
    chart.push(Series::new("refitted points", pts, Style::Markers).color("#000000"));
    chart.push(Series::new("χ²₁ 95 % = 3.84", vec![(x0, THRESHOLD), (x1, THRESHOLD)], Style::Dashed));
    for end in [p.lower, p.upper].into_iter().flatten() {
        chart.push(Series::new(format!("end {end:.4e}"), vec![(end, 0.0), (end, THRESHOLD)], Style::Dotted));
    }
    chart
}

/// The file name stem of a parameter's profile: `profile-<path>`.
pub fn stem(p: &Profile) -> String {
    format!("profile-{}", p.path)
}

/// Writes `profile-<path>.csv` and `.svg` into `dir` (atomically).
pub fn write(dir: &Path, p: &Profile) -> io::Result<()> {
    let mut out = Vec::new();
    writeln!(out, "{},delta,weighted_sse", p.path)?;
    for q in &p.points {
        write_shortest(&mut out, q.value);
        for v in [q.delta, q.weighted_sse] {
            out.push(b',');
            if let Some(v) = v {
                write_shortest(&mut out, v);
            }
        }
        out.push(b'\n');
    }
    let mut f = AtomicFile::create(&dir.join(format!("{}.csv", stem(p))))?;
    f.writer().write_all(&out)?;
    f.commit()?;
    let mut f = AtomicFile::create(&dir.join(format!("{}.svg", stem(p))))?;
    f.writer().write_all(chart(p).to_svg().as_bytes())?;
    f.commit()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::profile::ProfilePoint;

    #[test]
    fn files_hold_every_point_and_the_verdict() {
        let pt = |value: f64, d: Option<f64>| ProfilePoint { value, delta: d, weighted_sse: d.map(|d| d + 10.0) };
        let p = Profile {
            path: "muscle.f_ae_max".into(),
            optimum: 25.0,
            points: vec![pt(24.0, Some(9.0)), pt(25.0, Some(0.0)), pt(26.0, None)],
            lower: Some(24.4),
            upper: None,
            flat: true,
        };
        let dir = tempfile::tempdir().unwrap();
        write(dir.path(), &p).unwrap();
        let csv = std::fs::read_to_string(dir.path().join("profile-muscle.f_ae_max.csv")).unwrap();
        assert_eq!(csv, "muscle.f_ae_max,delta,weighted_sse\n24,9,19\n25,0,10\n26,,\n");
        let svg = std::fs::read_to_string(dir.path().join("profile-muscle.f_ae_max.svg")).unwrap();
        assert!(svg.contains("flat: not identifiable"), "the title says the profile is flat");
        let j = to_json(&[p]);
        assert_eq!(j[0]["flat"], true);
        assert!(j[0]["upper"].is_null() && j[0]["points"][2]["delta"].is_null());
    }
}
