mod rs274;
