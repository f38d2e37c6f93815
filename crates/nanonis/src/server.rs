//! A protocol-level Nanonis server in front of any [`Instrument`]: what the driver of this
//! crate and the vendor's own client (`nanonis_spm` on PyPI) talk to when no controller is at
//! hand. Backed by the simulated AFM it is the simulated Nanonis of `nanopush nanonis-sim`.
//!
//! It answers the commands of [`COMMANDS`] as the protocol document describes them: no reply
//! when the send-response flag is 0, the command name echoed when it is 1, and an error
//! footer for an unknown command, a malformed body or a command the instrument's state
//! refuses (e.g. `ZCtrl.ZPosSet` with the Z controller on). An error reply carries zeros and
//! empty arrays in place of the return values, so a client that parses the return values
//! before the footer (as the vendor's does) reads the footer where it is. A header that cannot
//! be framed (a bad name, a negative or absurd body size, a flag other than 0 or 1) ends the
//! connection.
//!
//! **Time** advances only through commands that wait in the protocol, by what they wait:
//! a read with *wait for newest data* = 1 (`Signals.ValGet`, `Signals.ValsGet`,
//! `FolMe.XYPosGet`) lets one acquisition period T_ap (`Util.AcqPeriodSet`) pass — the
//! protocol returns such a read T_ap to 2·T_ap after the call, the simulated one after
//! exactly T_ap; `FolMe.XYPosSet` and `ZCtrl.Withdraw` with their wait flags advance in
//! steps of T_ap until the move ends (or its timeout); a frame (`Scan.Action` start) takes
//! the instrument's frame time, and it is complete when `Scan.Action` returns (so
//! `Scan.StatusGet` reports 0 and `Scan.WaitEndOfScan` returns at once). A read with the wait
//! flag 0 returns the latest sample without moving time.
//!
//! **Follow Me**: the x–y set-point moves toward the `FolMe.XYPosSet` target by at most the
//! Follow Me speed × each elapsed period (`FolMe.SpeedSet`); `ZCtrl.ZPosSet` sets z (refused
//! while the Z controller is on). The Z controller engages feedback only during a frame (the
//! instrument's [`Instrument::scan`] runs the tapping loop); with it on outside a frame z
//! holds.
//!
//! **Signals** ([`SIGNALS`]): the deflection in volts (the lever's normal force divided by
//! [`ServerConfig::force_n_per_volt`]), X, Y, Z in m (the latest measured stage position) and
//! the bias in V. **Frames**: rectangular (width × height, pixels × lines), unrotated,
//! `Scan.BufferSet` pixels coerced to the nearest multiple of 16 as the Nanonis scan module
//! does (lines are kept); `Scan.FrameDataGrab` gives the Z
//! channel's forward image in m, row 0 at the frame's lower edge (y = centre − height/2),
//! rows in increasing y.

use crate::codec::{
    self, Body, CodecError, DEFAULT_MAX_BODY, Fields, Footer, HEADER_LEN, RequestHeader,
};
use crate::signals::{BIAS, DEFLECTION, SIGNAL_COUNT, SIGNALS, X, Y, Z};
use nanopush_instrument::{Capabilities, Instrument, Reading, Scan, ScanRequest};
use std::io::{ErrorKind, Write};
use std::net::{TcpListener, TcpStream};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

/// The commands the server answers (and the driver sends), by their protocol names.
pub const COMMANDS: &[&str] = &[
    "Bias.Set",
    "Bias.Get",
    "FolMe.XYPosSet",
    "FolMe.XYPosGet",
    "FolMe.SpeedSet",
    "FolMe.SpeedGet",
    "ZCtrl.ZPosSet",
    "ZCtrl.ZPosGet",
    "ZCtrl.OnOffSet",
    "ZCtrl.OnOffGet",
    "ZCtrl.SetpntSet",
    "ZCtrl.SetpntGet",
    "ZCtrl.StatusGet",
    "ZCtrl.LimitsGet",
    "ZCtrl.Withdraw",
    "Scan.Action",
    "Scan.StatusGet",
    "Scan.WaitEndOfScan",
    "Scan.FrameSet",
    "Scan.FrameGet",
    "Scan.BufferSet",
    "Scan.BufferGet",
    "Scan.SpeedSet",
    "Scan.SpeedGet",
    "Scan.FrameDataGrab",
    "Signals.NamesGet",
    "Signals.ValGet",
    "Signals.ValsGet",
    "Signals.CalibrGet",
    "Signals.RangeGet",
    "Util.AcqPeriodSet",
    "Util.AcqPeriodGet",
];

/// What the server does not learn from the instrument itself.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ServerConfig {
    /// Calibration of the deflection signal, N/V: the signal reads F / this.
    pub force_n_per_volt: f64,
    /// The Z controller's set-point the instrument images at (its unit: for the simulated
    /// AFM the tapping amplitude set-point A_sp, m). `ZCtrl.SetpntSet` to another value is
    /// refused: the instrument cannot change it.
    pub z_setpoint: f32,
    /// Initial acquisition period T_ap, s.
    pub acquisition_period_s: f64,
    /// Largest request body accepted, bytes.
    pub max_body: usize,
}

impl ServerConfig {
    /// Defaults: 100 nN/V, T_ap = 1 ms, bodies up to [`DEFAULT_MAX_BODY`].
    pub fn new(z_setpoint: f32) -> Self {
        Self {
            force_n_per_volt: crate::signals::DEFAULT_FORCE_N_PER_VOLT,
            z_setpoint,
            acquisition_period_s: 1e-3,
            max_body: DEFAULT_MAX_BODY,
        }
    }
}

/// The longest instrument time one waiting command may let pass, s (a `-1` "wait forever"
/// timeout is cut to this).
const MAX_WAIT_S: f64 = 60.0;

struct Frame {
    centre: [f32; 2],
    size: [f32; 2],
    angle: f32,
}

struct Buffer {
    channels: Vec<i32>,
    pixels: i32,
    lines: i32,
}

struct Speed {
    forward_time_per_line: f32,
    backward_time_per_line: f32,
    /// 0: the linear speed is kept constant when the frame changes, 1: the time per line.
    keep: u16,
    ratio: f32,
}

struct State<I> {
    inst: I,
    caps: Capabilities,
    config: ServerConfig,
    last: Option<Reading>,
    /// The set-point the instrument has, m.
    sent: [f64; 3],
    /// The x–y target of Follow Me, m.
    goal: [f64; 2],
    /// The z set-point, m.
    z: f64,
    folme_speed: f32,
    folme_custom: bool,
    z_on: bool,
    acq_period: f64,
    bias: f32,
    frame: Frame,
    buffer: Buffer,
    speed: Speed,
    scan: Option<Scan>,
    scan_unwaited: bool,
}

/// A command's failure: the text of the error footer.
type Refusal = String;

/// A server of one instrument; any number of connections share it, one command at a time.
pub struct Server<I: Instrument> {
    state: Mutex<State<I>>,
}

impl<I: Instrument + Send> Server<I> {
    /// A server in front of `inst`, its set-point taken as where the stage is at the first
    /// read; the frame starts at the centre of the stage range, 64 × 64 pixels of the Z
    /// channel, 0.5 s per line.
    pub fn new(inst: I, config: ServerConfig) -> Self {
        let caps = inst.capabilities();
        let mid = |i: usize| 0.5 * (caps.stage_range[i].min + caps.stage_range[i].max);
        let size = caps.scan_max_size.min(1e-6) as f32;
        let state = State {
            caps,
            config,
            last: None,
            sent: [f64::NAN; 3],
            goal: [f64::NAN; 2],
            z: f64::NAN,
            folme_speed: caps.max_speed[0] as f32,
            folme_custom: true,
            z_on: false,
            acq_period: config.acquisition_period_s,
            bias: 0.0,
            frame: Frame {
                centre: [mid(0) as f32, mid(1) as f32],
                size: [size; 2],
                angle: 0.0,
            },
            buffer: Buffer {
                channels: vec![Z as i32],
                pixels: 64,
                lines: 64,
            },
            speed: Speed {
                forward_time_per_line: 0.5,
                backward_time_per_line: 0.5,
                keep: 1,
                ratio: 1.0,
            },
            scan: None,
            scan_unwaited: false,
            inst,
        };
        Self {
            state: Mutex::new(state),
        }
    }

    /// The instrument back.
    pub fn into_inner(self) -> I {
        match self.state.into_inner() {
            Ok(s) => s.inst,
            Err(poisoned) => poisoned.into_inner().inst,
        }
    }

    /// Serves connections on `listener` (each on its own thread, commands serialised) until
    /// `stop` is set; polls `stop` every 20 ms.
    pub fn serve(&self, listener: &TcpListener, stop: &AtomicBool) -> std::io::Result<()> {
        listener.set_nonblocking(true)?;
        let max_body = self.lock().config.max_body;
        std::thread::scope(|scope| {
            while !stop.load(Ordering::Relaxed) {
                match listener.accept() {
                    Ok((stream, _)) => {
                        scope.spawn(move || self.connection(stream, stop, max_body));
                    }
                    Err(e) if e.kind() == ErrorKind::WouldBlock => {
                        std::thread::sleep(Duration::from_millis(20));
                    }
                    Err(e) if e.kind() == ErrorKind::Interrupted => {}
                    Err(e) => return Err(e),
                }
            }
            Ok(())
        })
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, State<I>> {
        // a handler never panics; a poisoned lock still holds a consistent instrument
        self.state.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// One connection: frames until the peer closes, a frame cannot be read, or `stop`.
    fn connection(&self, mut stream: TcpStream, stop: &AtomicBool, max_body: usize) {
        if stream.set_nonblocking(false).is_err()
            || stream
                .set_read_timeout(Some(Duration::from_millis(100)))
                .is_err()
        {
            return;
        }
        let _ = stream.set_nodelay(true);
        let mut pending: Vec<u8> = Vec::new();
        while !stop.load(Ordering::Relaxed) {
            match next_request(&mut stream, &mut pending, max_body) {
                Ok(Some((header, body))) => {
                    let reply = self.lock().handle(&header, &body);
                    if header.send_response && stream.write_all(&reply).is_err() {
                        return;
                    }
                }
                Ok(None) => {}
                Err(_) => return,
            }
        }
    }
}

/// Reads the next request into `pending` without losing bytes across read timeouts:
/// `Ok(None)` when the request is not complete yet, an error when the peer closed or the
/// header is malformed.
fn next_request(
    stream: &mut TcpStream,
    pending: &mut Vec<u8>,
    max_body: usize,
) -> Result<Option<(RequestHeader, Vec<u8>)>, CodecError> {
    use std::io::Read;
    loop {
        if pending.len() >= HEADER_LEN {
            let mut h = [0u8; HEADER_LEN];
            h.copy_from_slice(&pending[..HEADER_LEN]);
            let header = codec::decode_request_header(&h, max_body)?;
            let end = HEADER_LEN + header.body_len;
            if pending.len() >= end {
                let body = pending[HEADER_LEN..end].to_vec();
                pending.drain(..end);
                return Ok(Some((header, body)));
            }
        }
        let mut chunk = [0u8; 64 * 1024];
        match stream.read(&mut chunk) {
            Ok(0) => return Err(std::io::Error::from(ErrorKind::UnexpectedEof).into()),
            Ok(n) => pending.extend_from_slice(&chunk[..n]),
            Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => {
                return Ok(None);
            }
            Err(e) if e.kind() == ErrorKind::Interrupted => {}
            Err(e) => return Err(e.into()),
        }
    }
}

fn wait_flag(f: &mut Fields<'_>, what: &str) -> Result<bool, Refusal> {
    match f.u32(what).map_err(|e| e.to_string())? {
        0 => Ok(false),
        1 => Ok(true),
        v => Err(format!("{what} = {v}; allowed 0 or 1")),
    }
}

fn finite(v: f64, what: &str, unit: &str) -> Result<f64, Refusal> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(format!("{what} = {v} {unit}: not a finite number"))
    }
}

/// The instrument time a protocol timeout allows, s: -1 (wait forever) and anything above
/// [`MAX_WAIT_S`] become [`MAX_WAIT_S`].
fn timeout_s(ms: i32) -> Result<f64, Refusal> {
    match ms {
        -1 => Ok(MAX_WAIT_S),
        ms if ms >= 0 => Ok((f64::from(ms) / 1e3).min(MAX_WAIT_S)),
        ms => Err(format!("timeout = {ms} ms; allowed -1 (wait) or >= 0 ms")),
    }
}

impl<I: Instrument> State<I> {
    /// Executes one request and returns the whole response frame.
    fn handle(&mut self, header: &RequestHeader, body: &[u8]) -> Vec<u8> {
        let name = header.name.as_str();
        let mut f = Fields::new(body);
        let result = self.execute(name, &mut f).and_then(|returns| {
            f.end().map_err(|e| format!("{name}: {e}"))?;
            Ok(returns)
        });
        let (returns, footer) = match result {
            Ok(b) => (b.bytes, Footer::default()),
            Err(message) => (
                empty_returns(name).bytes,
                Footer {
                    error: true,
                    message,
                },
            ),
        };
        // the name passed the header's check, so it encodes
        codec::encode_response(name, &returns, &footer).unwrap_or_default()
    }

    fn reading(&mut self) -> Result<Reading, Refusal> {
        match self.last {
            Some(r) => Ok(r),
            None => self.advance(self.acq_period),
        }
    }

    /// Lets `dt` s pass: the x–y set-point follows the Follow Me target at the Follow Me
    /// speed, z is the z set-point.
    fn advance(&mut self, dt: f64) -> Result<Reading, Refusal> {
        if self.last.is_none() && self.sent[0].is_nan() {
            // the first sample: the instrument at rest where it is
            let r = self.inst.advance(dt).map_err(|e| e.to_string())?;
            self.sent = r.stage;
            self.goal = [r.stage[0], r.stage[1]];
            self.z = r.stage[2];
            self.last = Some(r);
            return Ok(r);
        }
        let step = f64::from(self.folme_speed) * dt;
        let (dx, dy) = (self.goal[0] - self.sent[0], self.goal[1] - self.sent[1]);
        let d = dx.hypot(dy);
        let xy = if d <= step {
            self.goal
        } else {
            [self.sent[0] + dx / d * step, self.sent[1] + dy / d * step]
        };
        self.send([xy[0], xy[1], self.z])?;
        let r = self.inst.advance(dt).map_err(|e| e.to_string())?;
        self.last = Some(r);
        Ok(r)
    }

    fn send(&mut self, target: [f64; 3]) -> Result<(), Refusal> {
        if target != self.sent {
            self.inst
                .set_stage_target(target)
                .map_err(|e| e.to_string())?;
            self.sent = target;
        }
        Ok(())
    }

    /// Makes sure a first sample exists (so the set-points are known).
    fn ensure_started(&mut self) -> Result<(), Refusal> {
        if self.sent[0].is_nan() {
            self.advance(self.acq_period)?;
        }
        Ok(())
    }

    fn signal(&self, index: i32, r: &Reading) -> Result<f32, Refusal> {
        let value = match usize::try_from(index) {
            Ok(DEFLECTION) => r.force / self.config.force_n_per_volt,
            Ok(X) => r.stage[0],
            Ok(Y) => r.stage[1],
            Ok(Z) => r.stage[2],
            Ok(BIAS) => f64::from(self.bias),
            Ok(i) if i < SIGNAL_COUNT => {
                return Err(format!(
                    "signal index {i} is not simulated; simulated: {}",
                    simulated_signals()
                ));
            }
            _ => {
                return Err(format!(
                    "signal index {index}: allowed 0 to {}",
                    SIGNAL_COUNT - 1
                ));
            }
        };
        Ok(value as f32)
    }

    fn execute(&mut self, name: &str, f: &mut Fields<'_>) -> Result<Body, Refusal> {
        let e = |err: CodecError| format!("{name}: {err}");
        let mut out = Body::new();
        match name {
            "Bias.Set" => {
                let v = f.f32("bias (V)").map_err(e)?;
                finite(v.into(), "bias", "V")?;
                self.bias = v;
            }
            "Bias.Get" => {
                out.f32(self.bias);
            }
            "FolMe.XYPosSet" => {
                let x = f.f64("X (m)").map_err(e)?;
                let y = f.f64("Y (m)").map_err(e)?;
                let wait = wait_flag(f, "wait end of move")?;
                self.ensure_started()?;
                nanopush_instrument::check_target(&self.caps, [x, y, self.z])
                    .map_err(|err| err.to_string())?;
                self.goal = [x, y];
                if wait {
                    self.wait_for(MAX_WAIT_S, |s, r| {
                        s.sent[..2] == s.goal[..] && {
                            let tol = 2.0 * s.caps.stage_resolution[0].max(1e-9);
                            (r.stage[0] - x).abs() <= tol && (r.stage[1] - y).abs() <= tol
                        }
                    })?;
                }
            }
            "FolMe.XYPosGet" => {
                let r = if wait_flag(f, "wait for newest data")? {
                    self.advance(self.acq_period)?
                } else {
                    self.reading()?
                };
                out.f64(r.stage[0]).f64(r.stage[1]);
            }
            "FolMe.SpeedSet" => {
                let v = f.f32("speed (m/s)").map_err(e)?;
                let custom = wait_flag(f, "custom speed")?;
                let max = self.caps.max_speed[0] as f32;
                if !(v > 0.0 && v <= max) {
                    return Err(format!(
                        "Follow Me speed {v:e} m/s: allowed (0, {max:e}] m/s (the stage's)"
                    ));
                }
                self.folme_speed = v;
                self.folme_custom = custom;
            }
            "FolMe.SpeedGet" => {
                out.f32(self.folme_speed).u32(u32::from(self.folme_custom));
            }
            "ZCtrl.ZPosSet" => {
                let z = f64::from(f.f32("Z position (m)").map_err(e)?);
                if self.z_on {
                    return Err(
                        "ZCtrl.ZPosSet: the Z controller is on; switch it off first \
                         (ZCtrl.OnOffSet 0)"
                            .into(),
                    );
                }
                self.ensure_started()?;
                nanopush_instrument::check_target(&self.caps, [self.sent[0], self.sent[1], z])
                    .map_err(|err| err.to_string())?;
                self.z = z;
            }
            "ZCtrl.ZPosGet" => {
                let r = self.reading()?;
                out.f32(r.stage[2] as f32);
            }
            "ZCtrl.OnOffSet" => {
                self.z_on = wait_flag(f, "Z-Controller status")?;
            }
            "ZCtrl.OnOffGet" => {
                out.u32(u32::from(self.z_on));
            }
            "ZCtrl.SetpntSet" => {
                let v = f.f32("Z-Controller setpoint").map_err(e)?;
                let want = self.config.z_setpoint;
                if (v - want).abs() > want.abs() * 1e-6 {
                    return Err(format!(
                        "ZCtrl.SetpntSet {v:e}: the simulated AFM images at its scenario's \
                         set-point {want:e} (the tapping amplitude set-point, m); change it in \
                         the scenario (imaging.setpoint_ratio)"
                    ));
                }
            }
            "ZCtrl.SetpntGet" => {
                out.f32(self.config.z_setpoint);
            }
            "ZCtrl.StatusGet" => {
                out.u16(if self.z_on { 2 } else { 1 });
            }
            "ZCtrl.LimitsGet" => {
                let r = self.caps.stage_range[2];
                out.f32(r.max as f32).f32(r.min as f32);
            }
            "ZCtrl.Withdraw" => {
                let wait = wait_flag(f, "wait until finished")?;
                let timeout = timeout_s(f.i32("timeout (ms)").map_err(e)?)?;
                self.ensure_started()?;
                self.z_on = false;
                let top = self.caps.stage_range[2].max;
                self.z = top;
                self.send([self.sent[0], self.sent[1], top])?;
                if wait {
                    let tol = 2.0 * self.caps.stage_resolution[2].max(1e-9);
                    self.wait_for(timeout, |_, r| (r.stage[2] - top).abs() <= tol)?;
                }
            }
            "Scan.Action" => {
                let action = f.u16("scan action").map_err(e)?;
                let _up = wait_flag(f, "scan direction")?;
                match action {
                    0 => self.start_frame()?,
                    1 => {} // the frame completed within its start
                    6 => {
                        self.goal = [
                            f64::from(self.frame.centre[0]),
                            f64::from(self.frame.centre[1]),
                        ];
                    }
                    a => {
                        return Err(format!(
                            "scan action {a}: the simulated scan completes within its start; \
                             allowed 0 (start), 1 (stop), 6 (go to centre)"
                        ));
                    }
                }
            }
            "Scan.StatusGet" => {
                out.u32(0);
            }
            "Scan.WaitEndOfScan" => {
                let timeout = timeout_s(f.i32("timeout (ms)").map_err(e)?)?;
                if self.scan_unwaited {
                    self.scan_unwaited = false;
                    out.u32(0);
                } else {
                    // nothing to wait for: the timeout passes
                    if timeout > 0.0 {
                        self.ensure_started()?;
                        self.advance(timeout)?;
                    }
                    out.u32(1);
                }
                out.string("");
            }
            "Scan.FrameSet" => {
                let v: Vec<f32> = (0..5)
                    .map(|i| f.f32(["center X", "center Y", "width", "height", "angle"][i]))
                    .collect::<Result<_, _>>()
                    .map_err(e)?;
                if v.iter().any(|x| !x.is_finite()) {
                    return Err(format!("Scan.FrameSet {v:?}: not finite"));
                }
                self.frame = Frame {
                    centre: [v[0], v[1]],
                    size: [v[2], v[3]],
                    angle: v[4],
                };
            }
            "Scan.FrameGet" => {
                let fr = &self.frame;
                out.f32(fr.centre[0])
                    .f32(fr.centre[1])
                    .f32(fr.size[0])
                    .f32(fr.size[1])
                    .f32(fr.angle);
            }
            "Scan.BufferSet" => {
                let n = f.count("number of channels").map_err(e)?;
                let channels = f.i32s(n, "channel indexes").map_err(e)?;
                let pixels = f.i32("pixels").map_err(e)?;
                let lines = f.i32("lines").map_err(e)?;
                if let Some(c) = channels
                    .iter()
                    .find(|&&c| !(0..SIGNAL_COUNT as i32).contains(&c))
                {
                    return Err(format!(
                        "channel index {c}: allowed 0 to {}",
                        SIGNAL_COUNT - 1
                    ));
                }
                let max = self.caps.scan_max_pixels as i32;
                if !(1..=max).contains(&pixels) || !(0..=max).contains(&lines) {
                    return Err(format!(
                        "pixels {pixels}, lines {lines}: allowed 1 to {max} pixels, 0 to {max} \
                         lines"
                    ));
                }
                // the scan module sends data in packages of 16 pixels
                let coerced = (((pixels + 8) / 16) * 16).clamp(16, max.max(16));
                self.buffer = Buffer {
                    channels,
                    pixels: coerced,
                    lines: if lines == 0 { coerced } else { lines },
                };
            }
            "Scan.BufferGet" => {
                let b = &self.buffer;
                out.i32(b.channels.len() as i32)
                    .i32s(&b.channels)
                    .i32(b.pixels)
                    .i32(b.lines);
            }
            "Scan.SpeedSet" => {
                let fwd_speed = f.f32("forward linear speed (m/s)").map_err(e)?;
                let bwd_speed = f.f32("backward linear speed (m/s)").map_err(e)?;
                let fwd_t = f.f32("forward time per line (s)").map_err(e)?;
                let bwd_t = f.f32("backward time per line (s)").map_err(e)?;
                let keep = f.u16("keep parameter constant").map_err(e)?;
                let ratio = f.f32("speed ratio").map_err(e)?;
                let width = self.frame.size[0];
                let (fwd, bwd) = match keep {
                    0 | 2 => (fwd_t, bwd_t),
                    1 => (width / fwd_speed, width / bwd_speed),
                    k => return Err(format!("keep parameter constant = {k}; allowed 0, 1, 2")),
                };
                for (what, v) in [("forward", fwd), ("backward", bwd), ("ratio", ratio)] {
                    if !(v.is_finite() && v > 0.0) {
                        return Err(format!("Scan.SpeedSet: {what} = {v}; allowed > 0"));
                    }
                }
                self.speed = Speed {
                    forward_time_per_line: fwd,
                    backward_time_per_line: bwd,
                    keep: match keep {
                        0 => self.speed.keep,
                        1 => 0,
                        _ => 1,
                    },
                    ratio,
                };
            }
            "Scan.SpeedGet" => {
                let s = &self.speed;
                let w = self.frame.size[0];
                out.f32(w / s.forward_time_per_line)
                    .f32(w / s.backward_time_per_line)
                    .f32(s.forward_time_per_line)
                    .f32(s.backward_time_per_line)
                    .u16(s.keep)
                    .f32(s.ratio);
            }
            "Scan.FrameDataGrab" => {
                let channel = f.u32("channel index").map_err(e)?;
                let forward = wait_flag(f, "data direction")?;
                self.frame_data(channel, forward, &mut out)?;
            }
            "Signals.NamesGet" => {
                let names: Vec<String> = (0..SIGNAL_COUNT).map(signal_name).collect();
                out.string_array(&names);
            }
            "Signals.ValGet" => {
                let index = f.i32("signal index").map_err(e)?;
                let r = self.read(f)?;
                out.f32(self.signal(index, &r)?);
            }
            "Signals.ValsGet" => {
                let n = f.count("signals indexes size").map_err(e)?;
                let indexes = f.i32s(n, "signals indexes").map_err(e)?;
                let r = self.read(f)?;
                let values = indexes
                    .iter()
                    .map(|&i| self.signal(i, &r))
                    .collect::<Result<Vec<_>, _>>()?;
                out.i32(values.len() as i32).f32s(&values);
            }
            "Signals.CalibrGet" => {
                let index = f.i32("signal index").map_err(e)?;
                let r = self.reading()?;
                self.signal(index, &r)?;
                out.f32(1.0).f32(0.0);
            }
            "Signals.RangeGet" => {
                let index = f.i32("signal index").map_err(e)?;
                let r = self.reading()?;
                self.signal(index, &r)?;
                let (lo, hi) = match usize::try_from(index) {
                    Ok(DEFLECTION) => (
                        self.caps.force_range.min / self.config.force_n_per_volt,
                        self.caps.force_range.max / self.config.force_n_per_volt,
                    ),
                    Ok(BIAS) => (-10.0, 10.0),
                    Ok(i) => (
                        self.caps.stage_range[i - X].min,
                        self.caps.stage_range[i - X].max,
                    ),
                    Err(_) => (0.0, 0.0),
                };
                out.f32(hi as f32).f32(lo as f32);
            }
            "Util.AcqPeriodSet" => {
                let v = f64::from(f.f32("acquisition period (s)").map_err(e)?);
                if !(v.is_finite() && v > 0.0 && v <= MAX_WAIT_S) {
                    return Err(format!(
                        "acquisition period {v:e} s: allowed (0, {MAX_WAIT_S}] s"
                    ));
                }
                self.acq_period = v;
            }
            "Util.AcqPeriodGet" => {
                out.f32(self.acq_period as f32);
            }
            other => {
                return Err(format!(
                    "unknown command `{other}`; this simulated Nanonis answers {}",
                    COMMANDS.join(", ")
                ));
            }
        }
        Ok(out)
    }

    /// The sample a read with a *wait for newest data* flag returns.
    fn read(&mut self, f: &mut Fields<'_>) -> Result<Reading, Refusal> {
        if wait_flag(f, "wait for newest data")? {
            self.advance(self.acq_period)
        } else {
            self.reading()
        }
    }

    /// Advances one acquisition period at a time until `done` or `timeout` s passed.
    fn wait_for(
        &mut self,
        timeout: f64,
        done: impl Fn(&Self, &Reading) -> bool,
    ) -> Result<(), Refusal> {
        let mut waited = 0.0;
        while waited < timeout {
            let r = self.advance(self.acq_period)?;
            if done(self, &r) {
                break;
            }
            waited += self.acq_period;
        }
        Ok(())
    }

    fn start_frame(&mut self) -> Result<(), Refusal> {
        if !self.z_on {
            return Err(
                "Scan.Action start: the Z controller is off; the simulated AFM images in \
                 tapping-mode feedback (ZCtrl.OnOffSet 1 first)"
                    .into(),
            );
        }
        let fr = &self.frame;
        if fr.angle != 0.0 {
            return Err(format!(
                "frame {:e} × {:e} m at {} deg: the simulated AFM scans unrotated frames \
                 (angle 0)",
                fr.size[0], fr.size[1], fr.angle
            ));
        }
        let b = &self.buffer;
        if !b.channels.contains(&(Z as i32)) {
            return Err(format!(
                "buffer channels {:?}: the simulated AFM records the Z channel ({Z}); include it",
                b.channels
            ));
        }
        let request = ScanRequest {
            centre: [f64::from(fr.centre[0]), f64::from(fr.centre[1])],
            size: [f64::from(fr.size[0]), f64::from(fr.size[1])],
            pixels: [b.pixels as usize, b.lines as usize],
            pixel_time: f64::from(self.speed.forward_time_per_line) / f64::from(b.pixels),
        };
        self.ensure_started()?;
        self.send(self.sent_with_z())?;
        let scan = self.inst.scan(&request).map_err(|e| e.to_string())?;
        // the instrument ends a frame at its centre, z where it was
        self.goal = request.centre;
        self.sent = [request.centre[0], request.centre[1], self.sent[2]];
        self.scan = Some(scan);
        self.scan_unwaited = true;
        Ok(())
    }

    fn sent_with_z(&self) -> [f64; 3] {
        [self.sent[0], self.sent[1], self.z]
    }

    fn frame_data(&self, channel: u32, forward: bool, out: &mut Body) -> Result<(), Refusal> {
        let Some(scan) = &self.scan else {
            return Err("Scan.FrameDataGrab: no frame recorded yet (Scan.Action 0 first)".into());
        };
        if channel as usize != Z || !self.buffer.channels.contains(&(Z as i32)) {
            return Err(format!(
                "channel {channel}: the simulated AFM records only the Z channel ({Z}) in \
                 frames"
            ));
        }
        if !forward {
            return Err(
                "backward data: the simulated AFM keeps the forward (trace) image only".into(),
            );
        }
        let m = &scan.map;
        let data: Vec<f32> = m.data.iter().map(|&v| v as f32).collect();
        out.string(&signal_name(Z))
            .i32(m.yres as i32)
            .i32(m.xres as i32)
            .f32s(&data)
            .u32(1);
        Ok(())
    }
}

fn signal_name(i: usize) -> String {
    SIGNALS.iter().find(|(idx, _)| *idx == i).map_or_else(
        || format!("Signal {i} (not simulated)"),
        |(_, n)| n.to_string(),
    )
}

fn simulated_signals() -> String {
    SIGNALS
        .iter()
        .map(|(i, n)| format!("{i} {n}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The return values of `name` with zeros and empty arrays: what an error reply carries
/// before its footer.
fn empty_returns(name: &str) -> Body {
    let mut b = Body::new();
    match name {
        "Bias.Get" | "ZCtrl.ZPosGet" | "ZCtrl.SetpntGet" | "Signals.ValGet"
        | "Util.AcqPeriodGet" => {
            b.f32(0.0);
        }
        "FolMe.XYPosGet" => {
            b.f64(0.0).f64(0.0);
        }
        "FolMe.SpeedGet" => {
            b.f32(0.0).u32(0);
        }
        "ZCtrl.OnOffGet" | "Scan.StatusGet" => {
            b.u32(0);
        }
        "ZCtrl.StatusGet" => {
            b.u16(0);
        }
        "ZCtrl.LimitsGet" | "Signals.CalibrGet" | "Signals.RangeGet" => {
            b.f32(0.0).f32(0.0);
        }
        "Scan.WaitEndOfScan" => {
            b.u32(1).string("");
        }
        "Scan.FrameGet" => {
            b.f32s(&[0.0; 5]);
        }
        "Scan.BufferGet" => {
            b.i32(0).i32(0).i32(0);
        }
        "Scan.SpeedGet" => {
            b.f32s(&[0.0; 4]).u16(0).f32(0.0);
        }
        "Scan.FrameDataGrab" => {
            b.string("").i32(0).i32(0).u32(0);
        }
        "Signals.NamesGet" => {
            b.string_array(&[]);
        }
        "Signals.ValsGet" => {
            b.i32(0);
        }
        _ => {}
    }
    b
}
