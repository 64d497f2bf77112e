//! kinedec-gmm (under construction).
