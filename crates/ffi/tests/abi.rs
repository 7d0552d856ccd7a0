//! The C ABI from Rust: loading, joint lookup, judging and projecting against the Rust API,
//! and every error path (NULL handles and pointers, bad indices, NaN and zero quaternions,
//! missing folders), with the thread-local error message.

use joint_limits::glam::{Quat, Vec4};
use joint_limits::{Judge, LimitSet};
use joint_limits_ffi::*;
use std::ffi::{CStr, CString, c_int};
use std::ptr;

const DIR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/h36m/paper");

fn last_error() -> String {
    // SAFETY: `jl_last_error` never returns NULL and its string lives until the next failing
    // call on this thread; it is copied at once.
    unsafe { CStr::from_ptr(jl_last_error()) }.to_string_lossy().into_owned()
}

fn load(dir: &str) -> *mut JlLimits {
    let dir = CString::new(dir).unwrap();
    // SAFETY: a NUL-terminated path.
    unsafe { jl_limits_load(dir.as_ptr()) }
}

/// Frees the handle at the end of a test.
struct Handle(*mut JlLimits);

impl Drop for Handle {
    fn drop(&mut self) {
        // SAFETY: the handle came from `jl_limits_load` and is freed once.
        unsafe { jl_limits_free(self.0) };
    }
}

#[test]
fn the_c_calls_answer_as_the_rust_ones() {
    let set = LimitSet::load(DIR).unwrap();
    let h = Handle(load(DIR));
    assert!(!h.0.is_null(), "{}", last_error());
    // SAFETY: a live handle, NUL-terminated names, 4-float quaternions throughout.
    unsafe {
        assert_eq!(jl_joint_count(h.0), 14);
        // The header's order: the names' byte order.
        let names: Vec<&[u8]> = (0..14).map(|i| CStr::from_ptr(jl_joint_name(h.0, i)).to_bytes()).collect();
        assert!(names.is_sorted(), "{names:?}");
        for (i, m) in set.models().enumerate() {
            let name = CString::new(m.joint()).unwrap();
            assert_eq!(jl_joint_index(h.0, name.as_ptr()), i as c_int);
            assert_eq!(CStr::from_ptr(jl_joint_name(h.0, i as c_int)).to_str().unwrap(), m.joint());
            for k in 0..200 {
                let t = k as f32;
                let q = Quat::from_xyzw((t * 0.7).sin(), (t * 0.3).cos(), (t * 1.1).sin(), 1.2).normalize();
                let a = q.to_array();
                assert_eq!(jl_probability(h.0, i as c_int, a.as_ptr()), m.probability(q));
                assert_eq!(jl_is_valid(h.0, i as c_int, a.as_ptr()), c_int::from(m.is_valid(q)));
                let (mut out, mut moved) = ([0.0f32; 4], -1.0f32);
                let rc = jl_project(h.0, i as c_int, a.as_ptr(), out.as_mut_ptr(), &mut moved);
                let p = m.project(q, Judge::Discriminator).unwrap();
                assert_eq!((out, moved), (p.rotation.to_array(), p.angle));
                assert_eq!(rc, c_int::from(p.outcome == joint_limits::Outcome::MapOnly));
                if rc == 0 {
                    assert_eq!(jl_is_valid(h.0, i as c_int, out.as_ptr()), 1);
                    // Projecting a valid rotation gives it back, moved 0; q_out may be q_in.
                    let mut again = out;
                    assert_eq!(jl_project(h.0, i as c_int, again.as_ptr(), again.as_mut_ptr(), ptr::null_mut()), 0);
                    assert_eq!(again, out);
                }
            }
        }
    }
}

#[test]
fn bad_arguments_return_errors_with_messages() {
    let h = Handle(load(DIR));
    let good = [0.0f32, 0.0, 0.0, 1.0];
    // SAFETY: every pointer is NULL, a live handle, a NUL-terminated string or 4 floats.
    unsafe {
        assert!(jl_limits_load(ptr::null()).is_null());
        assert!(last_error().contains("NULL"), "{}", last_error());
        assert!(load("/nonexistent/limits").is_null());
        assert!(last_error().contains("/nonexistent/limits"), "{}", last_error());
        assert_eq!(jl_joint_count(ptr::null()), -1);
        assert_eq!(jl_joint_index(ptr::null(), c"Head".as_ptr()), -1);
        assert_eq!(jl_joint_index(h.0, ptr::null()), -1);
        assert_eq!(jl_joint_index(h.0, c"Tail".as_ptr()), -1);
        assert!(last_error().contains("Tail"));
        assert!(jl_joint_name(h.0, 14).is_null());
        for joint in [-1, 14, c_int::MAX] {
            assert_eq!(jl_probability(h.0, joint, good.as_ptr()), -1.0);
            assert_eq!(jl_is_valid(h.0, joint, good.as_ptr()), -1);
            assert!(last_error().contains("out of range"), "{}", last_error());
        }
        assert_eq!(jl_is_valid(ptr::null(), 0, good.as_ptr()), -1);
        assert!(last_error().contains("handle is NULL"));
        assert_eq!(jl_is_valid(h.0, 0, ptr::null()), -1);
        for bad in [[f32::NAN, 0.0, 0.0, 1.0], [0.0, f32::INFINITY, 0.0, 1.0], [0.0; 4]] {
            assert_eq!(jl_probability(h.0, 0, bad.as_ptr()), -1.0);
            assert_eq!(jl_is_valid(h.0, 0, bad.as_ptr()), -1);
            let mut out = [7.0f32; 4];
            assert_eq!(jl_project(h.0, 0, bad.as_ptr(), out.as_mut_ptr(), ptr::null_mut()), -1);
            assert_eq!(out, [7.0; 4], "nothing written on error");
            assert!(last_error().contains("NaN, infinite or zero"), "{}", last_error());
        }
        assert_eq!(jl_project(h.0, 0, good.as_ptr(), ptr::null_mut(), ptr::null_mut()), -1);
        assert!(last_error().contains("output"));
        assert_eq!(jl_is_valid(h.0, 0, [1e-30f32, 0.0, 0.0, 1e-30].as_ptr()), -1);
        assert!(last_error().contains("zero (length below 1e-10)"), "{}", last_error());
        assert!(load("").is_null());
        assert_eq!(last_error(), "jl_limits_load: the folder path is empty; pass the folder of .jlim files");
        assert!(jl_limits_load(c"bad\xff".as_ptr()).is_null());
        assert!(last_error().contains("is not UTF-8"), "{}", last_error());
        jl_limits_free(ptr::null_mut());
    }
}

/// However long a finite quaternion is, it is the rotation of its unit quaternion: the
/// change into the joint frame no longer overflows past 1.7·10³⁸.
#[test]
fn a_long_quaternion_is_judged_as_its_unit_one() {
    let set = LimitSet::load(DIR).unwrap();
    let h = Handle(load(DIR));
    for (i, m) in set.models().enumerate() {
        let typical = m.map().typical().to_quat_in_frame(m.spec().frame(), m.composition());
        for unit in
            [typical, Quat::from_xyzw(1.0, 0.0, 0.0, 1.0).normalize(), Quat::from_xyzw(1.0, -1.0, 1.0, 1.0) * 0.5]
        {
            // Scaled so that its largest component is `largest`.
            for largest in [1e-9f32, 1e19, 3.4e38] {
                let long = (unit * Vec4::from(unit).abs().max_element().recip() * largest).to_array();
                // SAFETY: a live handle and 4 floats.
                let p = unsafe { jl_probability(h.0, i as c_int, long.as_ptr()) };
                assert!((p - m.probability(unit)).abs() < 1e-4, "{} {unit} at {largest}: {p}", m.joint());
            }
        }
    }
}

/// A call from a thread-exit destructor, after the thread's own storage may be gone, returns
/// its error value instead of aborting the process.
#[test]
fn calls_from_a_thread_exit_destructor_return_errors() {
    use std::sync::atomic::{AtomicI32, Ordering};
    static SEEN: AtomicI32 = AtomicI32::new(0);
    struct AtExit;
    impl Drop for AtExit {
        fn drop(&mut self) {
            // SAFETY: NULL arguments are errors; the message pointer is never NULL.
            let (v, message) = unsafe { (jl_is_valid(ptr::null(), 0, ptr::null()), jl_last_error()) };
            SEEN.store(if message.is_null() { -2 } else { v }, Ordering::SeqCst);
        }
    }
    thread_local!(static AT_EXIT: AtExit = const { AtExit });
    std::thread::spawn(|| {
        // Registered before the error store, so destroyed after it (reverse order).
        AT_EXIT.with(|_| ());
        // SAFETY: a NULL handle is an error; it creates this thread's error store.
        unsafe { jl_is_valid(ptr::null(), 0, ptr::null()) };
    })
    .join()
    .unwrap();
    assert_eq!(SEEN.load(Ordering::SeqCst), -1);
}

#[test]
fn errors_are_per_thread_and_handles_are_shared() {
    let h = load(DIR);
    let shared = h as usize;
    // SAFETY: a NULL handle is an error, recorded on this thread only.
    unsafe { jl_is_valid(ptr::null(), 0, ptr::null()) };
    let here = last_error();
    std::thread::scope(|s| {
        for t in 0..2 {
            s.spawn(move || {
                assert_eq!(last_error(), "", "a fresh thread has no error");
                let q = Quat::from_rotation_x(0.3 * t as f32).to_array();
                // SAFETY: the handle is live for the scope and may be shared between threads.
                let v = unsafe { jl_is_valid(shared as *const JlLimits, 0, q.as_ptr()) };
                assert!(v == 0 || v == 1);
            });
        }
    });
    assert_eq!(last_error(), here);
    // SAFETY: freed once, after the threads are done.
    unsafe { jl_limits_free(h) };
}
