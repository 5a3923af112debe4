//! Numpy arrays into Rust slices without copying when they are already contiguous.
use std::borrow::Cow;

use numpy::PyReadonlyArray1;

/// The elements of a 1-D array as a slice: borrowed when the array is contiguous, copied otherwise.
pub fn contiguous<'a, T: numpy::Element + Clone>(array: &'a PyReadonlyArray1<'_, T>) -> Cow<'a, [T]> {
    match array.as_slice() {
        Ok(slice) => Cow::Borrowed(slice),
        Err(_) => Cow::Owned(array.as_array().to_vec()),
    }
}
