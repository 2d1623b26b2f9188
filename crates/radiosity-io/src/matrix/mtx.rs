//! Sparse Matrix Market: `coordinate real general`, comment lines, then 1-based
//! `row column value` lines in row order.

use super::{push_number, CsrRef, TEXT_CHUNK};
use std::fmt::Write as _;
use std::io::{self, Write};

/// The first line of every file written here.
pub(super) const BANNER: &str = "%%MatrixMarket matrix coordinate real general\n";

/// Write `m` (already validated) with `comment` as `% ` lines after the banner.
pub(super) fn write(w: &mut impl Write, m: &CsrRef, comment: &[String]) -> io::Result<()> {
    let mut text = String::with_capacity(TEXT_CHUNK + 128);
    text.push_str(BANNER);
    for line in comment.iter().flat_map(|c| c.lines()) {
        let line = line.trim_end();
        if line.is_empty() {
            text.push_str("%\n");
        } else {
            let _ = writeln!(text, "% {line}");
        }
    }
    let _ = writeln!(text, "{} {} {}", m.rows, m.cols, m.data.len());
    for r in 0..m.rows {
        for k in m.indptr[r]..m.indptr[r + 1] {
            let _ = write!(text, "{} {} ", r + 1, m.indices[k] as u64 + 1);
            push_number(&mut text, m.data[k]);
            text.push('\n');
            if text.len() >= TEXT_CHUNK {
                w.write_all(text.as_bytes())?;
                text.clear();
            }
        }
    }
    w.write_all(text.as_bytes())
}
