//! Dense CSV: `rows` lines of `cols` comma-separated numbers, absent entries `0`.

use super::{push_number, CsrRef, TEXT_CHUNK};
use std::io::{self, Write};

/// Write `m` (already validated) as dense CSV, a buffer of text at a time.
pub(super) fn write(w: &mut impl Write, m: &CsrRef) -> io::Result<()> {
    let mut line = String::with_capacity(TEXT_CHUNK + 64);
    for r in 0..m.rows {
        let (mut k, end) = (m.indptr[r], m.indptr[r + 1]);
        for c in 0..m.cols {
            if c > 0 {
                line.push(',');
            }
            if k < end && m.indices[k] as usize == c {
                push_number(&mut line, m.data[k]);
                k += 1;
            } else {
                line.push('0');
            }
            if line.len() >= TEXT_CHUNK {
                w.write_all(line.as_bytes())?;
                line.clear();
            }
        }
        line.push('\n');
        w.write_all(line.as_bytes())?;
        line.clear();
    }
    Ok(())
}
