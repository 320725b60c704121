"""Throughput of the real MiniHack tasks, for `cargo xtask bench envs`.

Usage: python real_throughput.py <steps> <resets> <gym_id> [<gym_id> ...]
Prints one JSON object per task: random-policy steps/s (episodes reset as they end),
pure resets/s, and expert steps/s (walk onto the object, pick it up, use it).
Observation keys are the bridge's (glyphs, blstats, message, inv_*), and the env is
`env.unwrapped`, as in the spec's throughput measurements (§12).
"""
import json
import sys
import time

import gymnasium as gym
import minihack  # noqa: F401
import numpy as np

import os
import sys

# MEAD-Sandbox-v0 and MEAD-LevitateFreeze-v0 are registered by the crate's own module.
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "crates", "envs", "python"))
import mead_envs  # noqa: E402,F401

KEYS = ["glyphs", "blstats", "message", "inv_glyphs", "inv_letters", "inv_oclasses", "inv_strs"]
USE = {"boots": "Wf", "potion": "qf", "ring": "Pfr", "wand": "zfu", "horn": "afyu"}


def kind(g):
    if 2049 <= g <= 2055:
        return "boots"
    if 2056 <= g <= 2083:
        return "ring"
    if 2178 <= g <= 2202:
        return "potion"
    if 2289 <= g <= 2315:
        return "wand"
    if g == 2131:
        return "horn"
    return None


def expert_keys(obs):
    """A simple expert: walk to the nearest object, pick it up, use it (then use it again)."""
    x, y = int(obs["blstats"][0]), int(obs["blstats"][1])
    objs = [(max(abs(ox - x), abs(oy - y)), ox, oy, int(obs["glyphs"][oy][ox]))
            for oy in range(21) for ox in range(79) if kind(int(obs["glyphs"][oy][ox]))]
    if not objs:
        return [","], list(",")
    _, tx, ty, g = min(objs)
    keys = []
    while (x, y) != (tx, ty):
        dx, dy = (tx > x) - (tx < x), (ty > y) - (ty < y)
        keys.append({(0, -1): "k", (1, 0): "l", (0, 1): "j", (-1, 0): "h", (1, -1): "u",
                     (1, 1): "n", (-1, 1): "b", (-1, -1): "y"}[(dx, dy)])
        x, y = x + dx, y + dy
    return keys + [","] + list(USE[kind(g)]), list(USE[kind(g)])


def main():
    steps, resets = int(sys.argv[1]), int(sys.argv[2])
    for gym_id in sys.argv[3:]:
        env = gym.make(gym_id, observation_keys=KEYS).unwrapped
        index = {chr(int(a)): i for i, a in enumerate(env.actions)}
        n = env.action_space.n
        rng = np.random.default_rng(0)
        env.reset()
        t = time.perf_counter()
        for _ in range(steps):
            _, _, te, tr, _ = env.step(int(rng.integers(n)))
            if te or tr:
                env.reset()
        random_sps = steps / (time.perf_counter() - t)
        t = time.perf_counter()
        for _ in range(resets):
            env.reset()
        resets_ps = resets / (time.perf_counter() - t)
        done_steps = 0
        t = time.perf_counter()
        while done_steps < steps // 4:
            obs, _ = env.reset()
            queue, again = expert_keys(obs)
            while True:
                if not queue:
                    queue = list(again)
                key = queue.pop(0)
                obs, _, te, tr, _ = env.step(index.get(key, index[","]))
                done_steps += 1
                if te or tr:
                    break
        expert_sps = done_steps / (time.perf_counter() - t)
        env.close()
        print(json.dumps(dict(gym_id=gym_id, random_steps_per_s=random_sps,
                              resets_per_s=resets_ps, expert_steps_per_s=expert_sps)), flush=True)


if __name__ == "__main__":
    main()
