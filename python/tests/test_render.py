"""render() with Gymnasium's rgb_array contract: edac.make(id, render_mode="rgb_array", width=W,
height=H).render() is an (H, W, 3) uint8 picture of the current state, a function of the state
alone; without render_mode it is an error, and an env without EGL still steps."""
import os
import subprocess
import sys
import threading

import numpy as np
import pytest

import edac

W, H = 96, 64


def rendering_env(name="hopper", seed=3):
    env = edac.make(name, render_mode="rgb_array", width=W, height=H)
    env.reset(seed=seed)
    return env


def test_frame_is_an_upright_picture_of_the_requested_size():
    frame = rendering_env().render()
    assert frame.shape == (H, W, 3) and frame.dtype == np.uint8 and frame.flags.c_contiguous
    assert len(np.unique(frame.reshape(-1, 3), axis=0)) > 8  # a picture, not one colour
    # Upright (rows top to bottom, not OpenGL's order): the side camera sees the light floor in
    # the bottom rows and the dark background in the top ones.
    assert frame[-(H // 6):].mean() > frame[: H // 6].mean() + 100


def test_frame_is_a_function_of_the_state():
    env = rendering_env()
    first = env.render()
    assert np.array_equal(env.render(), first)
    qpos, qvel = env.get_state()
    for _ in range(10):
        env.step(np.array([0.5, -0.5, 0.5]))
    moved = env.render()
    assert not np.array_equal(moved, first)
    env.set_state(qpos, qvel)
    assert np.array_equal(env.render(), first)
    # Another env in the same state (its own OpenGL context) draws the same picture.
    assert np.array_equal(rendering_env().render(), first)
    # Each env draws its own robot.
    assert not np.array_equal(rendering_env("walker2d").render(), first)


def test_render_from_another_thread():
    env = rendering_env()
    first = env.render()
    frames = []
    thread = threading.Thread(target=lambda: frames.append(env.render()))
    thread.start()
    thread.join()
    assert len(frames) == 1 and np.array_equal(frames[0], first)
    assert np.array_equal(env.render(), first)


def test_render_settings_are_checked():
    env = edac.make("hopper")
    assert env.render_mode is None and "rgb_array" in env.metadata["render_modes"]
    assert env.metadata["render_fps"] == 125  # 1 / dt (0.008 s)
    with pytest.raises(edac.Error, match=r"render_mode='rgb_array'"):
        env.render()
    with pytest.raises(edac.Error, match=r"render_mode 'human' is not one of edac's"):
        edac.make("hopper", render_mode="human")
    with pytest.raises(edac.Error, match=r"width 0 is outside 1\.\.8192"):
        edac.make("hopper", render_mode="rgb_array", width=0)
    with pytest.raises(TypeError, match="height must be an int, not float"):
        edac.make("hopper", render_mode="rgb_array", height=48.0)
    with pytest.raises(TypeError, match="takes no options but render_mode"):
        edac.make("hopper", camera_id=0)


def test_without_egl_the_env_still_works_and_render_says_why():
    # No EGL vendor library: libglvnd finds no driver, as on a machine without Mesa's EGL.
    script = ("import edac, numpy as np\n"
              "env = edac.make('hopper', render_mode='rgb_array', width=32, height=32)\n"
              "env.reset(seed=0); env.step(np.zeros(3))\n"
              "try:\n    env.render()\nexcept edac.Error as e:\n    print('refused:', e)\n"
              "vec = edac.make_vec('hopper', 2, render_mode='rgb_array', width=32, height=32)\n"
              "vec.reset(seed=0)\n"
              "for _ in range(2):\n"
              "    try:\n        vec.render()\n    except edac.Error as e:\n        print('vector refused:', e)\n")
    environment = dict(os.environ, __EGL_VENDOR_LIBRARY_FILENAMES=os.devnull, __EGL_VENDOR_LIBRARY_DIRS=os.devnull)
    r = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, env=environment, timeout=120)
    assert r.returncode == 0, r.stderr
    assert "refused: cannot make a headless OpenGL context" in r.stdout and "libegl-mesa0" in r.stdout, r.stdout
    assert r.stdout.count("vector refused: cannot make a headless OpenGL context") == 2, r.stdout


def test_old_gym_render():
    import edac.compat.gym as gym
    env = gym.make("hopper-medium-v2")
    env.seed(3)
    env.reset()
    frame = env.render(mode="rgb_array", width=W, height=H)
    assert frame.shape == (H, W, 3) and np.array_equal(frame, rendering_env().render())
    with pytest.raises(edac.Error, match="mode='rgb_array'"):
        env.render()


def test_vector_env_renders_each_copy_as_the_single_env():
    vec = edac.make_vec("hopper", 3, render_mode="rgb_array", width=W, height=H)
    vec.reset(seed=[3, 3, 8])
    frames = vec.render()
    assert isinstance(frames, tuple) and len(frames) == 3
    assert all(f.shape == (H, W, 3) and f.dtype == np.uint8 for f in frames)
    assert np.array_equal(frames[0], rendering_env().render()) and np.array_equal(frames[1], frames[0])
    vec.step(np.array([[0.5, -0.5, 0.5], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]))
    moved = vec.render()
    assert not np.array_equal(moved[0], moved[1])  # the copies are drawn from their own states
    with pytest.raises(edac.Error, match="render_mode='rgb_array'"):
        edac.make_vec("hopper", 2).render()
