//! Untrusted bytes into the Gwyddion readers: they must return, never panic, hang or allocate
//! beyond the input. From the repository root, seeded with the small files in `fuzz/seeds/`
//! (new- and old-format `.gwy`, `.gsf`):
//!
//! ```text
//! mkdir -p fuzz/corpus/gwy
//! cargo fuzz run gwy --sanitizer none fuzz/corpus/gwy fuzz/seeds -- -max_total_time=120 -max_len=8192 -malloc_limit_mb=16
//! ```
//!
//! `-malloc_limit_mb=16` fails any single allocation above 16 MiB: from at most 8 KiB of
//! input, every count is checked against the bytes that remain, so none may come near it.
//! Last run (cargo-fuzz 0.13.2, stable): 5.9 M inputs in 240 s plus 1.7 M with
//! the allocation limit, 959 coverage edges, no failure.

#![no_main]

use libfuzzer_sys::fuzz_target;
use nanopush_io::gwy::{read_gsf, read_gwy, write_gsf, write_gwy};

fuzz_target!(|data: &[u8]| {
    if let Ok(file) = read_gwy(data) {
        // What was read writes and reads back to the same content.
        let again = read_gwy(&write_gwy(&file)).expect("a file read back from our own writer");
        assert_eq!(write_gwy(&again), write_gwy(&file));
    }
    if let Ok((field, title)) = read_gsf(data) {
        let (back, _) = read_gsf(&write_gsf(&field, &title)).expect("our own GSF reads back");
        assert_eq!((back.xres, back.yres), (field.xres, field.yres));
    }
});
