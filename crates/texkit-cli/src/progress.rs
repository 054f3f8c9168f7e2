//! The tile progress bar of long renders: on stderr once a render has run
//! for a second, hidden when stderr is not a terminal.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// A progress bar for tiles, shown after the first second.
pub struct Tiles {
    bar: ProgressBar,
    start: Instant,
    shown: AtomicBool,
}

impl Tiles {
    /// A bar labelled `what` ("tiles", "reference tiles").
    pub fn new(what: &str) -> Self {
        let bar = ProgressBar::with_draw_target(None, ProgressDrawTarget::hidden());
        bar.set_style(
            ProgressStyle::with_template(&format!("{{bar:40}} {{pos}}/{{len}} {what} {{elapsed}}"))
                .expect("a valid template"),
        );
        Tiles {
            bar,
            start: Instant::now(),
            shown: AtomicBool::new(false),
        }
    }

    /// The renderer's progress callback.
    pub fn update(&self, done: usize, total: usize) {
        if self.start.elapsed() > Duration::from_secs(1)
            && !self.shown.swap(true, Ordering::Relaxed)
        {
            self.bar.set_length(total as u64);
            self.bar.set_draw_target(ProgressDrawTarget::stderr());
        }
        self.bar.set_position(done as u64);
    }

    /// Clears the bar; returns the seconds since it was made.
    pub fn finish(self) -> f64 {
        self.bar.finish_and_clear();
        self.start.elapsed().as_secs_f64()
    }
}

/// Shows the library's long work (`texkit::progress`: batch lookups,
/// environment-map conversion and irradiance, maps made from a scene,
/// warps, bakes) as a bar on stderr once a piece has run for a second,
/// labelled with what it is. Hidden when stderr is not a terminal.
pub fn install() {
    use std::sync::{Arc, Mutex};
    struct Shown {
        what: String,
        since: Instant,
        bar: Option<ProgressBar>,
    }
    let state = Mutex::new(Shown {
        what: String::new(),
        since: Instant::now(),
        bar: None,
    });
    texkit::progress::set_reporter(Some(Arc::new(move |what: &str, done, total| {
        let mut s = state.lock().unwrap_or_else(|p| p.into_inner());
        if s.what != what {
            // A new piece of work: start timing it.
            if let Some(b) = s.bar.take() {
                b.finish_and_clear();
            }
            s.what = what.to_string();
            s.since = Instant::now();
        }
        if s.bar.is_none() && s.since.elapsed() > Duration::from_secs(1) && done < total {
            let bar = ProgressBar::new(total).with_elapsed(s.since.elapsed());
            bar.set_style(
                ProgressStyle::with_template(&format!(
                    "{{bar:40}} {{pos}}/{{len}} {what} {{elapsed}}"
                ))
                .expect("a valid template"),
            );
            s.bar = Some(bar);
        }
        if let Some(b) = &s.bar {
            b.set_position(done);
            if done >= total {
                b.finish_and_clear();
                s.bar = None;
                s.what.clear();
            }
        }
    })));
}
