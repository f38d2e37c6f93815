//! The live channel: every reading of a running push, broadcast to the open pages.

use nanopush_instrument::{Capabilities, Instrument, InstrumentError, Reading, Scan, ScanRequest};
use serde::Serialize;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use tokio::sync::broadcast;

/// A message on the live channel (JSON, tagged by `type`).
#[derive(Debug, Clone, Serialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum LiveMessage {
    /// A reading of the instrument.
    Sample {
        /// Instrument time, s.
        t_s: f64,
        /// Measured stage position x, y, z, m.
        stage_m: [f64; 3],
        /// Measured normal force, N (not tared).
        force_n: f64,
    },
    /// The instrument took an image (the page shows it when the push ends).
    Scan {
        /// Instrument time at the end of the frame, s.
        t_s: f64,
    },
    /// The push ended; the session's state has its summary.
    Done {
        /// The push's number in the session.
        number: usize,
        /// How it ended.
        outcome: String,
    },
    /// The push could not start or failed.
    Error {
        /// Why.
        message: String,
    },
}

/// The sending side, cloned into each push. A slow page never holds a push back: the channel
/// keeps the latest [`CAPACITY`] messages and a lagging receiver skips the rest.
#[derive(Clone)]
pub struct Live {
    tx: broadcast::Sender<String>,
    /// Readings closer in instrument time than this are not sent, s.
    min_interval_s: f64,
}

/// Messages kept for a lagging page.
pub const CAPACITY: usize = 4096;

impl Live {
    /// A channel that sends a reading at most every `min_interval_s` of instrument time.
    pub fn new(min_interval_s: f64) -> Self {
        let (tx, _) = broadcast::channel(CAPACITY);
        Self { tx, min_interval_s }
    }

    /// A new receiver (one per open page).
    pub fn subscribe(&self) -> broadcast::Receiver<String> {
        self.tx.subscribe()
    }

    /// Sends `m` to every receiver (none listening is fine).
    pub fn send(&self, m: &LiveMessage) {
        if let Ok(text) = serde_json::to_string(m) {
            let _ = self.tx.send(text);
        }
    }
}

/// An instrument that passes every call through to `inner`, sends the readings to the live
/// channel, and refuses the next `advance` once `stop` is set (the task then ends at that
/// control tick with an instrument error, inside the safety limiter).
pub struct Tap<'a> {
    inner: &'a mut dyn Instrument,
    live: Live,
    stop: Arc<AtomicBool>,
    last_sent_s: f64,
    /// Instrument seconds per wall-clock second at most (None: as fast as it computes), and
    /// the start of the pacing (wall clock, instrument time).
    pace: Option<(f64, std::time::Instant, f64)>,
}

impl<'a> Tap<'a> {
    /// Taps `inner`; with `pace`, a simulated instrument runs at most `pace` times faster
    /// than the wall clock, so that a push can be watched as it happens.
    pub fn new(
        inner: &'a mut dyn Instrument,
        live: Live,
        stop: Arc<AtomicBool>,
        pace: Option<f64>,
    ) -> Self {
        let t0 = inner.now();
        Self {
            inner,
            live,
            stop,
            last_sent_s: f64::NEG_INFINITY,
            pace: pace.map(|p| (p, std::time::Instant::now(), t0)),
        }
    }
}

impl Instrument for Tap<'_> {
    fn capabilities(&self) -> Capabilities {
        self.inner.capabilities()
    }

    fn now(&self) -> f64 {
        self.inner.now()
    }

    fn set_stage_target(&mut self, target: [f64; 3]) -> Result<(), InstrumentError> {
        self.inner.set_stage_target(target)
    }

    fn advance(&mut self, dt: f64) -> Result<Reading, InstrumentError> {
        if self.stop.load(Ordering::SeqCst) {
            return Err(InstrumentError::Hardware("stopped by the operator".into()));
        }
        let r = self.inner.advance(dt)?;
        if let Some((pace, wall0, t0)) = self.pace {
            let due = std::time::Duration::from_secs_f64(((r.t - t0) / pace).max(0.0));
            if let Some(wait) = due.checked_sub(wall0.elapsed()) {
                std::thread::sleep(wait);
            }
        }
        if r.t - self.last_sent_s >= self.live.min_interval_s {
            self.last_sent_s = r.t;
            self.live.send(&LiveMessage::Sample {
                t_s: r.t,
                stage_m: r.stage,
                force_n: r.force,
            });
        }
        Ok(r)
    }

    fn scan(&mut self, request: &ScanRequest) -> Result<Scan, InstrumentError> {
        let s = self.inner.scan(request)?;
        self.live.send(&LiveMessage::Scan { t_s: s.t_end });
        Ok(s)
    }
}
