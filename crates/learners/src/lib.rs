//! kinedec-learners (under construction).
