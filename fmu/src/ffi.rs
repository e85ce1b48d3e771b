//! What the FMI 3.0 and 2.0 functions of the binary ([`crate::api`], [`crate::api2`])
//! share: arguments from C checked into Rust values, and the text of a caught panic.

use crate::instance::FmuError;
use std::ffi::{c_char, CStr};

/// A slice of `n` values at `ptr`; empty for `n == 0` (then `ptr` may be null).
///
/// # Safety
/// A non-null `ptr` points to `n` valid values.
pub(crate) unsafe fn slice<'a, T>(
    ptr: *const T,
    n: usize,
    what: &str,
) -> Result<&'a [T], FmuError> {
    if n == 0 {
        return Ok(&[]);
    }
    if ptr.is_null() {
        return Err(FmuError(format!("{what} is a null pointer for {n} values")));
    }
    // SAFETY: per the caller.
    Ok(unsafe { std::slice::from_raw_parts(ptr, n) })
}

/// As [`slice`], writable.
///
/// # Safety
/// A non-null `ptr` points to `n` valid values that nothing else reads or writes meanwhile.
pub(crate) unsafe fn slice_mut<'a, T>(
    ptr: *mut T,
    n: usize,
    what: &str,
) -> Result<&'a mut [T], FmuError> {
    if n == 0 {
        return Ok(&mut []);
    }
    if ptr.is_null() {
        return Err(FmuError(format!("{what} is a null pointer for {n} values")));
    }
    // SAFETY: per the caller.
    Ok(unsafe { std::slice::from_raw_parts_mut(ptr, n) })
}

/// The text of a panic's payload.
pub(crate) fn panic_text(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "a panic".into())
}

/// A string argument, `None` if null or not UTF-8.
///
/// # Safety
/// A non-null `s` is a NUL-terminated string.
pub(crate) unsafe fn text<'a>(s: *const c_char) -> Option<&'a str> {
    if s.is_null() {
        return None;
    }
    // SAFETY: per the caller.
    unsafe { CStr::from_ptr(s) }.to_str().ok()
}

/// A C string an FMU or its importer passed, lossily as UTF-8; empty for null.
///
/// # Safety
/// A non-null `s` is a NUL-terminated string that lives for the call.
pub(crate) unsafe fn text_lossy(s: *const c_char) -> String {
    if s.is_null() {
        return String::new();
    }
    // SAFETY: per the caller.
    unsafe { CStr::from_ptr(s) }.to_string_lossy().into_owned()
}
