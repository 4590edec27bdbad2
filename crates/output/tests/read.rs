//! The reader of sedof's own files (`sedof_output::read`): a run written as CSV, as
//! protobuf MCAP and as JSON MCAP reads back as the same columns, bit for bit, with the
//! same units; the MCAP files also give back steps, events and metadata; damaged and
//! foreign files are errors that say what is wrong.

use sedof_core::integrate::{self, Sink, VecSink};
use sedof_core::problem::quantity::{csv_columns, Home};
use sedof_core::problem::Problem;
use sedof_output::csv::CsvSink;
use sedof_output::mcap::{Encoding, McapOptions};
use sedof_output::read::{read_run, ReadError, RunTable, Source};
use std::path::Path;

mod common;
use common::{run, PROTOCOLS};

fn write_mcap(path: &Path, p: &Problem, vs: &VecSink, report: &integrate::Report, encoding: Encoding) {
    std::fs::write(path, common::write_mcap(p, vs, report, &McapOptions { encoding, ..Default::default() })).unwrap();
}

fn write_csv(path: &Path, vs: &VecSink, report: &integrate::Report) {
    let mut sink = CsvSink::create(path).unwrap();
    for s in &vs.samples {
        let _ = sink.sample(s).unwrap();
    }
    sink.finish(report).unwrap();
}

/// The three files of one run, read back.
fn three(protocol: &str) -> (VecSink, RunTable, RunTable, RunTable) {
    let (p, vs, report) = run(protocol);
    let dir = tempfile::tempdir().unwrap();
    let (c, pb, js) = (dir.path().join("r.csv"), dir.path().join("p.mcap"), dir.path().join("j.mcap"));
    write_csv(&c, &vs, &report);
    write_mcap(&pb, &p, &vs, &report, Encoding::Protobuf);
    write_mcap(&js, &p, &vs, &report, Encoding::Json);
    (vs, read_run(&c).unwrap(), read_run(&pb).unwrap(), read_run(&js).unwrap())
}

fn same_bits(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan()))
}

#[test]
fn csv_and_both_mcap_encodings_read_back_as_the_same_columns_bit_for_bit() {
    for protocol in PROTOCOLS {
        let (vs, csv, pb, js) = three(protocol);
        assert_eq!(csv.source, Source::Csv);
        assert_eq!(pb.source, Source::Mcap { encoding: "protobuf".into() });
        assert_eq!(js.source, Source::Mcap { encoding: "json".into() });
        let names: Vec<&str> = csv_columns().map(|q| q.name).collect();
        assert_eq!(csv.names().collect::<Vec<_>>(), names);
        assert_eq!(csv.len(), vs.samples.len());
        for q in csv_columns() {
            let c = csv.column(q.name).unwrap();
            assert_eq!(c.unit, q.unit, "{}", q.name);
            // CSV-only quantities (such as `q_h0`) are not in the MCAP files.
            let in_mcap = [&pb, &js].into_iter().filter(|_| q.home != Home::CsvOnly);
            assert_eq!(pb.column(q.name).is_some(), q.home != Home::CsvOnly, "{}", q.name);
            for t in in_mcap {
                let m = t.column(q.name).unwrap_or_else(|| panic!("{} missing from {:?}", q.name, t.source));
                assert_eq!(m.unit, q.unit, "{} in {:?}", q.name, t.source);
                assert!(same_bits(&c.values, &m.values), "{} differs in {:?}", q.name, t.source);
            }
            // And both equal the samples themselves.
            let direct: Vec<f64> = vs.samples.iter().map(|s| q.read.value(s).unwrap_or(f64::NAN)).collect();
            assert!(same_bits(&c.values, &direct), "{} differs from the samples", q.name);
        }
        // The two MCAP encodings agree on everything, MCAP-only quantities, texts, steps and
        // events included.
        assert_eq!(pb.names().collect::<Vec<_>>(), js.names().collect::<Vec<_>>());
        for (a, b) in pb.columns.iter().zip(&js.columns) {
            assert!(same_bits(&a.values, &b.values), "{}", a.name);
        }
        assert_eq!(pb.texts, js.texts);
        assert_eq!(pb.texts.iter().map(|(n, _)| n.as_str()).collect::<Vec<_>>(), ["mode"]);
        assert_eq!(pb.channels, js.channels);
        assert_eq!(pb.channels["/solver/step"].len(), vs.steps.len());
        assert_eq!(pb.events().len(), vs.events.len());
        assert_eq!(pb.metadata, js.metadata);
        assert!(pb.metadata["model"].contains_key("hill_a"));
    }
}

#[test]
fn events_carry_their_kind_and_time() {
    let (vs, _, pb, _) = three(PROTOCOLS[0]);
    let e = &pb.events()[0];
    assert_eq!(e.log_time, (vs.events[0].t * 1e9).round() as u64);
    assert!(e.fields["kind"].as_str().is_some_and(|k| !k.is_empty()));
    assert_eq!(e.fields["t"].as_f64(), Some(vs.events[0].t));
}

fn err(path: &Path) -> String {
    read_run(path).unwrap_err().to_string()
}

#[test]
fn foreign_damaged_and_malformed_files_are_errors_that_say_why() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (p, vs, report) = run(PROTOCOLS[0]);

    let missing = d.join("missing.mcap");
    assert!(matches!(read_run(&missing), Err(ReadError::Io { .. })));

    let foreign = d.join("foreign.txt");
    std::fs::write(&foreign, "hello").unwrap();
    assert!(err(&foreign).contains("not a sedof output file"));

    let good = d.join("good.mcap");
    write_mcap(&good, &p, &vs, &report, Encoding::Protobuf);
    let bytes = std::fs::read(&good).unwrap();
    let cut = d.join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    assert!(err(&cut).contains("cut.mcap"), "{}", err(&cut));

    let csv = d.join("bad.csv");
    std::fs::write(&csv, "t [s],f_m [N]\n0,1\n0.1,x\n").unwrap();
    assert_eq!(err(&csv), format!("{}: line 3, column f_m: `x` is not a number", csv.display()));
    std::fs::write(&csv, "t [s],f_m [N]\n0,1,2\n").unwrap();
    assert!(err(&csv).contains("line 2: 3 cells, but the header has 2 columns"));
    std::fs::write(&csv, "t [s],f_m\n").unwrap();
    assert!(err(&csv).contains("header cell `f_m` is not of the form `name [unit]`"));
}

#[test]
fn an_empty_cell_reads_as_nan() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("e.csv");
    std::fs::write(&csv, "t [s],kappa_eff [1]\n0,\n0.5,-0\n").unwrap();
    let t = read_run(&csv).unwrap();
    let k = &t.column("kappa_eff").unwrap().values;
    assert!(k[0].is_nan());
    assert_eq!(k[1].to_bits(), (-0.0f64).to_bits());
    assert_eq!(t.column("t").unwrap().unit, "s");
}
