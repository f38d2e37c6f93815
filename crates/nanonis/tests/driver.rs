//! The driver against the server of a known instrument: what the controller commands reaches
//! the instrument, what the instrument measures comes back (through the protocol's f32 and
//! the deflection calibration), and every failure of the link ends with a withdraw.

mod common;

use common::{Spring, caps, raw_call, with_server};
use nanopush_instrument::{Instrument, ScanRequest};
use nanopush_nanonis::codec::{self, Body, Fields};
use nanopush_nanonis::{DriverConfig, NanonisAfm};
use std::io::{Read, Write};
use std::net::{TcpListener, TcpStream};

fn connect(addr: std::net::SocketAddr) -> NanonisAfm {
    NanonisAfm::connect(&addr.to_string(), DriverConfig::simulated(caps())).expect("connects")
}

#[test]
fn set_points_and_readings_cross_the_wire() {
    let start = [1e-6, 2e-6, 49.9e-6];
    let (spring, readings) = with_server(Spring::at(start), |addr| {
        let mut afm = connect(addr);
        let r0 = afm.advance(1e-3).unwrap();
        afm.set_stage_target([1.5e-6, 2.5e-6, 49.8e-6]).unwrap();
        let r1 = afm.advance(1e-3).unwrap();
        let r2 = afm.advance(2e-3).unwrap();
        (r0, r1, r2, afm.now())
    });
    let (r0, r1, r2, now) = readings;
    // the spring's force F = k_c·(surface − z) = 0.5 N/m × 100 nm, then 200 nm (z is set
    // at once)
    // (z crosses the wire as f32: within k_c × 10 pm)
    assert!((r0.force - 0.5 * 0.1e-6).abs() < 5e-12, "{r0:?}");
    assert!((r1.force - 0.5 * 0.2e-6).abs() < 5e-12, "{r1:?}");
    // x–y follow the target at the Follow Me speed (the stage's 10 µm/s): 10 nm along the
    // diagonal after 1 ms, 30 nm after 3 ms; positions as f32 (relative 6e-8)
    let close = |got: f64, want: f64| (got - want).abs() <= want.abs() * 1e-7;
    let d = 10e-9 / 2f64.sqrt();
    assert!(
        close(r1.stage[0], 1e-6 + d) && close(r1.stage[1], 2e-6 + d),
        "{r1:?}"
    );
    assert!(
        close(r2.stage[0], 1e-6 + 3.0 * d) && close(r2.stage[1], 2e-6 + 3.0 * d),
        "{r2:?}"
    );
    assert!(close(r1.stage[2], 49.8e-6), "{r1:?}");
    // the instrument's clock and the driver's: 1 + 1 + 2 ms (f32 periods)
    assert!(
        (now - 4e-3).abs() < 1e-9 && (spring.t - now).abs() < 1e-12,
        "{now} {}",
        spring.t
    );
    // one set-point per advance while the ramp runs, none before the first move
    assert_eq!(spring.targets_set, 2);
}

#[test]
fn a_frame_comes_back_pixel_for_pixel() {
    let (spring, scan) = with_server(Spring::at([0.0, 0.0, 52e-6]), |addr| {
        let mut afm = connect(addr);
        afm.advance(1e-3).unwrap();
        let req = ScanRequest::square([3e-6, -2e-6], 2e-6, 32, 1e-3);
        let scan = afm.scan(&req).unwrap();
        let after = afm.advance(1e-3).unwrap();
        (scan, after)
    });
    let (scan, after) = scan;
    let m = &scan.map;
    assert_eq!((m.xres, m.yres), (32, 32));
    assert!((m.xoff - 2e-6).abs() < 1e-15 && (m.yoff + 3e-6).abs() < 1e-15);
    // the instrument's plane 0.01·x at every pixel centre, through f32
    for i in 0..32 {
        for j in 0..32 {
            let (x, _) = m.pixel_centre(i, j);
            let v = m.get(i, j).unwrap();
            assert!(
                (v - 0.01 * x).abs() < 1e-12,
                "pixel ({i}, {j}): {v} vs {}",
                0.01 * x
            );
        }
    }
    // nominal time 2·N²·T_px = 2.048 s, on both clocks
    assert!((scan.t_end - scan.t_start - 2.048).abs() < 1e-6);
    assert!(
        (spring.t - (1e-3 + 2.048 + 1e-3)).abs() < 1e-5,
        "{}",
        spring.t
    );
    // afterwards: the frame centre, z as before
    assert!((after.stage[0] - 3e-6).abs() < 1e-12 && (after.stage[2] - 52e-6).abs() < 1e-11);
}

/// A local scan of a few lines (a rectangular frame, as the controller's `locate = "lines"`
/// asks): width × height and pixels × lines go through Scan.FrameSet and Scan.BufferSet and the
/// frame comes back with as many rows as lines.
#[test]
fn a_local_scan_of_a_few_lines_comes_back_as_asked() {
    let (spring, scan) = with_server(Spring::at([0.0, 0.0, 52e-6]), |addr| {
        let mut afm = connect(addr);
        afm.advance(1e-3).unwrap();
        let req = ScanRequest {
            centre: [1e-6, 2e-6],
            size: [1.0e-6, 0.7e-6],
            pixels: [32, 8],
            pixel_time: 1e-3,
        };
        afm.scan(&req).unwrap()
    });
    let m = &scan.map;
    assert_eq!((m.xres, m.yres), (32, 8));
    assert!((m.xreal - 1.0e-6).abs() < 1e-12 && (m.yreal - 0.7e-6).abs() < 1e-12);
    assert!((m.xoff - 0.5e-6).abs() < 1e-12 && (m.yoff - 1.65e-6).abs() < 1e-12);
    for i in 0..8 {
        for j in 0..32 {
            let (x, _) = m.pixel_centre(i, j);
            assert!((m.get(i, j).unwrap() - 0.01 * x).abs() < 1e-12);
        }
    }
    // 2·32·8·1 ms
    assert!((scan.t_end - scan.t_start - 0.512).abs() < 1e-6);
    assert!((spring.t - (1e-3 + 0.512)).abs() < 1e-5, "{}", spring.t);
}

#[test]
fn pixels_the_scan_module_would_coerce_are_refused_by_name() {
    let (_, err) = with_server(Spring::at([0.0, 0.0, 52e-6]), |addr| {
        let mut afm = connect(addr);
        afm.advance(1e-3).unwrap();
        let req = ScanRequest::square([0.0, 0.0], 2e-6, 50, 1e-4);
        afm.scan(&req).unwrap_err().to_string()
    });
    assert!(
        err.contains("multiple of 16") && err.contains("48 pixels × 50 lines"),
        "{err}"
    );
    assert!(err.contains("withdrawn"), "{err}");
}

#[test]
fn an_error_frame_mid_run_withdraws_the_tip_and_stops_the_driver() {
    let (spring, (err, later)) = with_server(Spring::at([0.0, 0.0, 49.9e-6]), |addr| {
        let mut afm = connect(addr);
        afm.advance(1e-3).unwrap();
        // another client switches the Z controller on: the driver's next z set-point is
        // refused by the instrument (ZCtrl.ZPosSet needs it off)
        let mut other = TcpStream::connect(addr).unwrap();
        let mut on = Body::new();
        on.u32(1);
        raw_call(
            &mut other,
            &codec::encode_request("ZCtrl.OnOffSet", &on.bytes, true).unwrap(),
        )
        .unwrap();
        afm.set_stage_target([0.0, 0.0, 49.0e-6]).unwrap();
        let err = afm.advance(1e-3).unwrap_err();
        let later = afm.advance(1e-3).unwrap_err();
        (err, later)
    });
    let text = err.to_string();
    assert!(
        text.contains("Nanonis error in ZCtrl.ZPosSet")
            && text.contains("the Z controller is on")
            && text.contains("the tip was withdrawn"),
        "{text}"
    );
    assert!(later.to_string().contains("failed earlier"), "{later}");
    // withdrawn: z at the top of the range (100 µm), not the refused 49 µm
    assert_eq!(spring.target[2], 100e-6);
}

/// A proxy that forwards the first connection for `budget` bytes of replies and then cuts
/// it; later connections are forwarded whole (the withdraw's new connection).
fn cutting_proxy(server: std::net::SocketAddr, budget: usize) -> std::net::SocketAddr {
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = listener.local_addr().unwrap();
    std::thread::spawn(move || {
        for (n, client) in listener.incoming().enumerate() {
            let Ok(client) = client else { return };
            let Ok(upstream) = TcpStream::connect(server) else {
                return;
            };
            let limit = if n == 0 { budget } else { usize::MAX };
            let (mut c_in, mut u_out) =
                (client.try_clone().unwrap(), upstream.try_clone().unwrap());
            std::thread::spawn(move || {
                let _ = std::io::copy(&mut c_in, &mut u_out);
            });
            std::thread::spawn(move || {
                let (mut up, mut down) = (upstream, client);
                let mut sent = 0;
                let mut buf = [0u8; 4096];
                while let Ok(k) = up.read(&mut buf) {
                    if k == 0 {
                        break;
                    }
                    let k = k.min(limit - sent);
                    if down.write_all(&buf[..k]).is_err() {
                        break;
                    }
                    sent += k;
                    if sent >= limit {
                        break;
                    }
                }
                let _ = down.shutdown(std::net::Shutdown::Both);
                let _ = up.shutdown(std::net::Shutdown::Both);
            });
        }
    });
    addr
}

#[test]
fn a_lost_connection_withdraws_over_a_new_one() {
    let (spring, err) = with_server(Spring::at([0.0, 0.0, 49.9e-6]), |addr| {
        // the connect's replies take about 2.6 kB (the 128 signal names); cut in a later reply
        let proxy = cutting_proxy(addr, 5000);
        let mut afm = connect(proxy);
        let mut err = None;
        for k in 0..100 {
            let z = 49.9e-6 - k as f64 * 1e-9;
            afm.set_stage_target([0.0, 0.0, z]).unwrap();
            if let Err(e) = afm.advance(1e-3) {
                err = Some(e);
                break;
            }
        }
        err.expect("the cut ends the run")
    });
    let text = err.to_string();
    assert!(
        text.starts_with("instrument: connection lost during")
            && text.contains("the tip was withdrawn"),
        "{text}"
    );
    assert_eq!(spring.target[2], 100e-6);
}

#[test]
fn a_silent_instrument_times_out_by_name() {
    // a server that reads and never answers
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = listener.local_addr().unwrap();
    std::thread::spawn(move || {
        let mut held = Vec::new();
        for s in listener.incoming().flatten() {
            held.push(s);
        }
    });
    let mut config = DriverConfig::simulated(caps());
    config.timeout_s = 0.2;
    let err = match NanonisAfm::connect(&addr.to_string(), config) {
        Ok(_) => panic!("connected to a silent server"),
        Err(e) => e,
    };
    let text = err.to_string();
    assert!(
        text.contains("timeout: no reply to Signals.NamesGet within 0.200 s")
            && text.contains("no acknowledgement"),
        "{text}"
    );
}

#[test]
fn a_reply_declaring_an_absurd_body_is_refused_before_it_is_read() {
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = listener.local_addr().unwrap();
    std::thread::spawn(move || {
        for mut s in listener.incoming().flatten() {
            let mut req = [0u8; 40];
            if s.read_exact(&mut req).is_err() {
                continue;
            }
            let mut reply = req[..32].to_vec();
            reply.extend_from_slice(&i32::MAX.to_be_bytes());
            reply.extend_from_slice(&[0; 4]);
            let _ = s.write_all(&reply);
        }
    });
    let err = match NanonisAfm::connect(&addr.to_string(), DriverConfig::simulated(caps())) {
        Ok(_) => panic!("accepted an absurd reply"),
        Err(e) => e.to_string(),
    };
    assert!(
        err.contains("malformed reply to Signals.NamesGet")
            && err.contains("body size = 2147483647"),
        "{err}"
    );
}

#[test]
fn unknown_commands_and_bad_bodies_get_the_error_footer() {
    with_server(Spring::at([0.0, 0.0, 60e-6]), |addr| {
        let mut s = TcpStream::connect(addr).unwrap();
        let (name, body) = raw_call(
            &mut s,
            &codec::encode_request("Foo.Bar", &[], true).unwrap(),
        )
        .unwrap();
        assert_eq!(name, "Foo.Bar");
        let footer = Fields::new(&body).footer().unwrap();
        assert!(footer.error && footer.message.contains("unknown command `Foo.Bar`"));
        // a truncated body: one byte of a 4-byte argument, zeros in place of the return value
        let (_, body) = raw_call(
            &mut s,
            &codec::encode_request("Signals.ValGet", &[0], true).unwrap(),
        )
        .unwrap();
        let mut f = Fields::new(&body);
        assert_eq!(f.f32("value").unwrap(), 0.0);
        let footer = f.footer().unwrap();
        assert!(
            footer.error && footer.message.contains("body byte offset 0"),
            "{footer:?}"
        );
        // flag 0: executed, no reply; the next reply is the next request's
        let mut bias = Body::new();
        bias.f32(0.25);
        s.write_all(&codec::encode_request("Bias.Set", &bias.bytes, false).unwrap())
            .unwrap();
        let (name, body) = raw_call(
            &mut s,
            &codec::encode_request("Bias.Get", &[], true).unwrap(),
        )
        .unwrap();
        assert_eq!(name, "Bias.Get");
        assert_eq!(Fields::new(&body).f32("bias").unwrap(), 0.25);
    });
}
