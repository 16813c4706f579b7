pub mod bag;
pub mod data;
pub mod ulog;
