//! A test instrument and a server of it on a loopback port.
#![allow(dead_code)]

use nanopush_instrument::{
    Capabilities, Instrument, InstrumentError, Range, Reading, Scan, ScanRequest, check_duration,
    check_target,
};
use nanopush_nanonis::server::{Server, ServerConfig};
use std::net::{SocketAddr, TcpListener};
use std::sync::atomic::{AtomicBool, Ordering};

/// An ideal stage (the reading is the set-point) over a linear spring surface at
/// `surface_z`: F = k_c·max(0, surface_z − z). Its frames are a plane of slope 0.01 in x
/// (height = 0.01·x), so every pixel's value is known in closed form.
#[derive(Debug, Clone)]
pub struct Spring {
    pub surface_z: f64,
    pub stiffness: f64,
    pub target: [f64; 3],
    pub t: f64,
    pub targets_set: usize,
}

impl Spring {
    pub fn at(target: [f64; 3]) -> Self {
        Self {
            surface_z: 50e-6,
            stiffness: 0.5,
            target,
            t: 0.0,
            targets_set: 0,
        }
    }
}

pub fn caps() -> Capabilities {
    Capabilities {
        stage_range: [Range {
            min: -100e-6,
            max: 100e-6,
        }; 3],
        max_speed: [10e-6; 3],
        stage_resolution: [1e-10; 3],
        servo_period: 1e-4,
        force_range: Range {
            min: -1e-6,
            max: 1e-6,
        },
        force_resolution: 1e-12,
        lever_stiffness: 16.9,
        tip_radius: 20e-9,
        scan_max_size: 10e-6,
        scan_max_pixels: 512,
    }
}

impl Instrument for Spring {
    fn capabilities(&self) -> Capabilities {
        caps()
    }
    fn now(&self) -> f64 {
        self.t
    }
    fn set_stage_target(&mut self, target: [f64; 3]) -> Result<(), InstrumentError> {
        check_target(&self.capabilities(), target)?;
        self.target = target;
        self.targets_set += 1;
        Ok(())
    }
    fn advance(&mut self, dt: f64) -> Result<Reading, InstrumentError> {
        check_duration(dt)?;
        self.t += dt;
        Ok(Reading {
            t: self.t,
            stage: self.target,
            force: self.stiffness * (self.surface_z - self.target[2]).max(0.0),
        })
    }
    fn scan(&mut self, request: &ScanRequest) -> Result<Scan, InstrumentError> {
        request.check(&self.capabilities())?;
        let t_start = self.t;
        self.t += request.duration();
        let mut map = request.blank_map(0.0);
        let n = map.xres;
        for i in 0..map.yres {
            for j in 0..n {
                let (x, _) = map.pixel_centre(i, j);
                map.data[i * n + j] = 0.01 * x;
            }
        }
        self.target = [request.centre[0], request.centre[1], self.target[2]];
        Ok(Scan {
            request: *request,
            t_start,
            t_end: self.t,
            map,
        })
    }
}

/// The Z-controller set-point of the test server.
pub const SETPOINT: f32 = 9e-9;

/// Serves `inst` on a free loopback port while `body` runs with the address; returns the
/// instrument afterwards.
pub fn with_server<I: Instrument + Send, T>(inst: I, body: impl FnOnce(SocketAddr) -> T) -> (I, T) {
    let listener = TcpListener::bind("127.0.0.1:0").expect("a free port");
    let addr = listener.local_addr().expect("address");
    let server = Server::new(inst, ServerConfig::new(SETPOINT));
    let stop = AtomicBool::new(false);
    /// Stops the server also when the test body panics.
    struct StopOnDrop<'a>(&'a AtomicBool);
    impl Drop for StopOnDrop<'_> {
        fn drop(&mut self) {
            self.0.store(true, Ordering::Relaxed);
        }
    }
    let out = std::thread::scope(|s| {
        let h = s.spawn(|| server.serve(&listener, &stop));
        let out = {
            let _stop = StopOnDrop(&stop);
            body(addr)
        };
        h.join().expect("server thread").expect("server runs");
        out
    });
    (server.into_inner(), out)
}

/// Sends raw bytes and reads one reply frame (header and body), or `None` when the server
/// closed the connection without a reply.
pub fn raw_call(stream: &mut std::net::TcpStream, request: &[u8]) -> Option<(String, Vec<u8>)> {
    use std::io::Write;
    stream.write_all(request).ok()?;
    stream
        .set_read_timeout(Some(std::time::Duration::from_secs(5)))
        .ok()?;
    let ((name, _), body) = nanopush_nanonis::codec::read_frame(
        stream,
        |h| nanopush_nanonis::codec::decode_response_header(h, 1 << 24),
        |(_, n)| *n,
    )
    .ok()?;
    Some((name, body))
}
