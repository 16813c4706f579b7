//! C API of the attitude filters (`include/attitude.h`, generated from this crate by cbindgen).
//!
//! Each filter (`robust`, the default; `mahony`; `madgwick`) in each precision (`f32` for
//! firmware, `f64`) is a caller-allocated object: a plain array of `uint64_t` whose size is a
//! constant of the header, so the caller places it in a static, on the stack or in its own pool —
//! this crate never allocates. Functions take a pointer to the object and return an `int32_t`:
//! `ATT_OK` (0) or a negative `ATT_ERR_*` code; `*_update` returns the status bits (`ATT_STATUS_*`,
//! `≥ 0`) or a negative code. No function panics or reads through a null pointer: a null pointer,
//! an object that was not initialized, bad parameters, non-finite values where a finite one is
//! required and malformed saved states all give error codes and leave the object unchanged.
//!
//! Safety contract of every `unsafe extern "C"` function (stated once here instead of on each):
//! every non-null pointer points to memory of the documented size (objects: their
//! `ATT_*_SIZE` bytes, aligned to 8; vectors: 3 scalars; quaternions: 4 scalars; buffers: the
//! given length), and an object is used by one thread (or interrupt) at a time.
//!
//! Frames and units are those of the Rust core: body-frame angular rate in rad/s, specific
//! force in m/s² (about +9.81 on the up axis at rest), magnetic field in any consistent unit
//! (µT); attitude `q_nav_body` (Hamilton, `w, x, y, z`, maps body vectors into the ENU navigation
//! frame); ZYX Euler angles roll, pitch, yaw in radians.
#![cfg_attr(not(feature = "std"), no_std)]
#![allow(clippy::missing_safety_doc)]

mod aiding;
mod api;
mod mounting;
mod object;
mod settings;
mod state;

pub use aiding::*;
pub use api::*;
pub use mounting::*;
pub use settings::*;

/// Firmware builds (no `std`) stop in a loop on a panic. The API is written so that no panic can
/// occur (all indexing is checked, every input validated); this handler is required to link.
#[cfg(all(not(feature = "std"), not(test)))]
#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    loop {}
}
