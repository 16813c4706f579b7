//! Saved states as plain bytes: `"ATTS"`, the format version (`u16`), the object kind (`u8`), the
//! scalar size (`u8`: 4 or 8), then every field of the filter's state in declaration order,
//! little-endian (scalars as IEEE 754 bits, counters `u32`, flags one byte 0/1). The bytes are the
//! same on every target, so a state saved on the host can be restored on the firmware of the same
//! version. Restoring checks the header, the length, every flag byte, that every scalar is finite
//! and every quaternion a unit one (|‖q‖ − 1| ≤ 1e-3): a damaged buffer is refused, never loaded.
//!
//! One function per state type lists its fields ([`SavedState::visit`]); saving, restoring and
//! counting the bytes all walk that one list, and it destructures the state exhaustively, so a
//! field added to a state type is a compile error here until it is saved too.

use attitude::filter::complementary::ComplementaryState;
use attitude::filter::mahony::MahonyState;
use attitude::filter::robust::bias::BiasFilter;
use attitude::filter::robust::gate::AccGate;
use attitude::filter::robust::mag_delay::MagDelay;
use attitude::filter::robust::motion::{BlockMode, MotionBias};
use attitude::filter::robust::recovery::Recovery;
use attitude::filter::robust::rest::RestDetector;
use attitude::filter::robust::{MagState, RobustState};
use attitude::filter::ClipDetector;
use attitude::nalgebra::Quaternion;
use attitude::rotation::quat_to_wxyz;
use attitude::{Mat3, Quat, Real, Vec3};

use crate::api::{ATT_ERR_BUFFER_TOO_SMALL, ATT_ERR_STATE, ATT_STATE_VERSION};

/// A scalar type of the API (`f32`, `f64`) and its little-endian bytes.
pub trait Scalar: Real {
    /// Bytes per scalar.
    const BYTES: usize;
    /// Writes `self` into `out` (`out.len() == BYTES`).
    fn put(self, out: &mut [u8]);
    /// Reads one scalar (`b.len() == BYTES`).
    fn get(b: &[u8]) -> Self;
}

impl Scalar for f32 {
    const BYTES: usize = 4;
    fn put(self, out: &mut [u8]) {
        out.copy_from_slice(&self.to_le_bytes());
    }
    fn get(b: &[u8]) -> Self {
        let mut a = [0u8; 4];
        a.copy_from_slice(b);
        f32::from_le_bytes(a)
    }
}

impl Scalar for f64 {
    const BYTES: usize = 8;
    fn put(self, out: &mut [u8]) {
        out.copy_from_slice(&self.to_le_bytes());
    }
    fn get(b: &[u8]) -> Self {
        let mut a = [0u8; 8];
        a.copy_from_slice(b);
        f64::from_le_bytes(a)
    }
}

/// Something that walks a state's fields (saving reads them, restoring writes them).
pub trait Visit<T> {
    /// A scalar field.
    fn real(&mut self, x: &mut T);
    /// A boolean field.
    fn flag(&mut self, b: &mut bool);
    /// A counter field.
    fn count(&mut self, n: &mut u32);
    /// An enumeration's code, `0..len` (saved as a counter; restoring refuses a code out of
    /// range).
    fn code(&mut self, n: &mut u32, len: u32) {
        self.count(n);
        if *n >= len {
            self.invalid();
        }
    }
    /// Marks the walk as failed (restoring refuses the buffer; saving ignores it).
    fn invalid(&mut self) {}
    /// A unit quaternion field (`w, x, y, z`).
    fn quat(&mut self, q: &mut Quat<T>);
}

/// A filter state that can be saved.
pub trait SavedState<T: Real>: Copy {
    /// Walks every field in declaration order.
    fn visit(&mut self, v: &mut dyn Visit<T>);
}

fn vec3<T: Real>(v: &mut dyn Visit<T>, x: &mut Vec3<T>) {
    for c in x.iter_mut() {
        v.real(c);
    }
}

fn mat3<T: Real>(v: &mut dyn Visit<T>, m: &mut Mat3<T>) {
    for c in m.iter_mut() {
        v.real(c);
    }
}

impl<T: Real> SavedState<T> for ComplementaryState<T> {
    fn visit(&mut self, v: &mut dyn Visit<T>) {
        let ComplementaryState {
            q_nav_body,
            initialized,
            heading_initialized,
            time_since_init_s,
            recovery_s,
            last_gyr_rad_s,
        } = self;
        v.quat(q_nav_body);
        v.flag(initialized);
        v.flag(heading_initialized);
        v.real(time_since_init_s);
        v.real(recovery_s);
        vec3(v, last_gyr_rad_s);
    }
}

impl<T: Real> SavedState<T> for MahonyState<T> {
    fn visit(&mut self, v: &mut dyn Visit<T>) {
        let MahonyState {
            core,
            gyr_bias_rad_s,
        } = self;
        core.visit(v);
        vec3(v, gyr_bias_rad_s);
    }
}

impl<T: Real> SavedState<T> for RobustState<T> {
    /// The fields in the order of the saved format (`ATT_STATE_VERSION`), which the state's
    /// split into one sub-state per concept did not change: the sub-states are walked where
    /// their fields stood.
    fn visit(&mut self, v: &mut dyn Visit<T>) {
        let RobustState {
            q_i_b,
            q_e1_i,
            delta_rad,
            acc_lp_i,
            acc_lp_rate_i,
            acc_n,
            acc_time_s,
            acc_initialized,
            last_w_m_rad_s,
            last_w_rad_s,
            last_rate_rad_s,
            has_rate,
            dt_nominal_s,
            bias,
            motion,
            rest,
            recovery,
            gate,
            mag,
            unc,
            mag_delay,
            acc_clip,
        } = self;
        let BiasFilter {
            bias_rad_s,
            bias_p,
            gyr_scale_error,
            gyr_scale_p,
            gyr_scale_bias_cov,
        } = bias;
        let MotionBias {
            c_lp,
            c_lp_rate,
            cw_lp,
            cw_lp_rate,
            blk_t_s,
            blk_n,
            blk_acc_n,
            blk_mode,
            blk_motion,
            blk_c,
            blk_cw,
            blk_z,
            innov_pow_rad2_s,
        } = motion;
        v.quat(q_i_b);
        v.quat(q_e1_i);
        v.real(delta_rad);
        vec3(v, acc_lp_i);
        vec3(v, acc_lp_rate_i);
        mat3(v, c_lp);
        mat3(v, c_lp_rate);
        v.count(acc_n);
        v.real(acc_time_s);
        v.flag(acc_initialized);
        vec3(v, bias_rad_s);
        mat3(v, bias_p);
        vec3(v, gyr_scale_error);
        mat3(v, gyr_scale_p);
        mat3(v, gyr_scale_bias_cov);
        mat3(v, cw_lp);
        mat3(v, cw_lp_rate);
        vec3(v, last_w_m_rad_s);
        v.real(blk_t_s);
        v.count(blk_n);
        v.count(blk_acc_n);
        let mut mode = u32::from(*blk_mode);
        v.code(&mut mode, 4);
        *blk_mode = BlockMode::try_from(mode).unwrap_or_default();
        v.flag(blk_motion);
        mat3(v, blk_c);
        mat3(v, blk_cw);
        vec3(v, blk_z);
        rest_fields(v, rest);
        vec3(v, last_w_rad_s);
        v.real(last_rate_rad_s);
        v.flag(has_rate);
        v.real(dt_nominal_s);
        let Recovery {
            remaining_s,
            elapsed_s,
            quiet_s,
            quiet,
            heading_open,
            since_s: recovery_since_s,
        } = recovery;
        v.real(remaining_s);
        v.real(elapsed_s);
        v.real(quiet_s);
        v.flag(quiet);
        v.flag(heading_open);
        v.real(recovery_since_s);
        gate_fields(v, gate);
        mag_fields(v, mag);
        v.real(&mut unc.tilt_var_rad2);
        v.real(&mut unc.heading_var_rad2);
        v.real(&mut unc.heading_bias_rad);
        v.real(&mut unc.tilt_bias_var_rad2);
        vec3(v, &mut unc.heading_k_sens);
        mag_delay_fields(v, mag_delay);
        let ClipDetector { extreme, repeated } = acc_clip;
        for x in extreme.iter_mut() {
            v.real(x);
        }
        for b in repeated.iter_mut() {
            v.flag(b);
        }
        v.real(innov_pow_rad2_s);
    }
}

/// The rest detector's fields, in the saved order.
fn rest_fields<T: Real>(v: &mut dyn Visit<T>, x: &mut RestDetector<T>) {
    let RestDetector {
        gyr_lp,
        acc_lp,
        gyr_n,
        acc_n,
        acc_ok,
        time_s,
        at_rest,
    } = x;
    vec3(v, gyr_lp);
    vec3(v, acc_lp);
    v.count(gyr_n);
    v.count(acc_n);
    v.flag(acc_ok);
    v.real(time_s);
    v.flag(at_rest);
}

/// The accelerometer gate's fields, in the saved order.
fn gate_fields<T: Real>(v: &mut dyn Visit<T>, x: &mut AccGate<T>) {
    let AccGate {
        lp_i,
        n,
        gated_s,
        gated_rot_rad,
        disagree_s,
        w_lp,
        rot_m_s2,
        armed,
        drift_env_rad,
        dv_i,
        dp_i,
        path_m_s,
        snap_q_e1_i,
        snap_lp_i,
        snap_lp_rate_i,
        snap_bias_rad_s,
        snap_gyr_scale_error,
        bias_h_var,
        agree_s,
    } = x;
    vec3(v, lp_i);
    v.count(n);
    v.real(gated_s);
    v.real(gated_rot_rad);
    v.real(disagree_s);
    vec3(v, w_lp);
    v.real(rot_m_s2);
    v.flag(armed);
    v.real(drift_env_rad);
    vec3(v, dv_i);
    vec3(v, dp_i);
    v.real(path_m_s);
    v.quat(snap_q_e1_i);
    vec3(v, snap_lp_i);
    vec3(v, snap_lp_rate_i);
    vec3(v, snap_bias_rad_s);
    vec3(v, snap_gyr_scale_error);
    v.real(bias_h_var);
    v.real(agree_s);
}

/// The magnetometer part's fields, in the saved order.
fn mag_fields<T: Real>(v: &mut dyn Visit<T>, x: &mut MagState<T>) {
    let MagState {
        heading_initialized,
        cur_n,
        cur_norm,
        cur_dip_rad,
        ref_norm,
        ref_dip_rad,
        ref_n,
        ref_confirmed,
        disturbed,
        undisturbed_time_s,
        rejection_time_s,
        cand_norm,
        cand_dip_rad,
        cand_n,
        cand_time_s,
        since_s,
        rejected_for_s,
        psi_lp_rad,
        w_b,
        w_k,
    } = x;
    v.flag(heading_initialized);
    v.count(cur_n);
    v.real(cur_norm);
    v.real(cur_dip_rad);
    v.real(ref_norm);
    v.real(ref_dip_rad);
    v.count(ref_n);
    v.flag(ref_confirmed);
    v.flag(disturbed);
    v.real(undisturbed_time_s);
    v.real(rejection_time_s);
    v.real(cand_norm);
    v.real(cand_dip_rad);
    v.count(cand_n);
    v.real(cand_time_s);
    v.real(since_s);
    v.real(rejected_for_s);
    v.real(psi_lp_rad);
    vec3(v, w_b);
    vec3(v, w_k);
}

/// The latency estimate's fields, in the saved order.
fn mag_delay_fields<T: Real>(v: &mut dyn Visit<T>, x: &mut MagDelay<T>) {
    let MagDelay {
        delay_s,
        blk_t_s,
        blk_m,
        blk_w,
        prev_m,
        prev_w,
        prev_t_s,
        prev_n,
        sxy,
        sxx,
        syy,
        n,
        blocks,
    } = x;
    v.real(delay_s);
    v.real(blk_t_s);
    vec3(v, blk_m);
    vec3(v, blk_w);
    for x in prev_m.iter_mut().chain(prev_w.iter_mut()) {
        vec3(v, x);
    }
    for x in prev_t_s.iter_mut() {
        v.real(x);
    }
    v.count(prev_n);
    v.real(sxy);
    v.real(sxx);
    v.real(syy);
    v.real(n);
    v.count(blocks);
}

/// Header length: magic (4), version (2), kind (1), scalar size (1).
const HEADER: usize = 8;
const MAGIC: &[u8; 4] = b"ATTS";

struct Writer<'a> {
    out: &'a mut [u8],
    pos: usize,
    overflow: bool,
}

impl Writer<'_> {
    fn bytes(&mut self, b: &[u8]) {
        match self.out.get_mut(self.pos..self.pos + b.len()) {
            Some(dst) => dst.copy_from_slice(b),
            None => self.overflow = true,
        }
        self.pos += b.len();
    }
}

impl<T: Scalar> Visit<T> for Writer<'_> {
    fn real(&mut self, x: &mut T) {
        let mut b = [0u8; 8];
        if let Some(dst) = b.get_mut(..T::BYTES) {
            x.put(dst);
            self.bytes(dst);
        }
    }
    fn flag(&mut self, b: &mut bool) {
        self.bytes(&[u8::from(*b)]);
    }
    fn count(&mut self, n: &mut u32) {
        self.bytes(&n.to_le_bytes());
    }
    fn quat(&mut self, q: &mut Quat<T>) {
        for mut c in quat_to_wxyz(q) {
            self.real(&mut c);
        }
    }
}

struct Reader<'a> {
    data: &'a [u8],
    pos: usize,
    ok: bool,
}

impl<'a> Reader<'a> {
    fn bytes(&mut self, n: usize) -> Option<&'a [u8]> {
        let b = self.data.get(self.pos..self.pos + n);
        self.pos += n;
        if b.is_none() {
            self.ok = false;
        }
        b
    }
}

impl<T: Scalar> Visit<T> for Reader<'_> {
    fn invalid(&mut self) {
        self.ok = false;
    }
    fn real(&mut self, x: &mut T) {
        if let Some(b) = self.bytes(T::BYTES) {
            let v = T::get(b);
            if v.is_finite_val() {
                *x = v;
            } else {
                self.ok = false;
            }
        }
    }
    fn flag(&mut self, b: &mut bool) {
        match self.bytes(1) {
            Some([0]) => *b = false,
            Some([1]) => *b = true,
            _ => self.ok = false,
        }
    }
    fn count(&mut self, n: &mut u32) {
        if let Some(b) = self.bytes(4) {
            *n = u32::from_le_bytes([b[0], b[1], b[2], b[3]]);
        }
    }
    fn quat(&mut self, q: &mut Quat<T>) {
        let mut c = [T::zero(); 4];
        for x in c.iter_mut() {
            self.real(x);
        }
        let raw = Quaternion::new(c[0], c[1], c[2], c[3]);
        if (raw.norm() - T::one()).abs() <= T::lit(1e-3) {
            // Kept as saved (not renormalized), so a restored run continues bit for bit.
            *q = Quat::new_unchecked(raw);
        } else {
            self.ok = false;
        }
    }
}

/// Counts the bytes of a state (the `ATT_*_STATE_SIZE` constants are checked against it).
struct Counter(usize);

impl<T: Scalar> Visit<T> for Counter {
    fn real(&mut self, _: &mut T) {
        self.0 += T::BYTES;
    }
    fn flag(&mut self, _: &mut bool) {
        self.0 += 1;
    }
    fn count(&mut self, _: &mut u32) {
        self.0 += 4;
    }
    fn quat(&mut self, _: &mut Quat<T>) {
        self.0 += 4 * T::BYTES;
    }
}

/// Bytes of a saved state of this type (header included).
pub fn saved_size<T: Scalar, S: SavedState<T>>(s: &S) -> usize {
    let mut c = Counter(HEADER);
    let mut copy = *s;
    copy.visit(&mut c);
    c.0
}

fn header<T: Scalar>(kind: u32) -> [u8; HEADER] {
    let v = ATT_STATE_VERSION.to_le_bytes();
    [
        MAGIC[0],
        MAGIC[1],
        MAGIC[2],
        MAGIC[3],
        v[0],
        v[1],
        kind as u8,
        T::BYTES as u8,
    ]
}

/// Writes `s` into `out`; the number of bytes written, or `ATT_ERR_BUFFER_TOO_SMALL`.
pub fn save<T: Scalar, S: SavedState<T>>(s: &S, kind: u32, out: &mut [u8]) -> Result<usize, i32> {
    let n = saved_size(s);
    if out.len() < n {
        return Err(ATT_ERR_BUFFER_TOO_SMALL);
    }
    let mut w = Writer {
        out,
        pos: 0,
        overflow: false,
    };
    w.bytes(&header::<T>(kind));
    let mut copy = *s;
    copy.visit(&mut w);
    if w.overflow {
        return Err(ATT_ERR_BUFFER_TOO_SMALL);
    }
    Ok(w.pos)
}

/// Fills `s` from `data` (exactly one saved state of this kind and precision), or
/// `ATT_ERR_STATE` with `s` unchanged.
pub fn restore<T: Scalar, S: SavedState<T>>(s: &mut S, kind: u32, data: &[u8]) -> Result<(), i32> {
    if data.len() != saved_size(s) || data.get(..HEADER) != Some(&header::<T>(kind)[..]) {
        return Err(ATT_ERR_STATE);
    }
    let mut r = Reader {
        data,
        pos: HEADER,
        ok: true,
    };
    let mut copy = *s;
    copy.visit(&mut r);
    if r.ok && r.pos == data.len() {
        *s = copy;
        Ok(())
    } else {
        Err(ATT_ERR_STATE)
    }
}
