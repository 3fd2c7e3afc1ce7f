//! [`LiveServer`]: the recorder's messages served over the Foxglove
//! WebSocket protocol while a run plays, so that a person can watch it in
//! Foxglove (Open connection → Foxglove WebSocket) or Lichtblick as it
//! happens.
//!
//! The server is the `foxglove` crate's own (`websocket` feature). A
//! [`Recorder`](crate::Recorder) with a server attached
//! ([`Recorder::attach_live`](crate::Recorder::attach_live)) sends every
//! message it writes to the MCAP file on a channel of the same topic,
//! schema and encoding, with the same log time (simulation time), so the
//! live view and the file show the same thing.
//!
//! **Late viewers.** Foxglove sends a message only to clients subscribed
//! when it is logged. The scene topics whose messages are each the topic's
//! whole state but are not re-sent every step (`/scene/static`,
//! `/scene/beliefs`, `/scene/path`, `/scene/contacts`) are *latched*: the
//! latest message of each is kept and sent to a client the moment it
//! subscribes, so a viewer that connects mid-run sees the whole scene at
//! once (the same rule the log follows for a seek, see [`crate::viewer`]).
//!
//! **Pacing.** [`LiveServer::pace`] sleeps until wall time catches up with
//! simulation time at the chosen rate (1 = real time) and broadcasts the
//! simulation time (the server advertises the `time` capability, so the
//! viewer's clock is simulation time).
//!
//! The server binds 127.0.0.1 unless told otherwise; it stops when the
//! [`LiveServer`] is dropped.

use crate::LogError;
use foxglove::websocket::{Capability, ChannelView, Client, ServerListener};
use foxglove::{ChannelId, Context, PartialMetadata, RawChannel, Schema, WebSocketServer};
use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// Where and how fast a live view is served.
#[derive(Debug, Clone, PartialEq)]
pub struct LiveOptions {
    /// Address to bind (default `127.0.0.1`: the machine only).
    pub host: String,
    /// Port (default 8765, Foxglove's default; 0 picks a free one).
    pub port: u16,
    /// Simulated seconds per wall second (1 = real time).
    pub rate: f64,
}

impl Default for LiveOptions {
    fn default() -> Self {
        Self {
            host: "127.0.0.1".to_string(),
            port: 8765,
            rate: 1.0,
        }
    }
}

/// The latest message of each latched channel, and the subscription state.
#[derive(Default)]
struct Latch {
    latest: Mutex<HashMap<ChannelId, LatchedMessage>>,
    subscriptions: AtomicUsize,
    clients: AtomicUsize,
}

struct LatchedMessage {
    channel: Arc<RawChannel>,
    data: Vec<u8>,
    log_time: u64,
}

impl ServerListener for Latch {
    fn on_subscribe(&self, client: Client, channel: ChannelView) {
        self.subscriptions.fetch_add(1, Ordering::SeqCst);
        // The context has already added the client's sink to the channel
        // when this runs (foxglove's `ConnectedClient::on_subscribe`), so a
        // message logged to that sink now reaches it.
        let latest = self.latest.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(message) = latest.get(&channel.id()) {
            message.channel.log_with_meta_to_sink(
                &message.data,
                PartialMetadata {
                    log_time: Some(message.log_time),
                },
                client.sink_id(),
            );
        }
    }

    fn on_client_connect(&self) {
        self.clients.fetch_add(1, Ordering::SeqCst);
    }

    fn on_client_disconnect(&self) {
        self.clients.fetch_sub(1, Ordering::SeqCst);
    }
}

/// A Foxglove WebSocket server for one run; see the module documentation.
pub struct LiveServer {
    context: Arc<Context>,
    handle: Option<foxglove::WebSocketServerHandle>,
    latch: Arc<Latch>,
    options: LiveOptions,
    port: u16,
    /// Wall time at simulation time 0 (set by the first [`LiveServer::pace`]).
    start: Option<Instant>,
}

impl std::fmt::Debug for LiveServer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LiveServer")
            .field("host", &self.options.host)
            .field("port", &self.port)
            .field("rate", &self.options.rate)
            .finish()
    }
}

impl LiveServer {
    /// Binds and starts the server (its own tokio runtime, started by the
    /// `foxglove` crate).
    ///
    /// Fails with [`LogError::Live`] if the address cannot be bound (port
    /// in use, bad host) or the rate is not a positive finite number.
    pub fn start(options: LiveOptions) -> Result<LiveServer, LogError> {
        if !(options.rate.is_finite() && options.rate > 0.0) {
            return Err(LogError::Live {
                address: format!("{}:{}", options.host, options.port),
                message: format!("rate must be a positive number, got {}", options.rate),
            });
        }
        let context = Context::new();
        let latch = Arc::new(Latch::default());
        let handle = WebSocketServer::new()
            .name(format!("pnf {}", env!("CARGO_PKG_VERSION")))
            .bind(options.host.clone(), options.port)
            .capabilities([Capability::Time])
            .listener(latch.clone())
            .context(&context)
            .start_blocking()
            .map_err(|e| LogError::Live {
                address: format!("{}:{}", options.host, options.port),
                message: e.to_string(),
            })?;
        let port = handle.port();
        Ok(LiveServer {
            context,
            handle: Some(handle),
            latch,
            options,
            port,
            start: None,
        })
    }

    /// The port the server listens on (the bound one when 0 was asked).
    pub fn port(&self) -> u16 {
        self.port
    }

    /// `ws://host:port`, the address to open in the viewer.
    pub fn url(&self) -> String {
        format!("ws://{}:{}", self.options.host, self.port)
    }

    /// Clients connected now.
    pub fn client_count(&self) -> usize {
        self.latch.clients.load(Ordering::SeqCst)
    }

    /// Waits until some client has subscribed to at least one channel,
    /// then `settle` longer (a viewer subscribes to its topics one message
    /// after another). Returns false if `stop` became true first.
    pub fn wait_for_viewer(&self, settle: Duration, stop: &AtomicBool) -> bool {
        while self.latch.subscriptions.load(Ordering::SeqCst) == 0 {
            if stop.load(Ordering::SeqCst) {
                return false;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        let until = Instant::now() + settle;
        while Instant::now() < until {
            if stop.load(Ordering::SeqCst) {
                return false;
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        true
    }

    /// Sleeps until wall time has caught up with simulation time `time` at
    /// the rate, then broadcasts `time` as the server's clock. The first
    /// call fixes wall time zero.
    pub fn pace(&mut self, time: f64) {
        let start = *self.start.get_or_insert_with(Instant::now);
        let due = start + Duration::from_secs_f64((time / self.options.rate).max(0.0));
        let now = Instant::now();
        if due > now {
            std::thread::sleep(due - now);
        }
        if let Some(handle) = &self.handle {
            handle.broadcast_time(crate::scene::nanoseconds(time));
        }
    }

    /// A channel on this server with an MCAP channel's topic, encoding and
    /// schema.
    pub(crate) fn channel(
        &self,
        topic: &str,
        message_encoding: &str,
        schema: Option<Schema>,
    ) -> Result<LiveChannel, LogError> {
        let channel = foxglove::ChannelBuilder::new(topic)
            .message_encoding(message_encoding)
            .schema(schema)
            .context(&self.context)
            .build_raw()
            .map_err(|e| LogError::Live {
                address: self.url(),
                message: format!("channel {topic}: {e}"),
            })?;
        Ok(LiveChannel {
            latched: crate::topics::LATCHED.contains(&topic),
            channel,
            latch: self.latch.clone(),
        })
    }
}

impl Drop for LiveServer {
    fn drop(&mut self) {
        if let Some(handle) = self.handle.take() {
            // Graceful: clients get a close frame.
            let _ = handle.stop();
        }
    }
}

/// One live channel: logs to every subscriber and, when latched, keeps the
/// latest message for late subscribers.
pub(crate) struct LiveChannel {
    channel: Arc<RawChannel>,
    latched: bool,
    latch: Arc<Latch>,
}

impl LiveChannel {
    /// Sends `data` with log time `log_time` (nanoseconds).
    pub(crate) fn log(&self, data: &[u8], log_time: u64) {
        if self.latched {
            let mut latest = self.latch.latest.lock().unwrap_or_else(|e| e.into_inner());
            let entry = latest
                .entry(self.channel.id())
                .or_insert_with(|| LatchedMessage {
                    channel: self.channel.clone(),
                    data: Vec::new(),
                    log_time,
                });
            entry.data.clear();
            entry.data.extend_from_slice(data);
            entry.log_time = log_time;
            // Logged under the lock: a subscriber's catch-up copy and this
            // message cannot cross (it gets the older one first, if any).
            self.channel.log_with_meta(
                data,
                PartialMetadata {
                    log_time: Some(log_time),
                },
            );
            return;
        }
        self.channel.log_with_meta(
            data,
            PartialMetadata {
                log_time: Some(log_time),
            },
        );
    }
}
