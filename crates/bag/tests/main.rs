//! Integration tests of kinedec-bag: bags kinedec writes, and bags the ROS 2 Python tooling
//! (`rosbags`) wrote (`tests/fixtures/`, made by `tests/fixtures/make_fixtures.py`).

mod fixtures;
mod written;
