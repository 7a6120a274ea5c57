//! Turning the host's raw pointers into Rust references, slices and strings, refusing NULL (when
//! something must be there) and misaligned pointers with a [`Failure`] that names the argument.
//!
//! Every function here trusts the FMI contract for what it cannot check: a non-NULL pointer points
//! to as many valid elements as the count says, alive and not aliased during the call.

use super::guard::Failure;
use super::types::fmi2String;
use std::ffi::CStr;

fn check_pointer<T>(ptr: *const T, what: &str) -> Result<(), Failure> {
    if ptr.is_null() {
        Err(Failure::refused(format!("{what} is NULL")))
    } else if !ptr.is_aligned() {
        Err(Failure::refused(format!(
            "{what} is not aligned for its type"
        )))
    } else {
        Ok(())
    }
}

/// The `n` elements at `ptr`, read-only; NULL is fine when `n` is 0.
///
/// # Safety
/// A non-NULL `ptr` points to `n` initialized elements that live and stay unchanged for `'a`.
pub unsafe fn input_slice<'a, T>(ptr: *const T, n: usize, what: &str) -> Result<&'a [T], Failure> {
    if n == 0 {
        return Ok(&[]);
    }
    check_pointer(ptr, what)?;
    // SAFETY: non-NULL and aligned (checked); length and lifetime by this function's contract.
    Ok(unsafe { std::slice::from_raw_parts(ptr, n) })
}

/// The `n` elements at `ptr`, to be written; NULL is fine when `n` is 0.
///
/// # Safety
/// A non-NULL `ptr` points to `n` elements writable by this call alone for `'a`.
pub unsafe fn output_slice<'a, T>(
    ptr: *mut T,
    n: usize,
    what: &str,
) -> Result<&'a mut [T], Failure> {
    if n == 0 {
        return Ok(&mut []);
    }
    check_pointer(ptr, what)?;
    // SAFETY: non-NULL and aligned (checked); length, exclusivity and lifetime by the contract.
    Ok(unsafe { std::slice::from_raw_parts_mut(ptr, n) })
}

/// The one element at `ptr`, to be written or read-modified.
///
/// # Safety
/// A non-NULL `ptr` points to one element writable by this call alone for `'a`.
pub unsafe fn output_ref<'a, T>(ptr: *mut T, what: &str) -> Result<&'a mut T, Failure> {
    check_pointer(ptr, what)?;
    // SAFETY: non-NULL and aligned (checked); validity and exclusivity by the contract.
    Ok(unsafe { &mut *ptr })
}

/// A copy of the C string at `ptr` (invalid UTF-8 replaced), or `None` for NULL.
///
/// # Safety
/// A non-NULL `ptr` points to a NUL-terminated string alive during the call.
pub unsafe fn copy_text(ptr: fmi2String) -> Option<String> {
    if ptr.is_null() {
        return None;
    }
    // SAFETY: non-NULL, NUL-terminated and alive by this function's contract.
    Some(
        unsafe { CStr::from_ptr(ptr) }
            .to_string_lossy()
            .into_owned(),
    )
}

/// Copies of the `n` C strings at `ptr`; NULL array (with `n` > 0) or NULL entry refused.
///
/// # Safety
/// As [`input_slice`] for the array, as [`copy_text`] for each entry.
pub unsafe fn copy_texts(
    ptr: *const fmi2String,
    n: usize,
    what: &str,
) -> Result<Vec<String>, Failure> {
    // SAFETY: forwarded contract.
    let pointers = unsafe { input_slice(ptr, n, what)? };
    pointers
        .iter()
        .enumerate()
        .map(|(i, &p)| {
            // SAFETY: forwarded contract for each entry.
            unsafe { copy_text(p) }.ok_or_else(|| Failure::refused(format!("{what}[{i}] is NULL")))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn null_is_refused_unless_empty() {
        // SAFETY: NULL pointers only, never dereferenced.
        unsafe {
            assert!(input_slice::<u32>(std::ptr::null(), 0, "vr[]")
                .unwrap()
                .is_empty());
            let err = input_slice::<u32>(std::ptr::null(), 2, "vr[]").unwrap_err();
            assert_eq!(err, Failure::refused("vr[] is NULL"));
            assert!(output_slice::<f64>(std::ptr::null_mut(), 1, "value[]").is_err());
            assert!(output_ref::<f64>(std::ptr::null_mut(), "size").is_err());
            assert_eq!(copy_text(std::ptr::null()), None);
        }
    }

    #[test]
    fn misaligned_is_refused() {
        let words = [0u64; 2];
        let misaligned = words.as_ptr().cast::<u8>().wrapping_add(1).cast::<f64>();
        // SAFETY: the pointer is refused before any read.
        let err = unsafe { input_slice(misaligned, 1, "value[]") }.unwrap_err();
        assert_eq!(err, Failure::refused("value[] is not aligned for its type"));
    }

    #[test]
    fn texts_are_copied_and_null_entries_refused() {
        let strings = [c"logEvents".as_ptr(), std::ptr::null()];
        // SAFETY: both arrays are alive; entries are NUL-terminated or NULL.
        unsafe {
            assert_eq!(
                copy_texts(strings.as_ptr(), 1, "categories").unwrap(),
                ["logEvents"]
            );
            let err = copy_texts(strings.as_ptr(), 2, "categories").unwrap_err();
            assert_eq!(err, Failure::refused("categories[1] is NULL"));
        }
    }
}
