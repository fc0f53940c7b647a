//! The run's records, shared between the run (which appends) and the browsers (which read).

use std::io::Write;
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::time::Duration;

#[derive(Default)]
struct Lines {
    lines: Vec<Arc<str>>,
    finished: bool,
    /// Readers blocked in `wait_from`: a push wakes someone only when there is someone to wake
    /// (a run pushes thousands of lines a second; a futex wake each would cost it).
    waiting: usize,
}

/// An append-only list of JSON lines, and whether the run has ended. Cloning shares it.
#[derive(Clone, Default)]
pub struct Feed {
    inner: Arc<(Mutex<Lines>, Condvar)>,
}

impl std::fmt::Debug for Feed {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let l = self.lock();
        f.debug_struct("Feed")
            .field("lines", &l.lines.len())
            .field("finished", &l.finished)
            .finish()
    }
}

impl Feed {
    pub fn new() -> Self {
        Self::default()
    }

    /// A finished feed of recorded lines (a replay).
    pub fn recorded(lines: impl IntoIterator<Item = String>) -> Self {
        let feed = Feed::new();
        {
            let mut l = feed.lock();
            l.lines.extend(lines.into_iter().map(Arc::from));
            l.finished = true;
        }
        feed
    }

    // A browser thread that panicked while holding the lock must not stop the run: the data
    // is a list of complete lines, valid whatever happened.
    fn lock(&self) -> MutexGuard<'_, Lines> {
        self.inner.0.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Appends one line (no newline) and wakes the readers.
    pub fn push(&self, line: impl Into<Arc<str>>) {
        let mut l = self.lock();
        l.lines.push(line.into());
        if l.waiting > 0 {
            drop(l);
            self.inner.1.notify_all();
        }
    }

    /// The run has ended: readers get what is left, then the end.
    pub fn finish(&self) {
        self.lock().finished = true;
        self.inner.1.notify_all();
    }

    pub fn len(&self) -> usize {
        self.lock().lines.len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    pub fn is_finished(&self) -> bool {
        self.lock().finished
    }

    /// The lines from `cursor` on, waiting up to `timeout` for one when there are none yet; and
    /// whether the feed is finished (then no more will come after these).
    pub fn wait_from(&self, cursor: usize, timeout: Duration) -> (Vec<Arc<str>>, bool) {
        let mut l = self.lock();
        if l.lines.len() <= cursor && !l.finished {
            l.waiting += 1;
            l = self
                .inner
                .1
                .wait_timeout_while(l, timeout, |l| l.lines.len() <= cursor && !l.finished)
                .unwrap_or_else(|p| p.into_inner())
                .0;
            l.waiting -= 1;
        }
        let new = l.lines.get(cursor..).map(<[_]>::to_vec).unwrap_or_default();
        (new, l.finished)
    }
}

/// A `Write` that appends each complete line to a feed, so that a `JsonlSink` can write to the
/// monitor exactly as it writes to a file.
#[derive(Debug)]
pub struct FeedWriter {
    feed: Feed,
    partial: Vec<u8>,
}

impl FeedWriter {
    pub fn new(feed: Feed) -> Self {
        Self {
            feed,
            partial: Vec::new(),
        }
    }
}

impl Write for FeedWriter {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let mut rest = buf;
        while let Some(n) = rest.iter().position(|&b| b == b'\n') {
            self.partial.extend_from_slice(&rest[..n]);
            let line = String::from_utf8_lossy(&self.partial).into_owned();
            self.partial.clear();
            if !line.is_empty() {
                self.feed.push(line);
            }
            rest = &rest[n + 1..];
        }
        self.partial.extend_from_slice(rest);
        Ok(buf.len())
    }

    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_writer_splits_lines_and_keeps_a_partial_one() {
        let feed = Feed::new();
        let mut w = FeedWriter::new(feed.clone());
        w.write_all(b"{\"a\":1}\n{\"b\"").unwrap();
        assert_eq!(feed.len(), 1);
        w.write_all(b":2}\n\n").unwrap();
        let (lines, finished) = feed.wait_from(0, Duration::ZERO);
        assert_eq!(
            lines.iter().map(|l| &**l).collect::<Vec<_>>(),
            ["{\"a\":1}", "{\"b\":2}"]
        );
        assert!(!finished);
    }

    #[test]
    fn a_reader_waits_for_a_line_and_sees_the_end() {
        let feed = Feed::new();
        let writer = feed.clone();
        let t = std::thread::spawn(move || {
            std::thread::sleep(Duration::from_millis(20));
            writer.push("x");
            writer.finish();
        });
        let (lines, _) = feed.wait_from(0, Duration::from_secs(10));
        assert_eq!(lines.len(), 1);
        t.join().unwrap();
        let (rest, finished) = feed.wait_from(1, Duration::from_secs(10));
        assert!(rest.is_empty());
        assert!(finished);
    }
}
