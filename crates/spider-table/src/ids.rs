//! Gait ids and table names.
//!
//! A table's header carries a gait id (offset 16) beside its name (offset
//! 56). The four gaits of the paper and the two turns in place have fixed ids; a transition table
//! `A-to-B` between two of them has the id 256·id(A) + id(B), so that a
//! controller can find the table it needs without comparing names. Any
//! other table has id 0.

/// The gaits with fixed ids, in id order: `forward` is 1, `right` is 4,
/// `turn-right` is 6.
pub const KNOWN_GAITS: [&str; 6] = [
    "forward",
    "backward",
    "left",
    "right",
    "turn-left",
    "turn-right",
];

/// What joins the two gait names of a transition table: `forward-to-left`.
pub const TRANSITION_SEPARATOR: &str = "-to-";

/// The id of a known gait's name (1–4), or 0.
fn base_id(name: &str) -> u16 {
    KNOWN_GAITS
        .iter()
        .position(|&g| g == name)
        .map_or(0, |k| k as u16 + 1)
}

/// The gait id stored in the header for a table named `name`: 1 forward,
/// 2 backward, 3 left, 4 right, 5 turn-left, 6 turn-right; a transition
/// table `A-to-B` between two of them is 256·id(A) + id(B); 0 anything
/// else.
///
/// ```
/// assert_eq!(spider_table::gait_id("forward"), 1);
/// assert_eq!(spider_table::gait_id("forward-to-left"), 256 + 3);
/// assert_eq!(spider_table::gait_id("crab"), 0);
/// ```
pub fn gait_id(name: &str) -> u16 {
    match name.split_once(TRANSITION_SEPARATOR) {
        Some((a, b)) => match (base_id(a), base_id(b)) {
            (0, _) | (_, 0) => 0,
            (a, b) => transition_id(a, b),
        },
        None => base_id(name),
    }
}

/// The id of the transition table from gait id `from` to gait id `to`:
/// 256·`from` + `to`.
pub fn transition_id(from: u16, to: u16) -> u16 {
    from.wrapping_mul(256).wrapping_add(to)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_gaits_and_their_transitions() {
        for (k, name) in KNOWN_GAITS.iter().enumerate() {
            assert_eq!(gait_id(name), k as u16 + 1);
        }
        assert_eq!(gait_id("left-to-forward"), 3 * 256 + 1);
        assert_eq!(gait_id("right-to-backward"), 4 * 256 + 2);
        assert_eq!(gait_id("left-to-crab"), 0);
        assert_eq!(gait_id("-to-"), 0);
        assert_eq!(gait_id(""), 0);
        assert_eq!(transition_id(1, 3), 259);
    }
}
