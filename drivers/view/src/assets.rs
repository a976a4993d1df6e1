//! The page, compiled into the binary: nothing is fetched from anywhere else.

pub const INDEX: &str = include_str!("../assets/index.html");
pub const APP: &str = include_str!("../assets/app.js");
pub const STYLE: &str = include_str!("../assets/style.css");
