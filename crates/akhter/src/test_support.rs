//! Test helpers: a measure of the memory a reader holds, and input made on the fly, so that a
//! test can feed hundreds of megabytes of JSON without holding them.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::io::Read;

/// The system allocator, counting the bytes each thread holds and the most it held.
struct Counting;

thread_local! {
    static LIVE: Cell<usize> = const { Cell::new(0) };
    static PEAK: Cell<usize> = const { Cell::new(0) };
}

fn grew(by: usize) {
    // `try_with`: the counters may be gone while the thread ends.
    let _ = LIVE.try_with(|live| {
        let now = live.get().saturating_add(by);
        live.set(now);
        let _ = PEAK.try_with(|peak| peak.set(peak.get().max(now)));
    });
}

fn shrank(by: usize) {
    let _ = LIVE.try_with(|live| live.set(live.get().saturating_sub(by)));
}

// SAFETY: every call is passed on to `System` unchanged; the counters only observe sizes.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        grew(layout.size());
        // SAFETY: the caller's contract is `System`'s.
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        shrank(layout.size());
        // SAFETY: `ptr` came from `System` with this layout.
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        grew(new_size);
        shrank(layout.size());
        // SAFETY: `ptr` came from `System` with this layout.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static COUNTING: Counting = Counting;

/// `f`'s result and the most bytes this thread held during it beyond what it held before.
pub(crate) fn peak_during<T>(f: impl FnOnce() -> T) -> (T, usize) {
    let base = LIVE.with(Cell::get);
    PEAK.with(|p| p.set(base));
    let out = f();
    (out, PEAK.with(Cell::get) - base)
}

/// A reader yielding each `(text, times)` part `times` times in turn.
pub(crate) struct Repeat {
    parts: Vec<(Vec<u8>, usize)>,
    part: usize,
    done: usize,
    at: usize,
}

impl Repeat {
    pub(crate) fn new(parts: &[(&str, usize)]) -> Self {
        Self { parts: parts.iter().map(|&(t, n)| (t.as_bytes().to_vec(), n)).collect(), part: 0, done: 0, at: 0 }
    }
}

impl Read for Repeat {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let mut n = 0;
        while n < buf.len() {
            let Some((text, times)) = self.parts.get(self.part) else { break };
            if self.done == *times {
                (self.part, self.done, self.at) = (self.part + 1, 0, 0);
                continue;
            }
            let take = (text.len() - self.at).min(buf.len() - n);
            buf[n..n + take].copy_from_slice(&text[self.at..self.at + take]);
            (n, self.at) = (n + take, self.at + take);
            if self.at == text.len() {
                (self.done, self.at) = (self.done + 1, 0);
            }
        }
        Ok(n)
    }
}
