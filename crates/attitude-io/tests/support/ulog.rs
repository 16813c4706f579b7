//! PX4 ULog files written byte by byte (ULog spec, docs.px4.io "ULog File Format"), for tests
//! that need a valid log to start from, or a crafted one.
#![allow(dead_code)]

/// A ULog file being written: the 16-byte header and the flag bits (no appended data).
pub struct Ulog {
    pub bytes: Vec<u8>,
}

impl Default for Ulog {
    fn default() -> Self {
        let mut bytes = b"ULog\x01\x12\x35\x01".to_vec();
        bytes.extend_from_slice(&0u64.to_le_bytes());
        let mut u = Self { bytes };
        u.record(b'B', &[0; 40]);
        u
    }
}

impl Ulog {
    /// One record: u16 payload size, type byte, payload.
    pub fn record(&mut self, typ: u8, payload: &[u8]) -> &mut Self {
        self.bytes
            .extend_from_slice(&(payload.len() as u16).to_le_bytes());
        self.bytes.push(typ);
        self.bytes.extend_from_slice(payload);
        self
    }
    /// A format definition (`F`), e.g. `"topic:uint64_t timestamp;float[3] x;"`.
    pub fn format(&mut self, text: &str) -> &mut Self {
        self.record(b'F', text.as_bytes())
    }
    /// A float parameter (`P`).
    pub fn param(&mut self, name: &str, v: f32) -> &mut Self {
        let key = format!("float {name}");
        let mut p = vec![key.len() as u8];
        p.extend_from_slice(key.as_bytes());
        p.extend_from_slice(&v.to_le_bytes());
        self.record(b'P', &p)
    }
    /// A subscription (`A`): multi id, msg id, topic.
    pub fn subscribe(&mut self, multi: u8, id: u16, topic: &str) -> &mut Self {
        let mut p = vec![multi];
        p.extend_from_slice(&id.to_le_bytes());
        p.extend_from_slice(topic.as_bytes());
        self.record(b'A', &p)
    }
    /// A data message (`D`) of msg id `id`.
    pub fn data(&mut self, id: u16, payload: &[u8]) -> &mut Self {
        let mut p = id.to_le_bytes().to_vec();
        p.extend_from_slice(payload);
        self.record(b'D', &p)
    }
    /// A sync message (`S`).
    pub fn sync(&mut self) -> &mut Self {
        self.record(b'S', &[0x2F, 0x73, 0x13, 0x20, 0x25, 0x0C, 0xBB, 0x12])
    }
}

/// The `sensor_combined` layout written by [`small_log`].
pub const SENSOR_COMBINED: &str =
    "sensor_combined:uint64_t timestamp;float[3] gyro_rad;float[3] accelerometer_m_s2;";

/// One `sensor_combined` payload: time (µs), gyro (rad/s), accelerometer (m/s²), body FRD.
pub fn sensor_combined(t_us: u64, gyr: [f32; 3], acc: [f32; 3]) -> Vec<u8> {
    let mut p = t_us.to_le_bytes().to_vec();
    for v in gyr.iter().chain(&acc) {
        p.extend_from_slice(&v.to_le_bytes());
    }
    p
}

/// A valid log: `sensor_combined` rows at 100 Hz from t = 1 s (gyro x = k·10⁻³ rad/s for row
/// k, so every row is told apart; at rest, FRD z = −g), a sync message every 50 rows.
pub fn small_log(rows: u64) -> Ulog {
    let mut u = Ulog::default();
    u.format(SENSOR_COMBINED).param("EKF2_MAG_DECL", 2.0);
    u.subscribe(0, 0, "sensor_combined");
    for k in 0..rows {
        if k % 50 == 0 {
            u.sync();
        }
        let p = sensor_combined(
            1_000_000 + k * 10_000,
            [k as f32 * 1e-3, 0.0, 0.0],
            [0.0, 0.0, -9.81],
        );
        u.data(0, &p);
    }
    u
}
