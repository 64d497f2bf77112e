//! kinedec-dh (under construction).
