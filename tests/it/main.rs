mod common;
mod correct;
mod rs274;
