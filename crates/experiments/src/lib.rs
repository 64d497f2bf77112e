//! kinedec-experiments (under construction).
