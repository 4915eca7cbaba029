mod batch;
mod rs274;
