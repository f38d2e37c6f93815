//! Recording a session and playing it back.

use serde::{Deserialize, Serialize};

use crate::{Capabilities, Instrument, InstrumentError, Reading, Scan, ScanRequest};

/// A command sent to an instrument.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Call {
    /// [`Instrument::set_stage_target`] with the set-point x, y, z, m.
    SetStageTarget {
        /// Set-point, m.
        target_m: [f64; 3],
    },
    /// [`Instrument::advance`] by `dt_s`, s.
    Advance {
        /// Duration, s.
        dt_s: f64,
    },
    /// [`Instrument::scan`].
    Scan {
        /// The request.
        request: ScanRequest,
    },
}

impl Call {
    fn describe(&self) -> String {
        match self {
            Call::SetStageTarget { target_m } => format!(
                "set_stage_target([{:e}, {:e}, {:e}] m)",
                target_m[0], target_m[1], target_m[2]
            ),
            Call::Advance { dt_s } => format!("advance({dt_s:e} s)"),
            Call::Scan { request } => format!(
                "scan(centre [{:e}, {:e}] m, size {:e} × {:e} m, {} px × {} lines, {:e} s/px)",
                request.centre[0],
                request.centre[1],
                request.size[0],
                request.size[1],
                request.pixels[0],
                request.pixels[1],
                request.pixel_time
            ),
        }
    }
}

/// What the instrument answered.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Response {
    /// A set-point was accepted.
    Accepted,
    /// The sample of an `advance`.
    Reading(Reading),
    /// The image of a `scan`.
    Scan(Box<Scan>),
}

/// One command and its answer.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Step {
    /// The command.
    pub call: Call,
    /// The answer: a response, or the instrument's error.
    pub result: Result<Response, InstrumentError>,
}

/// The first line of a recorded session.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Header {
    nanopush_session: u32,
    capabilities: Capabilities,
    t0_s: f64,
}

/// A recorded session: the instrument's capabilities, its clock at the start, and every
/// command with its answer, in order.
///
/// As JSON lines ([`Session::to_jsonl`]): the first line is
/// `{"nanopush_session":1,"capabilities":{...},"t0_s":...}`, then one [`Step`] per line, e.g.
/// `{"call":{"advance":{"dt_s":0.01}},"result":{"Ok":{"reading":{"t":..,"stage":[..],"force":..}}}}`.
/// Units: every key names its unit or is the SI field of a documented struct (`t` s, `stage`
/// m, `force` N).
#[derive(Debug, Clone, PartialEq)]
pub struct Session {
    /// The recorded instrument's capabilities.
    pub capabilities: Capabilities,
    /// Its clock at the start, s.
    pub t0: f64,
    /// The commands and answers.
    pub steps: Vec<Step>,
}

/// A malformed session file.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("session line {line}: {message}")]
pub struct SessionError {
    /// One-based line number.
    pub line: usize,
    /// What is wrong (serde's message, with its column).
    pub message: String,
}

impl Session {
    /// The session as JSON lines (header first, one step per line, each ending in `\n`).
    pub fn to_jsonl(&self) -> String {
        let header = Header {
            nanopush_session: 1,
            capabilities: self.capabilities,
            t0_s: self.t0,
        };
        let mut out = line(&header);
        for s in &self.steps {
            out.push_str(&line(s));
        }
        out
    }

    /// Reads JSON lines written by [`Session::to_jsonl`]; blank lines are skipped. Errors
    /// name the line (and serde's column).
    pub fn from_jsonl(text: &str) -> Result<Session, SessionError> {
        let mut lines = text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty());
        let err = |line: usize, message: String| SessionError { line, message };
        let (n, first) = lines
            .next()
            .ok_or_else(|| err(1, "empty file: expected a session header".into()))?;
        let header: Header =
            serde_json::from_str(first).map_err(|e| err(n + 1, format!("header: {e}")))?;
        if header.nanopush_session != 1 {
            return Err(err(
                n + 1,
                format!(
                    "session format {} is not supported (allowed: 1)",
                    header.nanopush_session
                ),
            ));
        }
        let steps = lines
            .map(|(i, l)| serde_json::from_str::<Step>(l).map_err(|e| err(i + 1, e.to_string())))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Session {
            capabilities: header.capabilities,
            t0: header.t0_s,
            steps,
        })
    }
}

fn line<T: Serialize>(value: &T) -> String {
    // Plain structs of numbers, strings and enums always serialize.
    let mut s = serde_json::to_string(value).unwrap_or_else(|e| format!("{{\"error\":\"{e}\"}}"));
    s.push('\n');
    s
}

/// An [`Instrument`] that records every command and answer of the instrument it wraps.
#[derive(Debug, Clone)]
pub struct Recorder<I: Instrument> {
    inner: I,
    session: Session,
}

impl<I: Instrument> Recorder<I> {
    /// Starts recording `inner` (its capabilities and clock are taken now).
    pub fn new(inner: I) -> Self {
        let session = Session {
            capabilities: inner.capabilities(),
            t0: inner.now(),
            steps: Vec::new(),
        };
        Self { inner, session }
    }

    /// The session so far.
    pub fn session(&self) -> &Session {
        &self.session
    }

    /// The wrapped instrument.
    pub fn inner(&self) -> &I {
        &self.inner
    }

    /// Stops recording: the instrument and the session.
    pub fn into_parts(self) -> (I, Session) {
        (self.inner, self.session)
    }

    fn log<T>(
        &mut self,
        call: Call,
        result: Result<T, InstrumentError>,
        wrap: impl Fn(&T) -> Response,
    ) -> Result<T, InstrumentError> {
        self.session.steps.push(Step {
            call,
            result: result.as_ref().map(&wrap).map_err(Clone::clone),
        });
        result
    }
}

impl<I: Instrument> Instrument for Recorder<I> {
    fn capabilities(&self) -> Capabilities {
        self.inner.capabilities()
    }
    fn now(&self) -> f64 {
        self.inner.now()
    }
    fn set_stage_target(&mut self, target: [f64; 3]) -> Result<(), InstrumentError> {
        let r = self.inner.set_stage_target(target);
        self.log(Call::SetStageTarget { target_m: target }, r, |_| {
            Response::Accepted
        })
    }
    fn advance(&mut self, dt: f64) -> Result<Reading, InstrumentError> {
        let r = self.inner.advance(dt);
        self.log(Call::Advance { dt_s: dt }, r, |r| Response::Reading(*r))
    }
    fn scan(&mut self, request: &ScanRequest) -> Result<Scan, InstrumentError> {
        let r = self.inner.scan(request);
        self.log(Call::Scan { request: *request }, r, |s| {
            Response::Scan(Box::new(s.clone()))
        })
    }
}

/// An [`Instrument`] that plays a recorded [`Session`] back: each command must equal the next
/// recorded one (exactly: JSON round-trips f64 exactly), and gets the recorded answer. An
/// out-of-script command is [`InstrumentError::ReplayMismatch`] naming the step index; one
/// past the end is [`InstrumentError::ReplayExhausted`].
#[derive(Debug, Clone)]
pub struct Replay {
    session: Session,
    next: usize,
    now: f64,
}

impl Replay {
    /// Plays `session` from its first step.
    pub fn new(session: Session) -> Self {
        let now = session.t0;
        Self {
            session,
            next: 0,
            now,
        }
    }

    /// Steps not yet played.
    pub fn remaining(&self) -> usize {
        self.session.steps.len() - self.next
    }

    fn play(&mut self, call: Call) -> Result<Response, InstrumentError> {
        let step = self.next;
        let Some(recorded) = self.session.steps.get(step) else {
            return Err(InstrumentError::ReplayExhausted {
                step,
                len: self.session.steps.len(),
                got: call.describe(),
            });
        };
        if recorded.call != call {
            return Err(InstrumentError::ReplayMismatch {
                step,
                expected: recorded.call.describe(),
                got: call.describe(),
            });
        }
        self.next += 1;
        let result = recorded.result.clone();
        match &result {
            Ok(Response::Reading(r)) => self.now = r.t,
            Ok(Response::Scan(s)) => self.now = s.t_end,
            _ => {}
        }
        result
    }

    fn wrong(&self, expected: &str, got: &Response) -> InstrumentError {
        InstrumentError::ReplayMismatch {
            step: self.next.saturating_sub(1),
            expected: expected.into(),
            got: format!("a recorded {got:?}"),
        }
    }
}

impl Instrument for Replay {
    fn capabilities(&self) -> Capabilities {
        self.session.capabilities
    }
    fn now(&self) -> f64 {
        self.now
    }
    fn set_stage_target(&mut self, target: [f64; 3]) -> Result<(), InstrumentError> {
        match self.play(Call::SetStageTarget { target_m: target })? {
            Response::Accepted => Ok(()),
            other => Err(self.wrong("an accepted set-point", &other)),
        }
    }
    fn advance(&mut self, dt: f64) -> Result<Reading, InstrumentError> {
        match self.play(Call::Advance { dt_s: dt })? {
            Response::Reading(r) => Ok(r),
            other => Err(self.wrong("a reading", &other)),
        }
    }
    fn scan(&mut self, request: &ScanRequest) -> Result<Scan, InstrumentError> {
        match self.play(Call::Scan { request: *request })? {
            Response::Scan(s) => Ok(*s),
            other => Err(self.wrong("a scan", &other)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::SafetyLimits;
    use crate::test_double::{Spring, limits};

    fn script<I: Instrument>(inst: &mut I) -> Vec<Result<String, InstrumentError>> {
        let mut out = Vec::new();
        for k in 0..30 {
            let z = 5.2e-6 - k as f64 * 10e-9;
            out.push(inst.set_stage_target([1e-5, 2e-5, z]).map(|_| "ok".into()));
            out.push(inst.advance(1e-2).map(|r| format!("{r:?}")));
        }
        let req = ScanRequest::square([1e-5, 2e-5], 1e-6, 8, 1e-3);
        out.push(inst.scan(&req).map(|s| format!("{s:?}")));
        out.push(inst.advance(-1.0).map(|r| format!("{r:?}")));
        out
    }

    /// Record a session through the safety wrapper (it trips once), write it as JSON lines,
    /// read it back and replay the same script: every answer, error and the clock are equal.
    #[test]
    fn replay_round_trips_a_recorded_session_exactly() {
        let spring = Spring::new(5e-6, 10.0);
        let lim = limits(&spring);
        let mut rec = Recorder::new(SafetyLimits::new(spring, lim));
        let live = script(&mut rec);
        assert!(
            live.iter()
                .any(|r| matches!(r, Err(InstrumentError::SafetyViolation { .. }))),
            "the script should trip the force limit"
        );
        let t_live = rec.now();
        let (_, session) = rec.into_parts();
        let text = session.to_jsonl();
        assert_eq!(text.lines().count(), session.steps.len() + 1);
        let back = Session::from_jsonl(&text).unwrap();
        assert_eq!(back, session);
        let mut replay = Replay::new(back);
        assert_eq!(script(&mut replay), live);
        assert_eq!(replay.now(), t_live);
        assert_eq!(replay.remaining(), 0);
    }

    #[test]
    fn out_of_script_commands_name_the_step() {
        let mut rec = Recorder::new(Spring::new(5e-6, 10.0));
        rec.set_stage_target([1e-5, 1e-5, 6e-6]).unwrap();
        rec.advance(1e-2).unwrap();
        let (_, session) = rec.into_parts();
        let mut replay = Replay::new(session);
        replay.set_stage_target([1e-5, 1e-5, 6e-6]).unwrap();
        let e = replay.advance(2e-2).unwrap_err();
        assert!(
            matches!(e, InstrumentError::ReplayMismatch { step: 1, .. }),
            "{e}"
        );
        assert!(e.to_string().contains("replay step 1"), "{e}");
        replay.advance(1e-2).unwrap();
        let e = replay.advance(1e-2).unwrap_err();
        assert!(matches!(
            e,
            InstrumentError::ReplayExhausted {
                step: 2,
                len: 2,
                ..
            }
        ));
    }

    #[test]
    fn malformed_session_lines_are_named() {
        let mut rec = Recorder::new(Spring::new(5e-6, 10.0));
        rec.advance(1e-2).unwrap();
        let text = rec.session().to_jsonl().replace("dt_s", "dt");
        let e = Session::from_jsonl(&text).unwrap_err();
        assert_eq!(e.line, 2, "{e}");
        assert!(
            Session::from_jsonl("")
                .unwrap_err()
                .to_string()
                .contains("line 1")
        );
    }
}
