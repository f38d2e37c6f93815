//! One module per subcommand.

pub mod analyze;
pub mod approach;
pub mod check;
pub mod dataset;
pub mod demo;
pub mod detect;
pub mod figures;
pub mod forces;
pub mod image;
pub mod push;
pub mod scenario;
pub mod simulate;
pub mod steady;
pub mod sweep;

/// "1 particle", "2 particles": a count with its noun in the right number (English `s` plural).
pub fn counted(n: usize, noun: &str) -> String {
    if n == 1 {
        format!("1 {noun}")
    } else {
        format!("{n} {noun}s")
    }
}
