//! kinedec-psom (under construction).
