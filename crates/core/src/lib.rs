//! kinedec-core (under construction).
