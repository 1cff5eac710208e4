//! Third-party readers run under a guard: a panic inside one (an index or `unwrap` on data it
//! did not validate — the fuzz targets found such in gltf-json's validation and mesh-loader's
//! COLLADA reader) becomes an error naming the file, not a crash of mpao or of a batch. The
//! panic's own message is kept out of stderr while guarded; the error carries it.

use crate::error::{Error, Result};
use std::cell::Cell;
use std::panic::AssertUnwindSafe;
use std::path::Path;

thread_local! {
    static GUARDED: Cell<bool> = const { Cell::new(false) };
}

static QUIET_HOOK: std::sync::Once = std::sync::Once::new();

/// Runs `read` (a third-party reader on `path`'s content); a panic in it is an `Invalid` error
/// on `path`, its `what`, with the panic's message.
pub fn guarded<T>(path: &Path, what: &str, read: impl FnOnce() -> Result<T>) -> Result<T> {
    catch(read).unwrap_or_else(|msg| {
        Err(Error::invalid(path, what, format!("malformed: the {what} reader failed on it ({msg})")))
    })
}

/// Runs `read`; a panic in it is `Err` with the panic's message (kept out of stderr).
pub fn catch<T>(read: impl FnOnce() -> T) -> std::result::Result<T, String> {
    QUIET_HOOK.call_once(|| {
        // Panics elsewhere are reported as before, by the hook in place.
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if !GUARDED.with(Cell::get) {
                previous(info)
            }
        }));
    });
    let was = GUARDED.with(|g| g.replace(true));
    let r = std::panic::catch_unwind(AssertUnwindSafe(read));
    GUARDED.with(|g| g.set(was));
    r.map_err(|payload| {
        payload
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "no message".into())
    })
}
