"""One learning request: `kinedec.learn` takes every option of `kinedec learn`, under the same
names (the fields of the request type, LEARN_REQUEST_FIELDS); a model saved from Python writes
its request beside it, the command line replays that file to the same bytes, and the learners
of the registry (local PSOM, calibration) are chosen by name on both sides."""

import inspect
import json
import re

import numpy as np
import pytest

import kinedec
from conftest import RANGES, UR5E

URDF = ["--urdf", UR5E, "--base", "base_link", "--tip", "tool0"]
CLI_RANGES = ",".join(["-1:1"] * 6)
# The options of `kinedec learn` that are not request fields: where the robot comes from
# (Python passes a robot object instead; a table of free observations is read through
# --mapping), where the model and the learning curve go (Python returns the model), and the
# request file itself (Python: request=); how a ROS 2 bag given as --observations is read
# (Python: observations_from_bag) and --record-mcap, an output like --record.
NOT_FIELDS = {"robot", "preset", "urdf", "base", "tip", "driver", "observations", "dof",
              "record", "resume", "move_timeout", "out", "request", "help", "mapping",
              "learning_curve", "joint_names", "joint_topic", "pose_topic", "tf_frames",
              "settle_speed", "settle_time", "clock_offset", "max_gap", "min_tracker_samples",
              "steady_position", "steady_rotation", "plan_tolerance", "record_mcap"}


def test_learn_takes_every_request_field_and_the_cli_has_the_same_options(cli):
    fields = set(kinedec.LEARN_REQUEST_FIELDS)
    params = set(inspect.signature(kinedec.learn).parameters)
    assert params == fields | {"robot", "request"}
    help_text = cli("learn", "--help").stdout
    options = {o.replace("-", "_") for o in re.findall(r"^\s+(?:-\w, )?--([a-z][a-z-]*)", help_text, re.M)}
    assert options - NOT_FIELDS == fields


def test_a_model_saved_from_python_carries_a_request_the_cli_replays(tmp_path, cli, ur5e):
    model = kinedec.learn(ur5e, learner="psom", nodes=3, ranges=RANGES, samples=60, refine=2,
                          refine_weight=0.5, reference_observations=2, seed=4)
    model.save(tmp_path / "py.json")
    request = json.loads((tmp_path / "py.request.json").read_text())
    assert request["refine"] == 2 and request["reference_observations"] == 2
    assert json.loads(model.request) == request
    cli("learn", *URDF, "--request", tmp_path / "py.request.json", "--out", tmp_path / "cli.json")
    assert (tmp_path / "cli.json").read_text() == (tmp_path / "py.json").read_text()
    again = kinedec.learn(ur5e, request=tmp_path / "py.request.json")
    assert again.to_json() == model.to_json()
    with pytest.raises(ValueError, match="not both"):
        kinedec.learn(ur5e, nodes=5, request=tmp_path / "py.request.json")


def test_local_psom_and_calibration_are_chosen_by_name(tmp_path, cli, ur5e):
    local = kinedec.learn(ur5e, learner="local-psom", nodes=4, window=2, ranges=RANGES)
    cli("learn", *URDF, "--ranges", CLI_RANGES, "--learner", "local-psom", "--nodes", "4",
        "--window", "2", "--out", tmp_path / "local.json")
    assert local.to_json() == (tmp_path / "local.json").read_text()
    assert '"kind": "local-psom"' in local.to_json()
    calib = kinedec.learn(ur5e, learner="calib", samples=30, ranges=RANGES)
    assert calib.blocks == [6]
    # The simulated arm is its nominal chain: calibration finds it to rounding.
    assert kinedec.evaluate(calib, ur5e, n=100)["position_max_mm"] < 1e-6
    calib.save(tmp_path / "calib.json")
    back = kinedec.Model.load(tmp_path / "calib.json")
    q = np.zeros(6)
    assert np.array_equal(back.predict(q), calib.predict(q))
    with pytest.raises(ValueError, match="calib learns the whole chain as one block"):
        kinedec.learn(ur5e, learner="calib", chains=2, ranges=RANGES)
