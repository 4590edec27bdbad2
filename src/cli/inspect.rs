//! `sedof inspect`: what an MCAP file holds (channels, message counts, time range,
//! metadata, attachments), read from its summary section without reading the messages.

use crate::cli::stdout::{say, say_raw};
use crate::error::{code, CliError, CliResult};
use anyhow::anyhow;
use clap::Args;
use sedof_output::mcap::inspect::{self, Inspection};
use serde_json::{json, Value};
use std::fmt::Write as _;
use std::path::PathBuf;

/// Arguments of `sedof inspect`.
#[derive(Debug, Args)]
pub struct InspectArgs {
    /// MCAP file written by `sedof run` (or any indexed MCAP file).
    pub file: PathBuf,
    /// Print the same as JSON on stdout.
    #[arg(long)]
    pub json: bool,
}

/// ns to s, correctly rounded (350_000_000 ns gives 0.35, not 0.35000000000000003).
fn seconds(ns: u64) -> f64 {
    ns as f64 / 1e9
}

/// The inspection as JSON (times in ns and s).
pub fn to_json(i: &Inspection) -> Value {
    json!({
        "file_size": i.file_size,
        "profile": i.profile,
        "library": i.library,
        "messages": i.messages,
        "time_range": i.time_range.map(|(a, b)| json!({
            "start_ns": a, "end_ns": b, "start_s": seconds(a), "end_s": seconds(b),
        })),
        "chunks": i.chunks,
        "compressions": i.compressions,
        "channels": i.channels.iter().map(|c| json!({
            "id": c.id,
            "topic": c.topic,
            "message_encoding": c.message_encoding,
            "schema_name": c.schema_name,
            "schema_encoding": c.schema_encoding,
            "messages": c.messages,
        })).collect::<Vec<_>>(),
        "metadata": i.metadata.iter().map(|(name, map)| json!({"name": name, "values": map})).collect::<Vec<_>>(),
        "attachments": i.attachments.iter().map(|a| json!({
            "name": a.name, "media_type": a.media_type, "size": a.size, "log_time_ns": a.log_time,
        })).collect::<Vec<_>>(),
    })
}

/// The inspection as text for people.
pub fn to_text(i: &Inspection) -> String {
    let mut s = String::new();
    let comp = if i.compressions.is_empty() {
        "-".to_string()
    } else {
        i.compressions.iter().map(|c| if c.is_empty() { "none" } else { c }).collect::<Vec<_>>().join(", ")
    };
    let _ = writeln!(s, "library:     {}", i.library);
    let _ = writeln!(s, "size:        {} bytes, {} chunks ({comp})", i.file_size, i.chunks);
    match i.time_range {
        Some((a, b)) => {
            let _ = writeln!(s, "messages:    {} from t = {} s to t = {} s", i.messages, seconds(a), seconds(b));
        }
        None => {
            let _ = writeln!(s, "messages:    {}", i.messages);
        }
    }
    let _ = writeln!(s, "channels:");
    let width = i.channels.iter().map(|c| c.topic.len()).max().unwrap_or(0);
    for c in &i.channels {
        let schema = match (&c.schema_name, &c.schema_encoding) {
            (Some(n), Some(e)) => format!("{n} ({e})"),
            _ => "no schema".to_string(),
        };
        let _ = writeln!(s, "  {:<width$}  {:>9} messages  {} / {schema}", c.topic, c.messages, c.message_encoding);
    }
    let _ = writeln!(s, "metadata:");
    for (name, map) in &i.metadata {
        let _ = writeln!(s, "  {name}:");
        for (k, v) in map {
            // Long values (the resolved scenario) are cut for the terminal; --json has them whole.
            let shown: String = if v.chars().count() > 100 {
                format!("{}...", v.chars().take(100).collect::<String>())
            } else {
                v.clone()
            };
            let _ = writeln!(s, "    {k} = {shown}");
        }
    }
    let _ = writeln!(s, "attachments:");
    for a in &i.attachments {
        let _ = writeln!(s, "  {} ({}, {} bytes)", a.name, a.media_type, a.size);
    }
    s
}

/// Inspects a file.
pub fn run(args: &InspectArgs) -> CliResult {
    let i = inspect::inspect(&args.file).map_err(|e| CliError::invalid(anyhow!("{e}")))?;
    if args.json {
        say!("{}", serde_json::to_string_pretty(&to_json(&i)).expect("inspection is JSON"));
    } else {
        say_raw!("{}", to_text(&i));
    }
    Ok(code::OK)
}
