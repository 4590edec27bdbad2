//! What the SDK calls back (on its own threads; nothing here blocks): subscriptions and
//! parameter requests become commands for the engine, playback requests move the shared
//! clock and are answered at once.

use crate::params;
use crate::recording::Recording;
use crate::stream::Clock;
use crate::ServeError;
use foxglove::websocket::{
    AnyClient, ChannelView, Client, GetParametersResponder, Parameter, ParameterHandler, PlaybackControlRequest,
    PlaybackState, ServerListener, SetParametersResponder,
};
use sedof_core::scenario::Scenario;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::Sender;
use std::sync::{Arc, Mutex, PoisonError};
use std::time::Instant;

/// A request for the engine.
#[derive(Debug)]
pub enum Command {
    /// A client subscribed to a channel.
    Subscribed {
        /// Who.
        client: Client,
        /// The channel's topic.
        topic: String,
    },
    /// A client unsubscribed from a channel (also once per channel when it disconnects).
    Unsubscribed {
        /// Who.
        client: Client,
        /// The channel's topic.
        topic: String,
    },
    /// A client asks to set parameters.
    Set { client: AnyClient, params: Vec<Parameter>, responder: SetParametersResponder },
    /// The clock was moved (play, pause, seek).
    Playback,
    /// A run's recording ended (from the thread that simulated it).
    Recorded {
        /// The run counter it was started for.
        run: u64,
        /// The recording, or why there is none.
        result: Result<Recording, ServeError>,
    },
}

/// What the SDK's callbacks share with the engine.
#[derive(Debug, Clone)]
pub struct Shared {
    /// The engine's mailbox.
    pub tx: Sender<Command>,
    /// The stream's clock.
    pub clock: Arc<Mutex<Clock>>,
    /// The scenario in force (answers `getParameters` while a run is simulated).
    pub scenario: Arc<Mutex<Scenario>>,
    /// Set once a client has sent a playback control request: only then does the server
    /// send playback states of its own (apps without playback control, Lichtblick among
    /// them, do not know that message).
    pub playback_seen: Arc<AtomicBool>,
}

/// The server listener: subscriptions and playback control.
#[derive(Debug)]
pub struct Listener(pub Shared);

impl ServerListener for Listener {
    fn on_subscribe(&self, client: Client, channel: ChannelView) {
        // The engine is gone only when the server is stopping.
        let _ = self.0.tx.send(Command::Subscribed { client, topic: channel.topic().to_string() });
    }

    fn on_unsubscribe(&self, client: Client, channel: ChannelView) {
        let _ = self.0.tx.send(Command::Unsubscribed { client, topic: channel.topic().to_string() });
    }

    fn on_playback_control_request(&self, request: PlaybackControlRequest) -> Option<PlaybackState> {
        self.0.playback_seen.store(true, Ordering::SeqCst);
        let state = self.0.clock.lock().unwrap_or_else(PoisonError::into_inner).request(&request, Instant::now());
        let _ = self.0.tx.send(Command::Playback);
        Some(state)
    }
}

/// The parameter handler.
#[derive(Debug)]
pub struct Params(pub Shared);

impl ParameterHandler for Params {
    fn get(
        &self,
        _client: AnyClient,
        names: Vec<String>,
        _request_id: Option<String>,
        responder: GetParametersResponder,
    ) {
        let scenario = self.0.scenario.lock().unwrap_or_else(PoisonError::into_inner);
        responder.respond(params::parameters(&scenario, &names));
    }

    fn set(
        &self,
        client: AnyClient,
        params: Vec<Parameter>,
        _request_id: Option<String>,
        responder: SetParametersResponder,
    ) {
        let _ = self.0.tx.send(Command::Set { client, params, responder });
    }
}
