#[derive(Debug, thiserror::Error)]
pub enum BinlogError {
    #[error("I/O error: {0}")]
    Io(#[from] std::io::Error),

    #[error("invalid format character: {0}")]
    InvalidFormat(char),

    #[error("no FMT definition for message type {0}")]
    UnknownType(u8),

    #[error("unexpected end of data")]
    UnexpectedEof,

    #[error("payload too short for field type")]
    PayloadTooShort,

    /// PATCHED: a FMT record whose message length is impossible.
    #[error("FMT record for message type {msg_type} with invalid length {msg_len}")]
    InvalidLength {
        /// The message type the FMT record defines.
        msg_type: u8,
        /// Its declared length (header included).
        msg_len: u8,
    },
}
