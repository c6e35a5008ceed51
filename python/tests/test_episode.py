"""siftservo.Episode, Scenario and the recordings: the simulator stepped from Python (real
rendering, physics and SIFT). The paper's experiment is taught once per session into a temporary
model folder."""
import math
import os

import cv2
import numpy as np
import pytest

import siftservo

PAPER = siftservo.scenario_dir() / "paper_experiment.yaml"
RANDOMIZE = {"light_rotation_deg": [-40, 40], "light_intensity": [0.8, 1.2], "ambient": [0.3, 0.4],
             "noise_sigma": [1, 2], "object_xy_mm": [-10, 10], "object_yaw_deg": [-10, 10],
             "start_xyz_mm": [-5, 5]}


@pytest.fixture(scope="session")
def models(tmp_path_factory):
    return tmp_path_factory.mktemp("models")


def test_the_issue_script_grasps_the_paper_target(models):
    episode = siftservo.Episode(PAPER, model_dir=models)
    obs, info = episode.reset(seed=1)
    assert obs["image"].shape == (240, 320, 3) and obs["image"].dtype == np.uint8
    for _ in range(3):
        obs, reward, terminated, truncated, info = episode.step(np.zeros(6))
    converged = False
    for _ in range(150):
        obs, reward, terminated, truncated, info = episode.servo_step()
        if info["converged"]:
            converged = True
            break
        assert not (terminated or truncated)
    assert converged
    assert info["pipeline"]["residual_mm"] <= 1e3 * 0.00025 + 1e-9
    outcome = episode.grasp()
    assert outcome["grasped"], outcome["failure"]
    assert outcome["converged"]
    assert episode.done
    assert episode.result()["success"]


def test_step_returns_gymnasiums_shape(models):
    episode = siftservo.Episode(PAPER, model_dir=models)
    obs, info = episode.reset(seed=1)
    assert set(obs) >= {"image", "X_WC", "joints", "gripper_opening", "time"}
    assert set(info) >= {"seed", "randomized", "target", "task_error", "X_RC"}
    result = episode.step(np.zeros(6))
    assert isinstance(result, tuple) and len(result) == 5
    obs, reward, terminated, truncated, info = result
    assert isinstance(reward, float) and reward < 0.0
    assert terminated is False and truncated is False
    assert obs["X_WC"].shape == (4, 4) and obs["joints"].shape == (0,)
    assert info["task_error"].shape == (6,) and info["X_RC"].shape == (4, 4)
    # reward = -(|translation| mm + |rotation| deg) of the true task error
    e = info["task_error"]
    assert reward == pytest.approx(-(np.linalg.norm(e[:3]) + np.linalg.norm(e[3:])))
    p = info["pipeline"]
    assert p["twist"].shape == (6,) and p["matched"] > 20 and p["matches"].shape == (p["matched"], 2)
    assert p["points"].shape == (p["matched"], 4)
    assert info["state"] == "SERVO" and info["target"] == "tea" and info["step"] == 1


def test_a_zero_twist_leaves_the_camera_still(models):
    episode = siftservo.Episode(PAPER, model_dir=models, robot="arm6")
    obs, info = episode.reset(seed=1)
    X0 = obs["X_WC"].copy()
    q0 = obs["joints"].copy()
    assert q0.shape == (6,)
    for _ in range(3):
        obs, *_ = episode.step(np.zeros(6))
    assert np.abs(obs["X_WC"] - X0).max() < 1e-6
    assert np.abs(obs["joints"] - q0).max() < 1e-6


def test_the_same_seed_gives_byte_identical_observations_and_other_seeds_other_worlds(models):
    runs = []
    for _ in range(2):
        episode = siftservo.Episode(PAPER, model_dir=models, overrides={"episode.randomize": RANDOMIZE})
        obs, info = episode.reset(seed=4)
        frames = [obs["image"]]
        for _ in range(3):
            obs, *_ = episode.servo_step()
            frames.append(obs["image"])
        runs.append((frames, info["randomized"]))
    (a, drawn_a), (b, drawn_b) = runs
    assert drawn_a == drawn_b and "light_rotation_deg" in drawn_a
    for x, y in zip(a, b):
        assert x.tobytes() == y.tobytes()
    obs, info = episode.reset(seed=5)
    assert info["randomized"]["light_rotation_deg"] != drawn_a["light_rotation_deg"]
    assert info["randomized"]["tea.x_mm"] != drawn_a["tea.x_mm"]
    assert obs["image"].tobytes() != a[0].tobytes()


def test_a_proportional_law_on_the_true_task_error_converges(models):
    episode = siftservo.Episode(PAPER, model_dir=models)
    obs, info = episode.reset(seed=1)
    period = episode.scenario.control["period"]
    for _ in range(40):
        X = info["X_RC"]
        R, t = X[:3, :3], X[:3, 3]
        theta_u = cv2.Rodrigues(R)[0].ravel()
        obs, reward, terminated, truncated, info = episode.step(-0.3 * np.concatenate([R.T @ t, theta_u]) / period)
    e = info["task_error"]
    assert np.abs(e[:3]).max() < 0.1 and np.abs(e[3:]).max() < 0.05, e
    assert episode.grasp()["grasped"]


def test_bad_actions_and_misuse_raise_with_the_argument_or_the_reason(models):
    episode = siftservo.Episode(PAPER, model_dir=models)
    with pytest.raises(RuntimeError, match="reset"):
        episode.servo_step()
    episode.reset()
    with pytest.raises(ValueError, match="action"):
        episode.step(np.zeros(5))
    with pytest.raises(ValueError, match="action"):
        episode.step(np.array([0, 0, math.nan, 0, 0, 0]))
    with pytest.raises(ValueError, match="seed"):
        episode.reset(seed=-1)
    with pytest.raises(ValueError, match="camera"):
        episode.render("side")
    outcome = episode.grasp()  # far from the target: fails honestly
    assert not outcome["grasped"] and outcome["failure"]
    assert episode.done
    with pytest.raises(RuntimeError, match="ended"):
        episode.step(np.zeros(6))
    view = episode.render("observer", size=(320, 240))
    assert view.shape == (240, 320, 3)


def test_scenario_fields_and_overrides_name_the_key():
    s = siftservo.Scenario.load(PAPER)
    assert s.targets == ["tea"] and s.name == "paper_experiment" and s.controller == "decoupled"
    assert s.camera["width"] == 320 and s.control["max_steps"] == 150
    t = siftservo.Scenario.load(PAPER, overrides={"episode.controller.kind": "staged", "episode.robot": "arm6",
                                                  "episode.control.max_steps": 99})
    assert t.controller == "staged" and t.robot == "arm6" and t.control["max_steps"] == 99
    with pytest.raises(ValueError, match="episode.controller.kind: expected staged"):
        siftservo.Scenario.load(PAPER, overrides={"episode.controller.kind": "fast"})
    with pytest.raises(ValueError, match="objects.7"):
        siftservo.Scenario.load(PAPER, overrides={"objects.7.mass": 1})
    with pytest.raises(ValueError, match="episode.randomize.ambient"):
        siftservo.Scenario.load(PAPER, overrides={"episode.randomize": {"ambient": [0.6, 0.1]}})
    with pytest.raises(TypeError):
        siftservo.Scenario.load(PAPER, overrides=["episode.robot=arm6"])


def test_a_recording_of_three_episodes_loads_back_with_one_row_per_step(models, tmp_path):
    out = tmp_path / "recording"
    episode = siftservo.Episode(PAPER, model_dir=models, record=out,
                                overrides={"episode.randomize": RANDOMIZE})
    steps = []
    for seed in (1, 2, 3):
        episode.reset(seed=seed)
        for _ in range(4):
            episode.servo_step()
        steps.append(4)
    episode.close()
    recording = siftservo.load_recording(out)
    assert [e["name"] for e in recording] == ["episode_0000", "episode_0001", "episode_0002"]
    for e, n, seed in zip(recording, steps, (1, 2, 3)):
        assert len(e["index"]) == n and e["frames"].shape == (n, 240, 320, 3)
        assert e["X_WC"].shape == (n, 4, 4) and e["twist"].shape == (n, 6) and e["task_error"].shape == (n, 6)
        assert len(e["matches"]) == n and e["matches"][0].shape[1] == 6 and len(e["matches"][0]) == e["matched"][0]
        assert e["meta"]["seed"] == seed and "light_rotation_deg" in e["meta"]["randomized"]
        assert e["meta"]["success"] is False and e["meta"]["finished"] is False  # stopped before the grasp
        assert np.abs(e["X_WC"][:, 3, :] - [0, 0, 0, 1]).max() == 0.0
    # The frames are the observations the servo saw (the first one is the reset's).
    assert recording[0]["frames"][0].dtype == np.uint8


def test_episodes_release_the_gil_while_they_run(models):
    import threading
    import time

    episode = siftservo.Episode(PAPER, model_dir=models)
    episode.reset(seed=1)
    ticks = []
    stop = threading.Event()

    def tick():
        while not stop.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.001)

    thread = threading.Thread(target=tick)
    thread.start()
    start = time.perf_counter()
    for _ in range(5):
        episode.servo_step()
    elapsed_ms = 1e3 * (time.perf_counter() - start)
    stop.set()
    thread.join()
    # The other thread ticked (about once a millisecond) while the episode rendered and stepped:
    # with the GIL held it would tick about once per call.
    assert elapsed_ms > 20
    assert len(ticks) >= 0.3 * elapsed_ms, (len(ticks), elapsed_ms)


def test_joint_velocities_as_actions_move_the_arms_joints(models):
    episode = siftservo.Episode(PAPER, model_dir=models, robot="arm6", action="joints")
    assert episode.action_size == 6
    obs, info = episode.reset(seed=1)
    q0 = obs["joints"].copy()
    period = episode.scenario.control["period"]
    episode.step(np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.1]))  # the wrist's last joint, 0.1 rad/s
    for _ in range(2):
        obs, *_ = episode.step(np.zeros(6))
    moved = obs["joints"] - q0
    assert moved[5] == pytest.approx(0.1 * period, rel=0.05)
    assert np.abs(moved[:5]).max() < 1e-3
    with pytest.raises(ValueError, match="6 joint velocities"):
        episode.step(np.zeros(5))
    with pytest.raises(ValueError, match="needs an arm"):
        siftservo.Episode(PAPER, model_dir=models, action="joints")
