"""Round trips with the `kinedec` command line (KINEDEC_CLI): the same options and seed give
the same model file from Python and from `kinedec learn`; each side reads the other's files and
gets the same numbers; `plan` lists the same movements."""

import json

import numpy as np
import pytest

import kinedec
from conftest import RANGES, UR5E, ObjectRobot

URDF = ["--urdf", UR5E, "--base", "base_link", "--tip", "tool0"]
CLI_RANGES = ",".join(["-1:1"] * 6)


@pytest.mark.parametrize(
    "cli_options, options",
    [
        (["--learner", "psom-trig", "--chains", "3"], dict(learner="psom-trig", chains=3)),
        (["--learner", "psom", "--nodes", "3", "--blocks", "2,4", "--seed", "9"],
         dict(learner="psom", nodes=3, blocks=[2, 4], seed=9)),
        (["--learner", "gmm:5", "--nodes", "3"], dict(learner="gmm:5", nodes=3)),
        (["--learner", "psom", "--nodes", "3", "--samples", "60", "--noise", "0.001,0.002", "--seed", "3"],
         dict(learner="psom", nodes=3, samples=60, noise=(0.001, 0.002), seed=3)),
    ],
)
def test_python_and_cli_learn_the_same_file(tmp_path, cli, ur5e, cli_options, options):
    out = tmp_path / "cli.json"
    result = json.loads(cli("learn", *URDF, "--ranges", CLI_RANGES, *cli_options, "--out", out).stdout)
    model = kinedec.learn(ur5e, ranges=RANGES, **options)
    assert model.to_json() == out.read_text()
    assert model.samples == result["samples"] and model.blocks == result["blocks"]


def test_object_robot_model_evaluated_by_the_cli(tmp_path, cli, ur5e):
    model = kinedec.learn(ObjectRobot(ur5e), learner="psom", nodes=4, ranges=RANGES, seed=2)
    path = tmp_path / "py.json"
    model.save(path)
    by_cli = json.loads(cli("eval", *URDF, "--model", path, "--test", "500", "--seed", "4").stdout)
    by_python = kinedec.evaluate(model, ur5e, n=500, seed=4)
    assert by_cli["samples"] == model.samples
    for key, value in by_python.items():
        assert by_cli["error"][key] == pytest.approx(value, rel=1e-12), key
    # the CLI's default eval seed is the Python default too
    default_cli = json.loads(cli("eval", *URDF, "--model", path).stdout)["error"]
    assert default_cli["position_mean_mm"] == pytest.approx(
        kinedec.evaluate(model, ur5e)["position_mean_mm"], rel=1e-12
    )


def test_cli_model_read_by_python(tmp_path, cli, ur5e):
    path = tmp_path / "cli.json"
    cli("learn", *URDF, "--ranges", CLI_RANGES, "--learner", "psom", "--nodes", "3", "--out", path)
    model = kinedec.Model.load(path)
    q = np.random.default_rng(6).uniform(-1, 1, (4, 6))
    (tmp_path / "q.json").write_text(json.dumps(q.tolist()))
    # IK from both sides on the model's own poses (one target per call: the CLI draws the
    # random starts of all its targets from one generator)
    targets = model.predict(q)
    for i, target in enumerate(targets):
        (tmp_path / "target.json").write_text(json.dumps(target.tolist()))
        [entry] = json.loads(cli("ik", "--model", path, "--target", tmp_path / "target.json").stdout)
        q_py, result = model.ik(target)
        assert result.converged and entry["converged"]
        # the same solution to the IK's tolerance (a debug build of the CLI rounds differently
        # from this release build: 1e-7 rad apart on some targets, both converged)
        np.testing.assert_allclose(q_py, entry["joints"], rtol=0, atol=1e-5)
        np.testing.assert_allclose(result.position_residual * 1e3, entry["model_position_residual_mm"], atol=1e-4)
    # and fk agrees with `kinedec fk` to the last bit (serde_json prints shortest round trips)
    cli_fk = np.array(json.loads(cli_stdin(cli, ["fk", *URDF], q)))
    np.testing.assert_array_equal(ur5e.fk(q), cli_fk)


def cli_stdin(cli, args, q):
    import os
    import subprocess

    done = subprocess.run(
        [os.environ["KINEDEC_CLI"], *map(str, args)],
        input=json.dumps(q.tolist()), capture_output=True, text=True, timeout=120,
    )
    assert done.returncode == 0, done.stderr
    return done.stdout


def test_plan_and_observations_match_the_cli(tmp_path, cli, ur5e):
    lines = cli("plan", "--dof", "6", "--ranges", CLI_RANGES, "--learner", "psom", "--nodes", "3",
                "--seed", "1").stdout.splitlines()
    cli_plan = np.array([json.loads(line)["move"] for line in lines])
    plan = kinedec.plan(6, RANGES, learner="psom", nodes=3, seed=1)
    np.testing.assert_array_equal(plan, cli_plan)
    record = tmp_path / "observed.jsonl"
    poses = ur5e.fk(plan)
    record.write_text("".join(
        json.dumps({"move": q.tolist(), "pose": p.tolist()}) + "\n" for q, p in zip(plan, poses)
    ))
    out = tmp_path / "from-file.json"
    cli("learn", "--observations", record, "--ranges", CLI_RANGES, "--learner", "psom",
        "--nodes", "3", "--seed", "1", "--out", out)
    model = kinedec.learn_from_observations(plan, poses, RANGES, learner="psom", nodes=3, seed=1)
    assert model.to_json() == out.read_text()


def test_adapted_model_matches_cli_adapt(tmp_path, cli, ur5e):
    start = tmp_path / "start.json"
    cli("learn", *URDF, "--ranges", CLI_RANGES, "--learner", "psom", "--nodes", "3", "--out", start)
    adapted = tmp_path / "adapted.json"
    cli("adapt", *URDF, "--model", start, "--samples", "40", "--seed", "5", "--out", adapted)
    model = kinedec.Model.load(start)
    model.adapt(ur5e, 40, seed=5)
    assert model.to_json() == adapted.read_text()
