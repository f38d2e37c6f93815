//! [`NanonisAfm`]: the [`Instrument`] trait over the Nanonis TCP programming interface.
//!
//! | trait method | commands (one connection, serialised) |
//! |---|---|
//! | connect | `Signals.NamesGet` (the configured indices exist), `FolMe.SpeedSet` (the stage's x–y speed, custom), `ZCtrl.OnOffSet 0` (z under the driver's control) |
//! | [`set_stage_target`](Instrument::set_stage_target) | nothing on the wire: the set-point is sent with the next `advance` or `scan` |
//! | [`advance`](Instrument::advance) | `Util.AcqPeriodSet dt` (when dt changes), `FolMe.XYPosSet x y, wait 0` and `ZCtrl.ZPosSet z` (when they changed), `Signals.ValsGet [force, x, y, z], wait for newest data 1`, written in one go and answered in order |
//! | [`scan`](Instrument::scan) | `Scan.FrameSet`, `Scan.BufferSet` + `Scan.BufferGet` (refused when the pixels were coerced), `Scan.SpeedSet` (time per line N·T_px), `ZCtrl.SetpntSet` (if configured), `ZCtrl.OnOffSet 1`, `Scan.Action start`, `Scan.WaitEndOfScan`, `Scan.FrameDataGrab` of the Z channel, `ZCtrl.OnOffSet 0`, `ZCtrl.ZPosSet` (the z before), `FolMe.XYPosSet` (the centre) |
//! | failure | `ZCtrl.Withdraw` (on the same connection after an error reply, on a new one after a timeout, a malformed reply or a lost connection), then every later call fails |
//!
//! Every request asks for a reply (flag 1), so no error of the instrument goes unseen; each
//! reply is awaited at most [`DriverConfig::timeout_s`] (a frame: twice its nominal time plus
//! [`DriverConfig::frame_margin_s`]).
//!
//! **Time**: the instrument clock is the sum of the periods the driver asked for — one
//! acquisition period per `advance` (a read with *wait for newest data* returns one to two
//! periods after the call on a Nanonis, exactly one on the simulated server) and the nominal
//! 2·N_x·N_y·T_px of each frame. A real controller's acquisition period and TCP latency bound the
//! shortest useful control interval; see `docs/NANONIS.md`.

use crate::codec::{self, Body, CodecError, Fields, HEADER_LEN};
use crate::signals;
use nanopush_instrument::{
    Capabilities, Instrument, InstrumentError, Reading, Scan, ScanRequest, check_duration,
    check_target,
};
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::net::{SocketAddr, TcpStream, ToSocketAddrs};
use std::time::Duration;

/// How to reach and read a Nanonis controller. A TOML table of these keys (SI units; the
/// `capabilities` table is the instrument's, see [`Capabilities`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DriverConfig {
    /// What the instrument can do (stage range, speeds, resolutions, servo period, force
    /// range, lever stiffness N/m, tip radius m, largest frame): the controller's piezo and
    /// lever calibration, written down by the lab.
    pub capabilities: Capabilities,
    /// Longest wait for one reply, s.
    pub timeout_s: f64,
    /// Added to twice a frame's nominal time for the replies of a frame, s.
    pub frame_margin_s: f64,
    /// Signal slot (0–127) of the lever's deflection.
    pub force_signal: i32,
    /// Calibration of that signal to the normal force, N per signal unit (for a signal in V:
    /// stiffness k × deflection sensitivity, N/m × m/V).
    pub force_n_per_unit: f64,
    /// Force at signal 0, N (added after the calibration).
    pub force_offset_n: f64,
    /// Signal slots of the measured stage x, y, z (in m).
    pub position_signals: [i32; 3],
    /// Signal slot of the topography channel recorded in frames (in m).
    pub scan_channel: i32,
    /// Z-controller set-point to image at (the unit of the controller's signal), or none to
    /// keep the instrument's.
    pub scan_setpoint: Option<f32>,
    /// Largest reply body accepted, bytes.
    pub max_body_bytes: usize,
}

impl DriverConfig {
    /// The configuration that matches the simulated server's signal slots
    /// ([`crate::signals`]) for an instrument with `capabilities`: 5 s per reply, 60 s frame
    /// margin.
    pub fn simulated(capabilities: Capabilities) -> Self {
        Self {
            capabilities,
            timeout_s: 5.0,
            frame_margin_s: 60.0,
            force_signal: signals::DEFLECTION as i32,
            force_n_per_unit: signals::DEFAULT_FORCE_N_PER_VOLT,
            force_offset_n: 0.0,
            position_signals: [signals::X as i32, signals::Y as i32, signals::Z as i32],
            scan_channel: signals::Z as i32,
            scan_setpoint: None,
            max_body_bytes: codec::DEFAULT_MAX_BODY,
        }
    }

    fn check(&self) -> Result<(), InstrumentError> {
        let bad = |what: &str, v: f64, allowed: &str| {
            Err(InstrumentError::Hardware(format!(
                "driver configuration: {what} = {v}; allowed {allowed}"
            )))
        };
        if !(self.timeout_s.is_finite() && self.timeout_s > 0.0) {
            return bad("timeout_s", self.timeout_s, "a finite time > 0 s");
        }
        if !(self.frame_margin_s.is_finite() && self.frame_margin_s >= 0.0) {
            return bad(
                "frame_margin_s",
                self.frame_margin_s,
                "a finite time >= 0 s",
            );
        }
        if !(self.force_n_per_unit.is_finite() && self.force_n_per_unit != 0.0) {
            return bad(
                "force_n_per_unit",
                self.force_n_per_unit,
                "finite and not 0 N",
            );
        }
        if !self.force_offset_n.is_finite() {
            return bad("force_offset_n", self.force_offset_n, "a finite force, N");
        }
        let slots = [self.force_signal, self.scan_channel]
            .into_iter()
            .chain(self.position_signals);
        for s in slots {
            if !(0..signals::SIGNAL_COUNT as i32).contains(&s) {
                return bad("a signal slot", s.into(), "0 to 127");
            }
        }
        Ok(())
    }
}

/// The `HOST:PORT` of an instrument URL `nanonis://HOST:PORT`.
pub fn parse_url(url: &str) -> Result<&str, String> {
    let rest = url.strip_prefix("nanonis://").ok_or_else(|| {
        format!("instrument `{url}`: expected nanonis://HOST:PORT, e.g. nanonis://127.0.0.1:6501")
    })?;
    match rest.rsplit_once(':') {
        Some((host, port)) if !host.is_empty() && port.parse::<u16>().is_ok() => Ok(rest),
        _ => Err(format!(
            "instrument `{url}`: expected nanonis://HOST:PORT with a port 1–65535"
        )),
    }
}

/// What went wrong with one exchange, and whether the connection still frames messages.
struct Fault {
    message: String,
    link_ok: bool,
}

/// An AFM run by a Nanonis controller over TCP ([module docs](self) for the command mapping).
pub struct NanonisAfm {
    addr: SocketAddr,
    stream: TcpStream,
    config: DriverConfig,
    t: f64,
    acquisition: Option<f32>,
    target: Option<[f64; 3]>,
    sent: Option<[f64; 3]>,
    failed: Option<String>,
}

type Parse<'a> = Box<dyn FnOnce(&mut Fields<'_>) -> Result<Vec<f64>, CodecError> + 'a>;

fn no_returns() -> Parse<'static> {
    Box::new(|_| Ok(Vec::new()))
}

impl NanonisAfm {
    /// Connects to `addr` (`HOST:PORT`), checks the configuration against the controller's
    /// signal list, sets the Follow Me speed to the stage's x–y speed and switches the Z
    /// controller off (z then follows the driver's set-points). The clock starts at 0 s.
    pub fn connect(addr: &str, config: DriverConfig) -> Result<Self, InstrumentError> {
        config.check()?;
        let timeout = Duration::from_secs_f64(config.timeout_s);
        let sock = addr
            .to_socket_addrs()
            .map_err(|e| hw(format!("instrument address `{addr}`: {e}")))?
            .next()
            .ok_or_else(|| hw(format!("instrument address `{addr}`: no address")))?;
        let stream = TcpStream::connect_timeout(&sock, timeout)
            .map_err(|e| hw(format!("cannot connect to the Nanonis at {sock}: {e}")))?;
        let _ = stream.set_nodelay(true);
        let mut afm = Self {
            addr: sock,
            stream,
            config,
            t: 0.0,
            acquisition: None,
            target: None,
            sent: None,
            failed: None,
        };
        let names = afm.signal_names()?;
        let c = &afm.config;
        let wanted = [
            ("force_signal", c.force_signal),
            ("position_signals x", c.position_signals[0]),
            ("position_signals y", c.position_signals[1]),
            ("position_signals z", c.position_signals[2]),
            ("scan_channel", c.scan_channel),
        ];
        for (what, slot) in wanted {
            if slot as usize >= names.len() {
                return Err(hw(format!(
                    "driver configuration: {what} = {slot}, but the controller lists {} signals",
                    names.len()
                )));
            }
        }
        let speed = afm.config.capabilities.max_speed[0] as f32;
        let mut b = Body::new();
        b.f32(speed).u32(1);
        let mut off = Body::new();
        off.u32(0);
        afm.exchange(vec![
            ("FolMe.SpeedSet", b, no_returns()),
            ("ZCtrl.OnOffSet", off, no_returns()),
        ])?;
        Ok(afm)
    }

    /// The controller's signal names (`Signals.NamesGet`), index = slot.
    pub fn signal_names(&mut self) -> Result<Vec<String>, InstrumentError> {
        let mut names = Vec::new();
        let parse: Parse<'_> = Box::new(|f| {
            names = f.string_array("signals names")?;
            Ok(Vec::new())
        });
        self.exchange(vec![("Signals.NamesGet", Body::new(), parse)])?;
        Ok(names)
    }

    /// The configuration in use.
    pub fn config(&self) -> &DriverConfig {
        &self.config
    }

    /// Why the link failed, once it has (every call then fails with this).
    pub fn failure(&self) -> Option<&str> {
        self.failed.as_deref()
    }

    /// Sends the requests in one write, reads the replies in order and parses each one's
    /// return values (then its footer). On any failure the tip is withdrawn where the wire
    /// allows it and the driver stops.
    fn exchange(
        &mut self,
        requests: Vec<(&'static str, Body, Parse<'_>)>,
    ) -> Result<Vec<Vec<f64>>, InstrumentError> {
        let timeout = Duration::from_secs_f64(self.config.timeout_s);
        self.exchange_within(requests, timeout)
    }

    fn exchange_within(
        &mut self,
        requests: Vec<(&'static str, Body, Parse<'_>)>,
        timeout: Duration,
    ) -> Result<Vec<Vec<f64>>, InstrumentError> {
        if let Some(f) = &self.failed {
            return Err(hw(format!("the link to the Nanonis failed earlier: {f}")));
        }
        match self.try_exchange(requests, timeout) {
            Ok(v) => Ok(v),
            Err(fault) => Err(self.fail(fault)),
        }
    }

    fn try_exchange(
        &mut self,
        requests: Vec<(&'static str, Body, Parse<'_>)>,
        timeout: Duration,
    ) -> Result<Vec<Vec<f64>>, Fault> {
        let mut frame = Vec::new();
        for (name, body, _) in &requests {
            let bytes = codec::encode_request(name, &body.bytes, true).map_err(|e| Fault {
                message: format!("cannot encode {name}: {e}"),
                link_ok: true,
            })?;
            frame.extend_from_slice(&bytes);
        }
        let first = requests.first().map_or("", |r| r.0);
        let lost = |e: &dyn std::fmt::Display, name: &str| Fault {
            message: format!("connection lost during {name}: {e}"),
            link_ok: false,
        };
        self.stream
            .set_write_timeout(Some(timeout))
            .and_then(|()| self.stream.write_all(&frame))
            .map_err(|e| lost(&e, first))?;
        self.stream
            .set_read_timeout(Some(timeout))
            .map_err(|e| lost(&e, first))?;
        let max = self.config.max_body_bytes;
        let mut out = Vec::with_capacity(requests.len());
        // a refusal leaves the link framed: the later replies are read before it is reported
        let mut refused: Option<Fault> = None;
        for (name, _, parse) in requests {
            let read = codec::read_frame(
                &mut self.stream,
                |h: &[u8; HEADER_LEN]| codec::decode_response_header(h, max),
                |(_, n)| *n,
            );
            let ((echo, _), body) = match read {
                Ok(v) => v,
                Err(e) if e.is_timeout() => {
                    return Err(Fault {
                        message: format!(
                            "timeout: no reply to {name} within {:.3} s",
                            timeout.as_secs_f64()
                        ),
                        link_ok: false,
                    });
                }
                Err(CodecError::Io(e)) => return Err(lost(&e, name)),
                Err(e) => {
                    return Err(Fault {
                        message: format!("malformed reply to {name}: {e}"),
                        link_ok: false,
                    });
                }
            };
            if echo != name {
                return Err(Fault {
                    message: format!("malformed reply to {name}: it echoes `{echo}`"),
                    link_ok: false,
                });
            }
            if refused.is_some() {
                continue;
            }
            match parse_reply(name, &body, parse) {
                Ok(v) => out.push(v),
                Err(f) if f.link_ok => refused = Some(f),
                Err(f) => return Err(f),
            }
        }
        match refused {
            Some(f) => Err(f),
            None => Ok(out),
        }
    }

    /// Withdraws the tip where the wire allows it, stops the driver and returns the error.
    fn fail(&mut self, fault: Fault) -> InstrumentError {
        let withdraw = if fault.link_ok {
            self.withdraw_on_current()
        } else {
            self.withdraw_on_new()
        };
        let message = format!("{}; {withdraw}", fault.message);
        self.failed = Some(message.clone());
        hw(message)
    }

    fn withdraw_request() -> Vec<u8> {
        let mut b = Body::new();
        b.u32(1).i32(1000);
        codec::encode_request("ZCtrl.Withdraw", &b.bytes, true).unwrap_or_default()
    }

    fn withdraw_on_current(&mut self) -> String {
        let timeout = Duration::from_secs_f64(self.config.timeout_s);
        withdraw_over(&mut self.stream, timeout, self.config.max_body_bytes)
    }

    fn withdraw_on_new(&mut self) -> String {
        let timeout = Duration::from_secs_f64(self.config.timeout_s);
        match TcpStream::connect_timeout(&self.addr, timeout) {
            Ok(mut s) => withdraw_over(&mut s, timeout, self.config.max_body_bytes),
            Err(e) => format!("no withdraw: cannot reconnect to {} ({e})", self.addr),
        }
    }

    /// The pending set-point as requests (only the axes that changed).
    fn setpoint_requests(&self) -> Vec<(&'static str, Body, Parse<'static>)> {
        let mut out = Vec::new();
        if let Some(t) = self.target {
            let sent = self.sent;
            if sent.is_none_or(|s| s[0] != t[0] || s[1] != t[1]) {
                let mut b = Body::new();
                b.f64(t[0]).f64(t[1]).u32(0);
                out.push(("FolMe.XYPosSet", b, no_returns()));
            }
            if sent.is_none_or(|s| s[2] != t[2]) {
                let mut b = Body::new();
                b.f32(t[2] as f32);
                out.push(("ZCtrl.ZPosSet", b, no_returns()));
            }
        }
        out
    }

    fn frame_requests(&self, r: &ScanRequest) -> Vec<(&'static str, Body, Parse<'static>)> {
        let mut frame = Body::new();
        frame
            .f32(r.centre[0] as f32)
            .f32(r.centre[1] as f32)
            .f32(r.size[0] as f32)
            .f32(r.size[1] as f32)
            .f32(0.0);
        let mut buffer = Body::new();
        let [nx, ny] = r.pixels.map(|n| n as i32);
        buffer.i32(1).i32(self.config.scan_channel).i32(nx).i32(ny);
        let line = (r.pixels[0] as f64 * r.pixel_time) as f32;
        let mut speed = Body::new();
        let v = (r.size[0] / (r.pixels[0] as f64 * r.pixel_time)) as f32;
        speed.f32(v).f32(v).f32(line).f32(line).u16(2).f32(1.0);
        let buffer_get: Parse<'static> = Box::new(|f| {
            let n = f.count("number of channels")?;
            f.i32s(n, "channel indexes")?;
            Ok(vec![
                f64::from(f.i32("pixels")?),
                f64::from(f.i32("lines")?),
            ])
        });
        let mut out = vec![
            ("Scan.FrameSet", frame, no_returns()),
            ("Scan.BufferSet", buffer, no_returns()),
            ("Scan.BufferGet", Body::new(), buffer_get),
            ("Scan.SpeedSet", speed, no_returns()),
        ];
        if let Some(sp) = self.config.scan_setpoint {
            let mut b = Body::new();
            b.f32(sp);
            out.push(("ZCtrl.SetpntSet", b, no_returns()));
        }
        out
    }
}

fn hw(message: String) -> InstrumentError {
    InstrumentError::Hardware(message)
}

/// Parses a reply body: the return values, then the footer. An error footer (also one that
/// follows fewer return values than expected) is the instrument's refusal.
fn parse_reply(name: &str, body: &[u8], parse: Parse<'_>) -> Result<Vec<f64>, Fault> {
    let mut f = Fields::new(body);
    let parsed = parse(&mut f).and_then(|v| f.footer().map(|footer| (v, footer)));
    let refusal = |message: &str| Fault {
        message: format!("Nanonis error in {name}: {message}"),
        link_ok: true,
    };
    match parsed {
        Ok((v, footer)) if !footer.error => Ok(v),
        Ok((_, footer)) => Err(refusal(&footer.message)),
        Err(e) => {
            // an error reply without the return values: just the footer
            match Fields::new(body).footer() {
                Ok(footer) if footer.error => Err(refusal(&footer.message)),
                _ => Err(Fault {
                    message: format!("malformed reply to {name}: {e}"),
                    link_ok: false,
                }),
            }
        }
    }
}

/// Sends `ZCtrl.Withdraw` (wait, 1 s) over `stream` and says how it went.
fn withdraw_over(stream: &mut TcpStream, timeout: Duration, max_body: usize) -> String {
    let sent = stream
        .set_write_timeout(Some(timeout))
        .and_then(|()| stream.set_read_timeout(Some(timeout + Duration::from_secs(1))))
        .and_then(|()| stream.write_all(&NanonisAfm::withdraw_request()));
    if let Err(e) = sent {
        return format!("no withdraw: cannot send ZCtrl.Withdraw ({e})");
    }
    let reply = codec::read_frame(
        stream,
        |h: &[u8; HEADER_LEN]| codec::decode_response_header(h, max_body),
        |(_, n)| *n,
    );
    match reply {
        Ok(((name, _), body)) if name == "ZCtrl.Withdraw" => match Fields::new(&body).footer() {
            Ok(f) if !f.error => "the tip was withdrawn (ZCtrl.Withdraw acknowledged)".into(),
            Ok(f) => format!("ZCtrl.Withdraw refused: {}", f.message),
            Err(e) => format!("ZCtrl.Withdraw sent, its reply malformed: {e}"),
        },
        Ok(((name, _), _)) => format!("ZCtrl.Withdraw sent, the reply echoes `{name}`"),
        Err(e) => format!("ZCtrl.Withdraw sent, no acknowledgement: {e}"),
    }
}

impl Instrument for NanonisAfm {
    fn capabilities(&self) -> Capabilities {
        self.config.capabilities
    }

    fn now(&self) -> f64 {
        self.t
    }

    fn set_stage_target(&mut self, target: [f64; 3]) -> Result<(), InstrumentError> {
        check_target(&self.config.capabilities, target)?;
        self.target = Some(target);
        Ok(())
    }

    fn advance(&mut self, dt: f64) -> Result<Reading, InstrumentError> {
        check_duration(dt)?;
        let period = dt as f32;
        if !(period > 0.0 && period.is_finite()) {
            return Err(InstrumentError::InvalidDuration { dt });
        }
        let mut requests = Vec::new();
        if self.acquisition != Some(period) {
            let mut b = Body::new();
            b.f32(period);
            requests.push(("Util.AcqPeriodSet", b, no_returns()));
        }
        requests.extend(self.setpoint_requests());
        let c = &self.config;
        let slots = [
            c.force_signal,
            c.position_signals[0],
            c.position_signals[1],
            c.position_signals[2],
        ];
        let mut read = Body::new();
        read.i32(4).i32s(&slots).u32(1);
        let values: Parse<'static> = Box::new(|f| {
            let n = f.count("signals values size")?;
            if n != 4 {
                return Err(CodecError::BadHeader {
                    offset: 0,
                    field: "signals values size",
                    value: n as i64,
                    allowed: "4 (the values asked for)".into(),
                });
            }
            Ok(f.f32s(4, "signals values")?
                .into_iter()
                .map(f64::from)
                .collect())
        });
        requests.push(("Signals.ValsGet", read, values));
        let mut replies = self.exchange(requests)?;
        self.acquisition = Some(period);
        self.sent = self.target.or(self.sent);
        let v = replies.pop().unwrap_or_default();
        self.t += f64::from(period);
        Ok(Reading {
            t: self.t,
            stage: [v[1], v[2], v[3]],
            force: v[0] * self.config.force_n_per_unit + self.config.force_offset_n,
        })
    }

    fn scan(&mut self, request: &ScanRequest) -> Result<Scan, InstrumentError> {
        request.check(&self.config.capabilities)?;
        let z_before = self.target.or(self.sent).map(|t| t[2]);
        let mut requests = self.setpoint_requests();
        // the reply of Scan.BufferGet: after FrameSet and BufferSet
        let buffer_get = requests.len() + 2;
        requests.extend(self.frame_requests(request));
        let replies = self.exchange(requests)?;
        self.sent = self.target.or(self.sent);
        let pixels = replies.get(buffer_get).cloned().unwrap_or_default();
        let [nx, ny] = request.pixels.map(|n| n as f64);
        if pixels != [nx, ny] {
            let got = |i: usize| pixels.get(i).map_or("?".to_string(), |v| v.to_string());
            let message = format!(
                "the Nanonis set the frame to {} pixels × {} lines for a request of {nx} × {ny}: \
                 its scan module coerces pixels to a multiple of 16; ask for a multiple of 16 \
                 (controller.image_pixels)",
                got(0),
                got(1)
            );
            return Err(self.fail(Fault {
                message,
                link_ok: true,
            }));
        }
        let frame_s = 2.0 * request.duration() + self.config.frame_margin_s;
        let timeout_ms = (frame_s * 1e3).min(f64::from(i32::MAX)) as i32;
        let mut on = Body::new();
        on.u32(1);
        let mut start = Body::new();
        start.u16(0).u32(1);
        let mut wait = Body::new();
        wait.i32(timeout_ms);
        let waited: Parse<'static> = Box::new(|f| {
            let timed_out = f.u32("timeout status")?;
            f.string("file path")?;
            Ok(vec![f64::from(timed_out)])
        });
        let mut grab = Body::new();
        grab.u32(self.config.scan_channel as u32).u32(1);
        let mut data = Vec::new();
        let grabbed: Parse<'_> = Box::new(|f| {
            f.string("channel name")?;
            let rows = f.count("scan data rows")?;
            let cols = f.count("scan data columns")?;
            data = f.f32s(rows.saturating_mul(cols), "scan data")?;
            f.u32("scan direction")?;
            Ok(vec![rows as f64, cols as f64])
        });
        let frame_timeout = Duration::from_secs_f64(frame_s + self.config.timeout_s);
        let replies = self.exchange_within(
            vec![
                ("ZCtrl.OnOffSet", on, no_returns()),
                ("Scan.Action", start, no_returns()),
                ("Scan.WaitEndOfScan", wait, waited),
                ("Scan.FrameDataGrab", grab, grabbed),
            ],
            frame_timeout,
        )?;
        if replies[2].first().is_some_and(|&t| t != 0.0) {
            return Err(self.fail(Fault {
                message: format!("timeout: the frame did not end within {frame_s:.1} s"),
                link_ok: true,
            }));
        }
        if replies[3] != [ny, nx] {
            return Err(self.fail(Fault {
                message: format!(
                    "Scan.FrameDataGrab returned {:?} rows × columns for a frame of {nx} pixels \
                     × {ny} lines",
                    replies[3]
                ),
                link_ok: true,
            }));
        }
        let t_start = self.t;
        self.t += request.duration();
        // back under the driver's control: z where it was, x–y at the frame centre
        let mut off = Body::new();
        off.u32(0);
        let mut after = vec![("ZCtrl.OnOffSet", off, no_returns())];
        let z = z_before.unwrap_or(f64::NAN);
        self.target = Some([request.centre[0], request.centre[1], z]);
        self.sent = None;
        if z.is_nan() {
            self.target = None;
            let mut b = Body::new();
            b.f64(request.centre[0]).f64(request.centre[1]).u32(0);
            after.push(("FolMe.XYPosSet", b, no_returns()));
        } else {
            after.extend(self.setpoint_requests());
        }
        self.exchange(after)?;
        self.sent = self.target;
        let mut map = request.blank_map(0.0);
        map.data = data.into_iter().map(f64::from).collect();
        Ok(Scan {
            request: *request,
            t_start,
            t_end: self.t,
            map,
        })
    }
}
