//! Parameter ranges, the cartesian grid over them, shards of the grid, and per-point seeds.

use crate::error::ParseError;
use serde::{Deserialize, Serialize};
use std::str::FromStr;

/// One swept parameter: a scenario key and the values it takes.
///
/// Values are in the key's own unit, which the key names by its suffix (e.g.
/// `particle.radius_m` in metres); the sweep runner treats them as plain numbers.
///
/// Parsed from a command-line argument ([`FromStr`]):
/// - `KEY=START:STOP:N`: `N >= 1` linearly spaced values from `START` to `STOP` inclusive
///   (`N = 1` gives `START` alone);
/// - `KEY=V1,V2,...`: an explicit list (a single `KEY=V` is a one-element list).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParamRange {
    /// The scenario key, also the CSV column name.
    pub key: String,
    /// First value.
    pub start: f64,
    /// Last value.
    pub stop: f64,
    /// Number of values.
    pub n: usize,
    /// Explicit values from the `KEY=V1,V2,...` form. When set it is the range
    /// (`start`, `stop`, `n` are then its first, last and length, for display only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub list: Option<Vec<f64>>,
}

impl ParamRange {
    /// `n` linearly spaced values from `start` to `stop` inclusive.
    pub fn linear(key: impl Into<String>, start: f64, stop: f64, n: usize) -> Self {
        ParamRange {
            key: key.into(),
            start,
            stop,
            n,
            list: None,
        }
    }

    /// An explicit list of values (`start`, `stop`, `n` are filled from it).
    pub fn list(key: impl Into<String>, values: Vec<f64>) -> Self {
        ParamRange {
            key: key.into(),
            start: values.first().copied().unwrap_or(f64::NAN),
            stop: values.last().copied().unwrap_or(f64::NAN),
            n: values.len(),
            list: Some(values),
        }
    }

    /// Number of values.
    pub fn len(&self) -> usize {
        self.list.as_ref().map_or(self.n, Vec::len)
    }

    /// True when the range has no values.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The `i`-th value (`i < len()`). Linear ranges hit `start` and `stop` exactly.
    pub fn value(&self, i: usize) -> f64 {
        match &self.list {
            Some(v) => v[i],
            None if self.n <= 1 || i == 0 => self.start,
            None => {
                let t = i as f64 / (self.n - 1) as f64;
                self.start * (1.0 - t) + self.stop * t
            }
        }
    }

    /// All values in order.
    pub fn values(&self) -> Vec<f64> {
        (0..self.len()).map(|i| self.value(i)).collect()
    }
}

fn number(arg: &str, part: &str) -> Result<f64, ParseError> {
    let t = part.trim();
    let v: f64 = t.parse().map_err(|_| ParseError::NotANumber {
        arg: arg.to_string(),
        part: t.to_string(),
    })?;
    if v.is_finite() {
        Ok(v)
    } else {
        Err(ParseError::NotFinite {
            arg: arg.to_string(),
            part: t.to_string(),
        })
    }
}

/// Characters that cannot appear in a key (they would break the CSV header or the syntax).
fn valid_key(key: &str) -> bool {
    !key.is_empty()
        && !key
            .chars()
            .any(|c| c.is_whitespace() || matches!(c, ',' | '"' | '=' | ':'))
}

impl FromStr for ParamRange {
    type Err = ParseError;

    fn from_str(arg: &str) -> Result<Self, ParseError> {
        let (key, rest) = arg
            .split_once('=')
            .ok_or_else(|| ParseError::MissingEquals {
                arg: arg.to_string(),
            })?;
        let key = key.trim();
        if !valid_key(key) {
            return Err(ParseError::BadKey {
                arg: arg.to_string(),
                key: key.to_string(),
            });
        }
        if rest.contains(':') {
            let parts: Vec<&str> = rest.split(':').collect();
            if parts.len() != 3 {
                return Err(ParseError::RangeShape {
                    arg: arg.to_string(),
                    part: rest.to_string(),
                    found: parts.len(),
                });
            }
            let start = number(arg, parts[0])?;
            let stop = number(arg, parts[1])?;
            let n_part = parts[2].trim();
            let n: usize = n_part.parse().map_err(|_| ParseError::NotAnInteger {
                arg: arg.to_string(),
                part: n_part.to_string(),
                allowed: "N >= 1".to_string(),
            })?;
            if n == 0 {
                return Err(ParseError::Empty {
                    arg: arg.to_string(),
                    part: n_part.to_string(),
                });
            }
            Ok(ParamRange::linear(key, start, stop, n))
        } else {
            let mut values = Vec::new();
            for part in rest.split(',') {
                if part.trim().is_empty() {
                    return Err(ParseError::Empty {
                        arg: arg.to_string(),
                        part: rest.to_string(),
                    });
                }
                values.push(number(arg, part)?);
            }
            Ok(ParamRange::list(key, values))
        }
    }
}

/// One point of a [`Grid`]: its stable index and one `(key, value)` per parameter, in the
/// grid's parameter order.
#[derive(Debug, Clone, PartialEq)]
pub struct GridPoint {
    /// Position in the grid's full enumeration (independent of sharding).
    pub index: usize,
    /// `(key, value)` for every parameter, value in the key's unit.
    pub values: Vec<(String, f64)>,
}

/// The cartesian product of parameter ranges, enumerated with the first parameter varying
/// slowest (row-major, like nested loops written in parameter order).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Grid {
    /// The swept parameters, in enumeration order.
    pub params: Vec<ParamRange>,
}

impl Grid {
    /// A grid, refusing duplicate keys, empty ranges and grids of more than
    /// [`MAX_WORK_ITEMS`](crate::runner::MAX_WORK_ITEMS) points.
    pub fn new(params: Vec<ParamRange>) -> Result<Self, ParseError> {
        let grid = Grid { params };
        grid.validate()?;
        Ok(grid)
    }

    /// Checks the invariants that [`Grid::new`] enforces (for grids built field by field).
    pub fn validate(&self) -> Result<(), ParseError> {
        for (i, p) in self.params.iter().enumerate() {
            if self.params[..i].iter().any(|q| q.key == p.key) {
                return Err(ParseError::DuplicateKey { key: p.key.clone() });
            }
            if !valid_key(&p.key) {
                return Err(ParseError::BadKey {
                    arg: p.key.clone(),
                    key: p.key.clone(),
                });
            }
            if p.is_empty() {
                return Err(ParseError::Empty {
                    arg: p.key.clone(),
                    part: "N = 0".to_string(),
                });
            }
        }
        let points = self
            .params
            .iter()
            .fold(1u128, |acc, p| acc.saturating_mul(p.len() as u128));
        if points > u128::from(crate::runner::MAX_WORK_ITEMS) {
            return Err(ParseError::TooLarge { points });
        }
        Ok(())
    }

    /// Number of points (1 for a grid without parameters: the base scenario alone).
    pub fn len(&self) -> usize {
        self.params
            .iter()
            .fold(1usize, |acc, p| acc.saturating_mul(p.len()))
    }

    /// True when some range is empty.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The point with the given index, or `None` past the end.
    pub fn point(&self, index: usize) -> Option<GridPoint> {
        if index >= self.len() {
            return None;
        }
        let mut rest = index;
        let mut values = vec![(String::new(), 0.0); self.params.len()];
        for (slot, p) in values.iter_mut().zip(&self.params).rev() {
            let i = rest % p.len();
            rest /= p.len();
            *slot = (p.key.clone(), p.value(i));
        }
        Some(GridPoint { index, values })
    }

    /// All points in index order.
    pub fn points(&self) -> Vec<GridPoint> {
        (0..self.len()).filter_map(|i| self.point(i)).collect()
    }
}

/// One of `count` disjoint parts of a grid: the points whose `index % count == index`.
///
/// Parsed from `I/N` with `0 <= I < N`, 0-based to match a Slurm job array
/// `--array=0-(N-1)` and `$SLURM_ARRAY_TASK_ID`. Interleaving (rather than contiguous blocks)
/// balances shards when cost varies smoothly along the grid.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Shard {
    /// This shard, `0 <= index < count`.
    pub index: usize,
    /// Number of shards, `>= 1`.
    pub count: usize,
}

impl Shard {
    /// True when the grid point `point_index` belongs to this shard.
    pub fn contains(&self, point_index: usize) -> bool {
        self.count > 0 && point_index % self.count == self.index
    }
}

impl FromStr for Shard {
    type Err = ParseError;

    fn from_str(arg: &str) -> Result<Self, ParseError> {
        let err = |problem: String| ParseError::Shard {
            arg: arg.to_string(),
            problem,
        };
        let (i, n) = arg
            .split_once('/')
            .ok_or_else(|| err("missing `/`".to_string()))?;
        let (i, n) = (i.trim(), n.trim());
        let index: usize = i
            .parse()
            .map_err(|_| err(format!("I = `{i}` is not a whole number")))?;
        let count: usize = n
            .parse()
            .map_err(|_| err(format!("N = `{n}` is not a whole number")))?;
        if count == 0 {
            return Err(err("N = 0 shards".to_string()));
        }
        if index >= count {
            return Err(err(format!("I = {index} is not below N = {count}")));
        }
        Ok(Shard { index, count })
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// The random seed of grid point `index` in a sweep seeded with `global_seed`.
///
/// It is output number `index` (0-based) of the SplitMix64 generator (Steele, Lea & Flood,
/// "Fast splittable pseudorandom number generators", OOPSLA 2014; Vigna's reference
/// `splitmix64.c`) started from state `global_seed`:
/// `z = global_seed + (index + 1)·0x9E3779B97F4A7C15 (mod 2^64)`, then
/// `z = (z ^ z>>30)·0xBF58476D1CE4E5B9`, `z = (z ^ z>>27)·0x94D049BB133111EB`, `z ^ z>>31`.
/// It depends on nothing but the pair, so results do not depend on thread or shard count.
pub fn point_seed(global_seed: u64, index: usize) -> u64 {
    const GOLDEN: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut z = global_seed.wrapping_add((index as u64).wrapping_add(1).wrapping_mul(GOLDEN));
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn linear_range_hits_both_ends() {
        let r: ParamRange = "particle.radius_m=1e-8:5e-8:5".parse().unwrap();
        assert_eq!(r.key, "particle.radius_m");
        assert_eq!(r.values(), vec![1e-8, 2e-8, 3e-8, 4e-8, 5e-8]);
        let one: ParamRange = "a=3:7:1".parse().unwrap();
        assert_eq!(one.values(), vec![3.0]);
        let desc: ParamRange = "a=1:0:3".parse().unwrap();
        assert_eq!(desc.values(), vec![1.0, 0.5, 0.0]);
    }

    #[test]
    fn list_form_and_single_value() {
        let r: ParamRange = "mu=0.1, 0.3,0.2".parse().unwrap();
        assert_eq!(r.values(), vec![0.1, 0.3, 0.2]);
        assert_eq!((r.start, r.stop, r.n), (0.1, 0.2, 3));
        let one: ParamRange = "mu=0.25".parse().unwrap();
        assert_eq!(one.values(), vec![0.25]);
    }

    fn message(arg: &str) -> String {
        arg.parse::<ParamRange>().unwrap_err().to_string()
    }

    #[test]
    fn parse_errors_name_the_part_and_what_is_allowed() {
        let m = message("radius1e-8:2e-8:3");
        assert!(
            m.contains("`radius1e-8:2e-8:3`") && m.contains("missing `=`"),
            "{m}"
        );
        assert!(m.contains("KEY=START:STOP:N"), "{m}");
        let m = message("r=1:2:0");
        assert!(m.contains("`0`") && m.contains("N >= 1"), "{m}");
        let m = message("r=1:abc:3");
        assert!(m.contains("`abc` is not a number"), "{m}");
        let m = message("r=1:2:2.5");
        assert!(m.contains("`2.5` is not a whole number"), "{m}");
        let m = message("r=NaN:2:3");
        assert!(m.contains("`NaN` is not finite"), "{m}");
        let m = message("r=1,inf");
        assert!(m.contains("`inf` is not finite"), "{m}");
        let m = message("r=1:2");
        assert!(m.contains("`1:2` has 2"), "{m}");
        let m = message("r=1,,2");
        assert!(m.contains("gives no values"), "{m}");
        let m = message(" =1");
        assert!(m.contains("bad key"), "{m}");
        let dup = Grid::new(vec![
            "a=1:2:2".parse().unwrap(),
            "b=1".parse().unwrap(),
            "a=3".parse().unwrap(),
        ])
        .unwrap_err()
        .to_string();
        assert!(dup.contains("`a` is swept twice"), "{dup}");
    }

    #[test]
    fn a_grid_above_the_work_limit_is_refused_naming_its_size_and_the_limit() {
        let huge: ParamRange = "k=0:1:4000000000".parse().unwrap();
        let m = Grid::new(vec![huge]).unwrap_err().to_string();
        assert!(m.contains("4000000000 points"), "{m}");
        assert!(m.contains("at most 10000000 per sweep"), "{m}");
        // the product is checked, not each range: 4000 × 4000 = 1.6e7
        let m = Grid::new(vec![
            "a=0:1:4000".parse().unwrap(),
            "b=0:1:4000".parse().unwrap(),
        ])
        .unwrap_err()
        .to_string();
        assert!(m.contains("16000000 points"), "{m}");
        assert!(Grid::new(vec!["a=0:1:10000000".parse().unwrap()]).is_ok());
    }

    #[test]
    fn shard_parsing() {
        assert_eq!("2/4".parse::<Shard>(), Ok(Shard { index: 2, count: 4 }));
        for (arg, part) in [
            ("4/4", "I = 4 is not below N = 4"),
            ("0/0", "N = 0"),
            ("1-4", "missing `/`"),
            ("x/4", "`x`"),
            ("-1/4", "`-1`"),
        ] {
            let m = arg.parse::<Shard>().unwrap_err().to_string();
            assert!(m.contains(part) && m.contains("0 <= I < N"), "{arg}: {m}");
        }
    }

    #[test]
    fn grid_order_first_parameter_slowest() {
        let g = Grid::new(vec!["a=1,2".parse().unwrap(), "b=10:30:3".parse().unwrap()]).unwrap();
        assert_eq!(g.len(), 6);
        let flat: Vec<(usize, f64, f64)> = g
            .points()
            .iter()
            .map(|p| (p.index, p.values[0].1, p.values[1].1))
            .collect();
        assert_eq!(
            flat,
            vec![
                (0, 1.0, 10.0),
                (1, 1.0, 20.0),
                (2, 1.0, 30.0),
                (3, 2.0, 10.0),
                (4, 2.0, 20.0),
                (5, 2.0, 30.0),
            ]
        );
        assert_eq!(g.points()[4].values[1].0, "b");
        assert_eq!(g.point(6), None);
        assert_eq!(Grid::new(vec![]).unwrap().len(), 1);
    }

    #[test]
    fn point_seed_matches_splitmix64_reference_stream() {
        // Vigna's splitmix64.c seeded with 0 outputs these first three values.
        assert_eq!(point_seed(0, 0), 0xE220_A839_7B1D_CDAF);
        assert_eq!(point_seed(0, 1), 0x6E78_9E6A_A1B9_65F4);
        assert_eq!(point_seed(0, 2), 0x06C4_5D18_8009_454F);
    }

    proptest! {
        #[test]
        fn shards_partition_the_grid(len in 0usize..300, count in 1usize..12) {
            let mut owners = vec![0usize; len];
            for index in 0..count {
                let shard = Shard { index, count };
                for (i, o) in owners.iter_mut().enumerate() {
                    if shard.contains(i) {
                        *o += 1;
                    }
                }
            }
            prop_assert!(owners.iter().all(|&o| o == 1));
        }

        #[test]
        fn point_seed_does_not_depend_on_sharding(seed: u64, len in 1usize..200, count in 1usize..9) {
            let unsharded: Vec<u64> = (0..len).map(|i| point_seed(seed, i)).collect();
            let mut sharded = vec![0u64; len];
            for index in 0..count {
                let shard = Shard { index, count };
                for (i, s) in sharded.iter_mut().enumerate().filter(|(i, _)| shard.contains(*i)) {
                    *s = point_seed(seed, i);
                }
            }
            prop_assert_eq!(&unsharded, &sharded);
            let mut distinct = unsharded.clone();
            distinct.sort_unstable();
            distinct.dedup();
            prop_assert_eq!(distinct.len(), len);
        }

        #[test]
        fn point_index_round_trips(n1 in 1usize..6, n2 in 1usize..6, n3 in 1usize..6) {
            let g = Grid::new(vec![
                ParamRange::linear("a", 0.0, 1.0, n1),
                ParamRange::linear("b", 0.0, 1.0, n2),
                ParamRange::linear("c", 0.0, 1.0, n3),
            ]).unwrap();
            prop_assert_eq!(g.len(), n1 * n2 * n3);
            for p in g.points() {
                let (a, b, c) = (p.values[0].1, p.values[1].1, p.values[2].1);
                let ia = g.params[0].values().iter().position(|&v| v == a).unwrap();
                let ib = g.params[1].values().iter().position(|&v| v == b).unwrap();
                let ic = g.params[2].values().iter().position(|&v| v == c).unwrap();
                prop_assert_eq!(p.index, (ia * n2 + ib) * n3 + ic);
            }
        }
    }
}
