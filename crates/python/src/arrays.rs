//! Numpy arrays into Rust slices without copying when they are already contiguous.
use std::borrow::Cow;

use numpy::ndarray::Dimension;
use numpy::{PyReadonlyArray, PyUntypedArrayMethods};

/// The elements of an array in row-major order as a slice: borrowed when the array is C-contiguous,
/// copied otherwise.
pub fn contiguous<'a, T: numpy::Element + Clone, D: Dimension>(
    array: &'a PyReadonlyArray<'_, T, D>,
) -> Cow<'a, [T]> {
    if array.is_c_contiguous() {
        if let Ok(slice) = array.as_slice() {
            return Cow::Borrowed(slice);
        }
    }
    Cow::Owned(array.as_array().iter().cloned().collect())
}
