//! The named columns of a CSV header, for the files whose columns may come
//! in any order (sensor traces, calibration measurements).

/// The index of each of `wanted` in `headers`: every column once, no other
/// column. `what` names the file's kind in the message (`a trace`).
pub fn locate(
    headers: &csv::StringRecord,
    wanted: &[&str],
    what: &str,
) -> Result<Vec<usize>, String> {
    let list = wanted.join(",");
    let mut index = Vec::with_capacity(wanted.len());
    for name in wanted {
        let found: Vec<usize> = headers
            .iter()
            .enumerate()
            .filter(|(_, h)| h == name)
            .map(|(i, _)| i)
            .collect();
        match found.as_slice() {
            [i] => index.push(*i),
            [] => {
                return Err(format!(
                    "the header has no column '{name}'; {what} needs the columns {list}"
                ));
            }
            _ => return Err(format!("the header names column '{name}' twice")),
        }
    }
    if let Some(extra) = headers.iter().find(|h| !wanted.contains(h)) {
        return Err(format!(
            "unknown column '{extra}'; {what} has the columns {list}"
        ));
    }
    Ok(index)
}
