//! The advertised channels: one SDK channel per channel of the recorded MCAP file, made
//! from the file's own description (so the list is the sink's, never a second one), and
//! the server's own `/serve/run` channel.
//!
//! Channels are kept by topic for as long as the server runs: a re-run streams on the
//! same channels (same ids), so existing subscriptions receive it. Messages go to one
//! client at a time (its SDK sink), so that a client that subscribes late gets the run
//! without the others getting it again.

use crate::recording::{ChannelInfo, Recording};
use foxglove::{ChannelBuilder, Context, FoxgloveError, PartialMetadata, RawChannel, Schema, SinkId};
use std::collections::BTreeMap;
use std::sync::Arc;

/// Topic of the message that opens every streamed run.
pub const RUN_TOPIC: &str = "/serve/run";

/// JSON Schema of the `/serve/run` message.
const RUN_SCHEMA: &str = r#"{
  "$schema": "https://json-schema.org/draft/2020-12/schema",
  "title": "sedof.ServeRun",
  "description": "Opens every run the server streams: which run it is and what changed",
  "type": "object",
  "properties": {
    "run": {"type": "integer", "description": "Run counter: 1 for the scenario as loaded, one more for every accepted parameter change [1]"},
    "stream": {"type": "integer", "description": "How many times this run has been streamed from its start to some client (0 for a run that was never streamed) [1]"},
    "scenario": {"type": "string", "description": "Scenario name [1]"},
    "samples": {"type": "integer", "description": "Output samples of the run [1]"},
    "changed": {"type": "object", "description": "Parameters set for this run, by dotted scenario path, with their new values [1]"},
    "status": {"type": "string", "description": "completed; or why the run stopped early (its samples so far are streamed); or cancelled, replaced by a newer parameter change before it was streamed [1]"}
  },
  "required": ["run", "stream", "scenario", "samples", "changed", "status"],
  "additionalProperties": false
}"#;

/// The SDK channels of the server.
#[derive(Debug)]
pub struct Channels {
    ctx: Arc<Context>,
    by_topic: BTreeMap<String, Arc<RawChannel>>,
    /// The channel of each of the current recording's channels, by index.
    current: Vec<Arc<RawChannel>>,
    run: Arc<RawChannel>,
}

fn channel(ctx: &Arc<Context>, c: &ChannelInfo) -> Result<Arc<RawChannel>, FoxgloveError> {
    ChannelBuilder::new(&c.topic)
        .context(ctx)
        .message_encoding(&c.message_encoding)
        .schema(Schema::new(&c.schema_name, &c.schema_encoding, c.schema.clone()))
        .metadata(c.metadata.clone())
        .build_raw()
}

impl Channels {
    /// The channels of `rec` (in its order) and `/serve/run`, in `ctx`.
    pub fn new(ctx: &Arc<Context>, rec: &Recording) -> Result<Self, FoxgloveError> {
        let run = ChannelBuilder::new(RUN_TOPIC)
            .context(ctx)
            .message_encoding("json")
            .schema(Schema::new("sedof.ServeRun", "jsonschema", RUN_SCHEMA.as_bytes().to_vec()))
            .build_raw()?;
        let mut c = Channels { ctx: ctx.clone(), by_topic: BTreeMap::new(), current: Vec::new(), run };
        c.select(rec)?;
        Ok(c)
    }

    /// Points the channels at `rec`'s: the same SDK channel for a topic seen before, a
    /// new one (advertised to clients) for a new topic.
    pub fn select(&mut self, rec: &Recording) -> Result<(), FoxgloveError> {
        let mut current = Vec::with_capacity(rec.channels().len());
        for c in rec.channels() {
            let ch = match self.by_topic.get(&c.topic) {
                Some(ch) => ch.clone(),
                None => {
                    let ch = channel(&self.ctx, c)?;
                    self.by_topic.insert(c.topic.clone(), ch.clone());
                    ch
                }
            };
            current.push(ch);
        }
        self.current = current;
        Ok(())
    }

    /// Logs a message of the current recording's channel `k` at simulation time `log_time`
    /// (ns) to one client (`sink`), or to every subscriber (`None`).
    pub fn log(&self, k: usize, data: &[u8], log_time: u64, sink: Option<SinkId>) {
        self.current[k].log_with_meta_to_sink(data, PartialMetadata { log_time: Some(log_time) }, sink);
    }

    /// Logs a `/serve/run` message at simulation time `log_time` to one client, or to every
    /// subscriber.
    pub fn log_run(&self, msg: &serde_json::Value, log_time: u64, sink: Option<SinkId>) {
        let bytes = serde_json::to_vec(msg).unwrap_or_default();
        self.run.log_with_meta_to_sink(&bytes, PartialMetadata { log_time: Some(log_time) }, sink);
    }

    /// The index in the current recording of the channel of `topic`.
    pub fn index(&self, topic: &str) -> Option<usize> {
        self.current.iter().position(|c| c.topic() == topic)
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_run_schema_is_json() {
        let v: serde_json::Value = serde_json::from_str(super::RUN_SCHEMA).unwrap();
        assert_eq!(v["required"].as_array().unwrap().len(), v["properties"].as_object().unwrap().len());
    }
}
