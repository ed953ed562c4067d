"""Old-gym and D4RL compatibility for existing offline-RL scripts:

    import edac.compat.gym as gym      # instead of: import gym
    import edac.compat.d4rl as d4rl    # instead of: import d4rl

edac.compat.corl converts a CORL (PyTorch) actor to and from an edac actor file's arrays.
"""
from . import corl, d4rl, gym  # noqa: E402,F401  (edac.compat.gym etc. after `import edac`)
