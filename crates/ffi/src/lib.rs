//! A C ABI for joint-limits: the functions declared in `include/joint_limits.h`.
//!
//! Every function checks its pointers and indices, and NaN quaternions, returns its error
//! value on bad input and records a message that `jl_last_error` returns on the same thread.
//! Bodies run inside `catch_unwind`, so a Rust panic becomes an error return, never an unwind
//! into C. The handle is immutable once loaded (the look-up maps' projection tables are built
//! once, thread-safely), so it may be shared between threads.

use joint_limits::glam::Quat;
use joint_limits::{Judge, LimitSet, Outcome, ProjectError};
use std::cell::RefCell;
use std::ffi::{CStr, CString, c_char, c_float, c_int};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::ptr;

/// A loaded set of limits, opaque to C.
pub struct JlLimits {
    set: LimitSet,
    /// The joints' names, NUL-terminated, in the set's order (the C index).
    names: Vec<CString>,
}

impl JlLimits {
    /// A handle of `set`, for Rust code that holds limits already (C calls `jl_limits_load`);
    /// `Box::into_raw` of it is what `jl_limits_load` returns.
    #[must_use]
    pub fn from_set(set: LimitSet) -> Box<Self> {
        let names = set.models().map(|m| CString::new(m.joint()).unwrap_or_default()).collect();
        Box::new(Self { set, names })
    }
}

thread_local! {
    /// This thread's last error message.
    static LAST_ERROR: RefCell<CString> = RefCell::new(CString::default());
}

/// Records `message` as this thread's last error.
fn set_error(message: impl Into<String>) {
    // A message with an interior NUL is cut there rather than lost.
    let mut bytes = message.into().into_bytes();
    if let Some(nul) = bytes.iter().position(|&b| b == 0) {
        bytes.truncate(nul);
    }
    let message = CString::new(bytes).unwrap_or_default();
    // A call from a thread-exit destructor may come after this thread's storage is gone: the
    // message is then lost, but the call still returns its error value.
    let _ = LAST_ERROR.try_with(|e| *e.borrow_mut() = message);
}

/// Runs `body`, turning a panic into `on_panic` and an error message that carries the panic's.
fn guard<T>(on_panic: T, body: impl FnOnce() -> T) -> T {
    catch_unwind(AssertUnwindSafe(body)).unwrap_or_else(|payload| {
        let what = payload
            .downcast_ref::<&str>()
            .copied()
            .or_else(|| payload.downcast_ref::<String>().map(String::as_str))
            .unwrap_or("no message");
        set_error(format!("internal error: a panic was caught at the C boundary: {what}"));
        on_panic
    })
}

/// What a call reads through its handle and joint index: the model, or why not.
fn model<'a>(limits: *const JlLimits, joint: c_int, what: &str) -> Result<&'a joint_limits::JointModel, ()> {
    // SAFETY: a non-null `limits` is, by the header's contract, a pointer returned by
    // `jl_limits_load` and not yet freed; the handle is never mutated after loading.
    let Some(limits) = (unsafe { limits.as_ref() }) else {
        set_error(format!("{what}: the limits handle is NULL"));
        return Err(());
    };
    let count = limits.set.len();
    let index = usize::try_from(joint).ok().filter(|&j| j < count);
    let Some(j) = index else {
        set_error(format!(
            "{what}: joint index {joint} is out of range (the limits hold {count} joints, 0 to {})",
            count as i64 - 1
        ));
        return Err(());
    };
    limits.set.models().nth(j).ok_or(())
}

/// Reads the quaternion `(x, y, z, w)` at `q`, refusing NULL and non-finite or (nearly) zero
/// values; any other length is the same rotation.
fn read_quat(q: *const c_float, what: &str) -> Result<Quat, ()> {
    if q.is_null() {
        set_error(format!("{what}: the quaternion pointer is NULL"));
        return Err(());
    }
    // SAFETY: `q` is non-null and, by the header's contract, points to 4 readable floats;
    // unaligned reads accept any float pointer C may pass.
    let v: [f32; 4] = std::array::from_fn(|i| unsafe { q.add(i).read_unaligned() });
    let quat = Quat::from_array(v);
    // The core's own refusal (`DecomposeError`): a squared length below 10⁻²⁰. A longer one,
    // however long, is decomposed without overflow.
    if !quat.is_finite() || quat.length_squared() < 1e-20 {
        set_error(format!(
            "{what}: the quaternion ({}, {}, {}, {}) is NaN, infinite or zero (length below 1e-10)",
            v[0], v[1], v[2], v[3]
        ));
        return Err(());
    }
    Ok(quat)
}

/// Loads every `.jlim` file of the folder `dir`; NULL on error.
///
/// # Safety
/// `dir` must be NULL or point to a NUL-terminated string.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn jl_limits_load(dir: *const c_char) -> *mut JlLimits {
    guard(ptr::null_mut(), || {
        if dir.is_null() {
            set_error("jl_limits_load: the folder path is NULL");
            return ptr::null_mut();
        }
        // SAFETY: `dir` is non-null and, by the caller's contract, NUL-terminated.
        let dir = unsafe { CStr::from_ptr(dir) };
        let Ok(dir) = dir.to_str() else {
            let shown = joint_limits::shown(&dir.to_string_lossy()).to_string();
            set_error(format!("jl_limits_load: the folder path '{shown}' is not UTF-8; pass a UTF-8 path"));
            return ptr::null_mut();
        };
        if dir.is_empty() {
            set_error("jl_limits_load: the folder path is empty; pass the folder of .jlim files");
            return ptr::null_mut();
        }
        match LimitSet::load(dir) {
            Ok(set) => Box::into_raw(JlLimits::from_set(set)),
            Err(e) => {
                set_error(format!("jl_limits_load: {e}"));
                ptr::null_mut()
            }
        }
    })
}

/// This thread's last error message (`""` if none), valid until the next failing call on
/// this thread. Never NULL.
#[unsafe(no_mangle)]
pub extern "C" fn jl_last_error() -> *const c_char {
    // The pointer stays valid after the borrow: the CString's heap buffer only changes when a
    // later failing call on this thread replaces it. After the thread's storage is gone (a
    // thread-exit destructor), a static empty string.
    LAST_ERROR.try_with(|e| e.borrow().as_ptr()).unwrap_or(c"".as_ptr())
}

/// Frees limits returned by [`jl_limits_load`]; NULL is ignored.
///
/// # Safety
/// `limits` must be NULL or a pointer returned by `jl_limits_load`, not yet freed, with no
/// other call on it in progress.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn jl_limits_free(limits: *mut JlLimits) {
    guard((), || {
        if !limits.is_null() {
            // SAFETY: by the caller's contract `limits` came from `Box::into_raw` in
            // `jl_limits_load` and is freed once.
            drop(unsafe { Box::from_raw(limits) });
        }
    });
}

/// The index of the joint called `name`, or −1.
///
/// # Safety
/// `limits` must be NULL or a live handle; `name` NULL or a NUL-terminated string.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn jl_joint_index(limits: *const JlLimits, name: *const c_char) -> c_int {
    guard(-1, || {
        // SAFETY: a non-null `limits` is a live handle (the caller's contract).
        let Some(limits) = (unsafe { limits.as_ref() }) else {
            set_error("jl_joint_index: the limits handle is NULL");
            return -1;
        };
        if name.is_null() {
            set_error("jl_joint_index: the joint name is NULL");
            return -1;
        }
        // SAFETY: `name` is non-null and NUL-terminated (the caller's contract).
        let name = unsafe { CStr::from_ptr(name) };
        match limits.names.iter().position(|n| n.as_c_str() == name) {
            Some(i) => c_int::try_from(i).unwrap_or(-1),
            None => {
                set_error(format!("jl_joint_index: no joint '{}' in these limits", name.to_string_lossy()));
                -1
            }
        }
    })
}

/// The number of joints, or −1 for a NULL handle.
///
/// # Safety
/// `limits` must be NULL or a live handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn jl_joint_count(limits: *const JlLimits) -> c_int {
    guard(-1, || {
        // SAFETY: a non-null `limits` is a live handle (the caller's contract).
        match unsafe { limits.as_ref() } {
            Some(l) => c_int::try_from(l.set.len()).unwrap_or(c_int::MAX),
            None => {
                set_error("jl_joint_count: the limits handle is NULL");
                -1
            }
        }
    })
}

/// The name of joint `joint`, owned by the handle, or NULL.
///
/// # Safety
/// `limits` must be NULL or a live handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn jl_joint_name(limits: *const JlLimits, joint: c_int) -> *const c_char {
    guard(ptr::null(), || {
        if model(limits, joint, "jl_joint_name").is_err() {
            return ptr::null();
        }
        // SAFETY: `model` has checked that `limits` is non-null (a live handle).
        let limits = unsafe { &*limits };
        limits.names[joint as usize].as_ptr()
    })
}

/// The probability that `q_xyzw` is a valid rotation of `joint`, or −1.
///
/// # Safety
/// `limits` must be NULL or a live handle; `q_xyzw` NULL or 4 readable floats.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn jl_probability(limits: *const JlLimits, joint: c_int, q_xyzw: *const c_float) -> c_float {
    guard(-1.0, || {
        let Ok(m) = model(limits, joint, "jl_probability") else { return -1.0 };
        let Ok(q) = read_quat(q_xyzw, "jl_probability") else { return -1.0 };
        m.probability(q)
    })
}

/// 1 if `q_xyzw` is a valid rotation of `joint`, 0 if not, −1 for bad arguments.
///
/// # Safety
/// As [`jl_probability`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn jl_is_valid(limits: *const JlLimits, joint: c_int, q_xyzw: *const c_float) -> c_int {
    guard(-1, || {
        let Ok(m) = model(limits, joint, "jl_is_valid") else { return -1 };
        let Ok(q) = read_quat(q_xyzw, "jl_is_valid") else { return -1 };
        c_int::from(m.is_valid(q))
    })
}

/// The nearest valid rotation to `q_in` into `q_out`, the angle moved into `*moved_rad` (if not
/// NULL): 0 on success, 1 if only the map's answer was found, −1 for bad arguments, −2 if the
/// limits accept nothing.
///
/// # Safety
/// `limits` must be NULL or a live handle; `q_in` NULL or 4 readable floats; `q_out` NULL or 4
/// writable floats (it may be `q_in`); `moved_rad` NULL or one writable float.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn jl_project(
    limits: *const JlLimits,
    joint: c_int,
    q_in: *const c_float,
    q_out: *mut c_float,
    moved_rad: *mut c_float,
) -> c_int {
    guard(-1, || {
        let Ok(m) = model(limits, joint, "jl_project") else { return -1 };
        let Ok(q) = read_quat(q_in, "jl_project") else { return -1 };
        if q_out.is_null() {
            set_error("jl_project: the output quaternion pointer is NULL");
            return -1;
        }
        let p = match m.project(q, Judge::Discriminator) {
            Ok(p) => p,
            Err(ProjectError::EmptyLimits) => {
                set_error(format!("jl_project: the limits of {} accept no rotation", m.joint()));
                return -2;
            }
            Err(e) => {
                set_error(format!("jl_project: {e}"));
                return -1;
            }
        };
        for (i, v) in p.rotation.to_array().into_iter().enumerate() {
            // SAFETY: `q_out` is non-null and points to 4 writable floats (the caller's
            // contract); unaligned writes accept any float pointer.
            unsafe { q_out.add(i).write_unaligned(v) };
        }
        if !moved_rad.is_null() {
            // SAFETY: `moved_rad` is non-null and points to one writable float.
            unsafe { moved_rad.write_unaligned(p.angle) };
        }
        c_int::from(p.outcome == Outcome::MapOnly)
    })
}
