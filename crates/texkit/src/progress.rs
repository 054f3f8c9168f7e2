//! Progress of long library calls, for front ends. A front end sets one
//! process-wide reporter ([`set_reporter`]; the CLI's progress bar), and the
//! long loops tell it how far they are: batch lookups (`Texture2D::
//! sample_many`, environment-map lookups and conversions), exact
//! irradiance, environment maps made from a scene (renders and ray
//! casting), warps and baked textures. Without a reporter (the default,
//! and in Python) a loop's report costs one relaxed load.
//!
//! A report is (what, done, total): `what` names the work ("lookups",
//! "irradiance", ...), `done` counts up to `total` from any thread.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, RwLock};

/// What receives reports: (what, done, total), from any thread.
pub type Reporter = dyn Fn(&str, u64, u64) + Send + Sync;

static REPORTER: RwLock<Option<Arc<Reporter>>> = RwLock::new(None);
static SET: AtomicBool = AtomicBool::new(false);

/// Makes `reporter` receive every later report of this process (`None`:
/// no reports).
pub fn set_reporter(reporter: Option<Arc<Reporter>>) {
    SET.store(reporter.is_some(), Ordering::Relaxed);
    *REPORTER.write().unwrap_or_else(|p| p.into_inner()) = reporter;
}

/// One piece of long work, counting towards its total.
pub struct Work {
    what: &'static str,
    total: u64,
    done: AtomicU64,
    to: Option<Arc<Reporter>>,
}

impl Work {
    /// `total` steps of `what`, reported to the reporter in force now.
    #[must_use]
    pub fn new(what: &'static str, total: u64) -> Work {
        let to = if SET.load(Ordering::Relaxed) {
            REPORTER.read().unwrap_or_else(|p| p.into_inner()).clone()
        } else {
            None
        };
        Work {
            what,
            total,
            done: AtomicU64::new(0),
            to,
        }
    }

    /// `n` more steps done.
    #[inline]
    pub fn add(&self, n: u64) {
        if let Some(to) = &self.to {
            let done = self.done.fetch_add(n, Ordering::Relaxed) + n;
            to(self.what, done.min(self.total), self.total);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Mutex;

    /// The reports of `what` while `f` runs, with a recording reporter set
    /// (tests that record hold one lock, as the reporter is the process's).
    fn reports_of(what: &str, f: impl FnOnce()) -> Vec<(u64, u64)> {
        static ONE: Mutex<()> = Mutex::new(());
        let _one = ONE.lock().unwrap_or_else(|p| p.into_inner());
        let seen: Arc<Mutex<Vec<(String, u64, u64)>>> = Arc::default();
        let sink = seen.clone();
        set_reporter(Some(Arc::new(move |w: &str, d, t| {
            sink.lock().unwrap().push((w.to_string(), d, t));
        })));
        f();
        set_reporter(None);
        let mut got: Vec<(u64, u64)> = seen
            .lock()
            .unwrap()
            .iter()
            .filter(|r| r.0 == what)
            .map(|r| (r.1, r.2))
            .collect();
        got.sort_unstable();
        got
    }

    #[test]
    fn work_reports_to_the_reporter_up_to_its_total() {
        let got = reports_of("steps", || {
            let w = Work::new("steps", 10);
            for _ in 0..4 {
                w.add(3);
            }
        });
        assert_eq!(got, [(3, 10), (6, 10), (9, 10), (10, 10)]);
        // No reporter: nothing to report to.
        assert!(Work::new("steps", 1).to.is_none());
    }

    #[test]
    fn the_long_calls_report_until_they_are_done() {
        use crate::color::Rgba;
        use crate::envmap::{EnvKind, EnvironmentMap};
        use crate::image::Image;
        use crate::texture::{MipFilter, MipMap, TexCoord, Texture2D, Wrap2};
        let done = |r: &[(u64, u64)]| r.last().is_some_and(|&(d, t)| d == t && t > 0);
        let img = Image::from_fn(16, 16, |x, y| {
            Rgba::new(x as f32 / 15.0, y as f32 / 15.0, 0.5, 1.0)
        });
        let mip = MipMap::from_image(img.unwrap(), MipFilter::Box, Wrap2::default()).unwrap();
        let tex = Texture2D::new(mip);
        let r = reports_of("lookups", || {
            let cs = vec![TexCoord::point(0.25, 0.75); 300_000];
            let mut out = vec![Rgba::default(); cs.len()];
            tex.sample_many(&cs, &mut out).unwrap();
        });
        assert!(done(&r) && r.len() > 1, "{r:?}");
        let r = reports_of("warp", || {
            let m = glam::DMat3::from_diagonal(glam::DVec3::new(4.0, 4.0, 1.0));
            crate::raster::warp::inverse(&tex, m, 64, 64).unwrap();
        });
        assert!(done(&r), "{r:?}");
        let sky = EnvironmentMap::from_fn(EnvKind::LatLong, 16, |d| {
            Rgba::new(d.y.max(0.0), 0.2, 0.1, 1.0)
        })
        .unwrap();
        let r = reports_of("lookups", || {
            sky.convert(EnvKind::Cube, 8)
                .unwrap()
                .convert(EnvKind::LatLong, 64)
                .unwrap();
        });
        assert!(done(&r), "{r:?}");
        let r = reports_of("irradiance", || {
            let _ =
                crate::envmap::irradiance::exact_irradiance(&sky, &[glam::Vec3::Y, glam::Vec3::X]);
        });
        assert_eq!(r.last(), Some(&(2, 2)));
        let r = reports_of("bake", || {
            let wood = crate::procedural::solid::Solid::wood();
            wood.bake_volume([4, 4, 5], -glam::Vec3::ONE, glam::Vec3::ONE)
                .unwrap();
        });
        assert_eq!(r, [(1, 5), (2, 5), (3, 5), (4, 5), (5, 5)]);
    }
}
