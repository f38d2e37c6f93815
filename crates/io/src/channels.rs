//! Choosing the height channels of a multi-channel scan file by title: the channel a user
//! names, or the height (topography) channel, as a trace/retrace pair when the file holds
//! both scan directions.

use nanopush_image::HeightMap;

/// The channels to detect particles in: one, or the trace and the retrace of the same
/// quantity over the same frame. Each is (title, map).
#[derive(Debug, Clone, PartialEq)]
pub struct HeightChannels {
    /// The trace (forward) channel, or the only one.
    pub trace: (String, HeightMap),
    /// The retrace (backward) channel of the same quantity and frame, when the file has it
    /// and no single channel was asked for.
    pub retrace: Option<(String, HeightMap)>,
}

impl HeightChannels {
    /// The titles, trace first.
    pub fn titles(&self) -> Vec<&str> {
        std::iter::once(self.trace.0.as_str())
            .chain(self.retrace.as_ref().map(|r| r.0.as_str()))
            .collect()
    }
}

/// Why no channel could be chosen.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ChannelError {
    /// The file has no channel.
    #[error("the file holds no data channel")]
    Empty,
    /// The asked channel is neither an index nor a title of the file.
    #[error(
        "channel `{asked}`: no such channel; allowed a 0-based index below {} or one of the titles {titles:?}",
        titles.len()
    )]
    NoSuchChannel {
        /// What was asked.
        asked: String,
        /// The file's titles, in channel order.
        titles: Vec<String>,
    },
    /// Several channels, none of them titled as a height or topography channel.
    #[error(
        "no height channel (a title with the word `height`, `topography`, `topo`, `z` or `zsensor`) among {titles:?}; name one by index or title"
    )]
    NoHeightChannel {
        /// The file's titles, in channel order.
        titles: Vec<String>,
    },
}

/// Scan direction read from a title.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Direction {
    Trace,
    Retrace,
    Unknown,
}

/// Words that mark the backward and the forward direction in instruments' channel titles
/// (`HeightRetrace`, `Height (retrace)`, `Topography backward`, `Z Fwd`, ...), backward first
/// because `retrace` contains `trace`.
const BACKWARD: [&str; 4] = ["retrace", "backward", "bwd", "reverse"];
const FORWARD: [&str; 3] = ["trace", "forward", "fwd"];

/// (direction, the title without its direction word, lower case, letters and digits only).
fn parse_title(title: &str) -> (Direction, String) {
    let lower = title.to_lowercase();
    let key = |s: &str| -> String { s.chars().filter(|c| c.is_alphanumeric()).collect() };
    for (words, direction) in [
        (&BACKWARD[..], Direction::Retrace),
        (&FORWARD[..], Direction::Trace),
    ] {
        if let Some(w) = words.iter().find(|w| lower.contains(*w)) {
            return (direction, key(&lower.replacen(w, " ", 1)));
        }
    }
    (Direction::Unknown, key(&lower))
}

/// Whether a title names a height (topography) channel: its words, split at case changes and
/// non-letters, include `height`, `topography`, `topo`, `z` or `zsensor`.
fn is_height(title: &str) -> bool {
    let mut words: Vec<String> = Vec::new();
    let mut current = String::new();
    let mut prev_lower = false;
    for c in title.chars() {
        if (!c.is_alphanumeric() || (c.is_uppercase() && prev_lower)) && !current.is_empty() {
            words.push(std::mem::take(&mut current));
        }
        if c.is_alphanumeric() {
            current.extend(c.to_lowercase());
        }
        prev_lower = c.is_lowercase();
    }
    words.push(current);
    words.iter().any(|w| {
        matches!(
            w.as_str(),
            "height" | "topography" | "topo" | "z" | "zsensor"
        )
    })
}

/// Choose the channels of a file's (title, map) `channels` to detect particles in.
///
/// - `asked` = an index (0-based) or a title (exact, else ignoring case): that channel alone.
/// - `asked` = `None`: the height channel. A lone channel is taken whatever its title;
///   otherwise the channels titled as height ([`ChannelError::NoHeightChannel`] when none).
///   When one of them is a retrace (`retrace`, `backward`, `bwd`, `reverse` in the title)
///   and another the trace of the same title (`trace`, `forward`, `fwd`, or no direction
///   word) over the same frame (shape, size and offsets), both are returned; else the first
///   height channel, preferring a trace or undirected one.
pub fn height_channels(
    channels: Vec<(String, HeightMap)>,
    asked: Option<&str>,
) -> Result<HeightChannels, ChannelError> {
    if channels.is_empty() {
        return Err(ChannelError::Empty);
    }
    let titles = || channels.iter().map(|c| c.0.clone()).collect::<Vec<_>>();
    let single = |mut channels: Vec<(String, HeightMap)>, k: usize| HeightChannels {
        trace: channels.swap_remove(k),
        retrace: None,
    };
    if let Some(asked) = asked {
        let k = asked
            .parse::<usize>()
            .ok()
            .filter(|&k| k < channels.len())
            .or_else(|| channels.iter().position(|c| c.0 == asked))
            .or_else(|| {
                channels
                    .iter()
                    .position(|c| c.0.to_lowercase() == asked.to_lowercase())
            })
            .ok_or_else(|| ChannelError::NoSuchChannel {
                asked: asked.to_owned(),
                titles: titles(),
            })?;
        return Ok(single(channels, k));
    }
    if channels.len() == 1 {
        return Ok(single(channels, 0));
    }
    let heights: Vec<usize> = (0..channels.len())
        .filter(|&k| is_height(&channels[k].0))
        .collect();
    if heights.is_empty() {
        return Err(ChannelError::NoHeightChannel { titles: titles() });
    }
    let parsed: Vec<(Direction, String)> = channels.iter().map(|c| parse_title(&c.0)).collect();
    let same_frame = |a: &HeightMap, b: &HeightMap| {
        (a.xres, a.yres, a.xreal, a.yreal, a.xoff, a.yoff)
            == (b.xres, b.yres, b.xreal, b.yreal, b.xoff, b.yoff)
    };
    for &r in heights
        .iter()
        .filter(|&&r| parsed[r].0 == Direction::Retrace)
    {
        let partner = heights.iter().copied().find(|&t| {
            parsed[t].0 != Direction::Retrace
                && parsed[t].1 == parsed[r].1
                && same_frame(&channels[t].1, &channels[r].1)
        });
        if let Some(t) = partner {
            let mut channels = channels;
            let (first, second) = if t < r { (t, r) } else { (r, t) };
            let b = channels.swap_remove(second);
            let a = channels.swap_remove(first);
            let (trace, retrace) = if t < r { (a, b) } else { (b, a) };
            return Ok(HeightChannels {
                trace,
                retrace: Some(retrace),
            });
        }
    }
    let k = heights
        .iter()
        .copied()
        .find(|&k| parsed[k].0 != Direction::Retrace)
        .unwrap_or(heights[0]);
    Ok(single(channels, k))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn maps(titles: &[&str]) -> Vec<(String, HeightMap)> {
        titles
            .iter()
            .enumerate()
            .map(|(k, t)| {
                (
                    t.to_string(),
                    HeightMap::filled(4, 3, 1e-6, 1e-6, k as f64 * 1e-9),
                )
            })
            .collect()
    }

    #[test]
    fn pairs_trace_and_retrace_of_the_height() {
        // nanopush's own titles, an instrument's camel case, Gwyddion-style words
        for titles in [
            ["Height (trace)", "Height (retrace)"],
            ["HeightTrace", "HeightRetrace"],
            ["Topography forward", "Topography backward"],
            ["Z Fwd", "Z Bwd"],
        ] {
            let c = height_channels(maps(&titles), None).unwrap();
            assert_eq!(c.titles(), titles, "{titles:?}");
        }
        // retrace first in the file, other channels around
        let c = height_channels(
            maps(&["Phase", "HeightRetrace", "Amplitude", "HeightTrace"]),
            None,
        )
        .unwrap();
        assert_eq!(c.titles(), ["HeightTrace", "HeightRetrace"]);
        assert_eq!(c.trace.1.data[0], 3.0 * 1e-9);
        // a retrace alone (the real PTO file), and an amplitude pair that is not height
        let c = height_channels(
            maps(&[
                "HeightRetrace",
                "AmplitudeRetrace",
                "AmplitudeTrace",
                "PhaseRetrace",
            ]),
            None,
        )
        .unwrap();
        assert_eq!(c.titles(), ["HeightRetrace"]);
        // a different frame is no pair
        let mut m = maps(&["Height (trace)", "Height (retrace)"]);
        m[1].1.xreal = 2e-6;
        assert_eq!(
            height_channels(m, None).unwrap().titles(),
            ["Height (trace)"]
        );
    }

    #[test]
    fn asked_channels_and_errors() {
        let titles = ["Height (trace)", "Height (retrace)", "Phase"];
        let one = |a: &str| height_channels(maps(&titles), Some(a)).map(|c| c.titles().join("|"));
        assert_eq!(one("1").unwrap(), "Height (retrace)");
        assert_eq!(one("Phase").unwrap(), "Phase");
        assert_eq!(one("height (TRACE)").unwrap(), "Height (trace)");
        let e = one("Deflection").unwrap_err().to_string();
        assert!(
            e.contains("Deflection") && e.contains("Phase") && e.contains("below 3"),
            "{e}"
        );
        assert!(one("3").is_err());
        // a lone channel is taken whatever its title; several without a height are refused
        let c = height_channels(maps(&[""]), None).unwrap();
        assert_eq!(c.titles(), [""]);
        let e = height_channels(maps(&["Amplitude", "Phase"]), None)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("no height channel") && e.contains("Amplitude"),
            "{e}"
        );
        assert_eq!(height_channels(Vec::new(), None), Err(ChannelError::Empty));
        // words, not substrings: `Zoom` and `Amplitude` are no height
        assert!(!is_height("Zoom") && !is_height("Amplitude"));
        assert!(is_height("ZSensor") && is_height("Height") && is_height("topo_fwd"));
    }
}
