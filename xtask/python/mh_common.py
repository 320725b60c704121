"""Helpers shared by the real-game measuring scripts (`measure_real.py`).

Everything here reads the observation arrays of NLE 1.3.0 / MiniHack 1.0.2. Coordinates are
NLE's: `glyphs[y][x]` (21 rows x 79 columns), `blstats[0]` = x (column), `blstats[1]` = y.
Importing this module registers the paper's two custom tasks (MEAD-Sandbox-v0 and
MEAD-LevitateFreeze-v0) from the crate's own `crates/envs/python/mead_envs.py`.
"""
import os
import sys

import gymnasium as gym
import minihack  # noqa: F401  (registers the MiniHack tasks)
import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "crates", "envs", "python"))
import mead_envs  # noqa: E402,F401  (registers the two custom tasks)

# The observation arrays the measurements read (the bridge's set; fewer keys run faster and do
# not change the game).
KEYS = ["glyphs", "blstats", "message", "inv_glyphs", "inv_letters", "inv_oclasses", "inv_strs"]

HERO = 329  # "human caveman called Agent"
FLINT = 2351  # an uncursed flint stone (the quivered stack, letter c at reset)
ROCK = 2352  # rocks (letter d at reset)
FROST_HORN = 2131

# The 8 x 8 room of the Freeze and custom tasks: top-left cell (absolute) and size.
LARGE_ROOM = (36, 7, 8, 8)

# The eight directions in NetHack's compass order, with their keys.
DIRS = {"N": (0, -1), "E": (1, 0), "S": (0, 1), "W": (-1, 0),
        "NE": (1, -1), "SE": (1, 1), "SW": (-1, 1), "NW": (-1, -1)}
DIR_KEY = {"N": "k", "E": "l", "S": "j", "W": "h", "NE": "u", "SE": "n", "SW": "b", "NW": "y"}
_KEY_OF_DELTA = {delta: DIR_KEY[name] for name, delta in DIRS.items()}


def make(gym_id):
    """The task's environment, unwrapped (MiniHack itself applies the 250-step limit)."""
    return gym.make(gym_id, observation_keys=KEYS).unwrapped


def seeded_reset(env, seed):
    """Seeds NetHack (core = disp = seed; `reset(seed=...)` does not) and resets."""
    env.seed(seed, seed, False)
    obs, _ = env.reset()
    return obs


def text(arr):
    """A NUL-terminated uint8 array as a string."""
    raw = bytes(np.asarray(arr, dtype=np.uint8))
    return raw.split(b"\0", 1)[0].decode("latin-1")


def pos(obs):
    """The hero's (x, y)."""
    return int(obs["blstats"][0]), int(obs["blstats"][1])


def inventory(obs):
    """The inventory as [(letter, glyph, text)]."""
    out = []
    for i in range(len(obs["inv_letters"])):
        letter = int(obs["inv_letters"][i])
        if letter == 0:
            break
        out.append((chr(letter), int(obs["inv_glyphs"][i]), text(obs["inv_strs"][i])))
    return out


def count_held(obs, glyph):
    """How many objects with `glyph` the hero carries ("19 uncursed flint stones" is 19,
    "a flint stone" is 1), summed over the stacks."""
    total = 0
    for _, g, s in inventory(obs):
        if g == glyph:
            first = s.split()[0] if s else ""
            total += int(first) if first.isdigit() else 1
    return total


def objects_on_map(obs):
    """[(x, y, glyph)] of every object on the map (neither the hero nor a map feature such as
    the stone, the floor or the staircase), in row-major order."""
    from nle import nethack
    g = obs["glyphs"]
    ys, xs = np.nonzero(g != nethack.MAX_GLYPH)
    out = []
    for y, x in zip(ys, xs):
        glyph = int(g[y, x])
        if glyph != HERO and not nethack.glyph_is_cmap(glyph):
            out.append((int(x), int(y), glyph))
    return out


def kind_of(glyph):
    """The task object behind a glyph (its appearance is shuffled per episode, so the glyph
    range identifies the type): boots, ring, potion, wand or horn."""
    if 2049 <= glyph <= 2055:
        return "boots"
    if 2056 <= glyph <= 2083:
        return "ring"
    if 2178 <= glyph <= 2202:
        return "potion"
    if 2289 <= glyph <= 2315:
        return "wand"
    if glyph == FROST_HORN:
        return "horn"
    raise ValueError(f"glyph {glyph} is no task object")


def keys_to(x, y, tx, ty):
    """The keys of the straight path from (x, y) to (tx, ty), diagonal steps first (the
    paper's "go stand on" behaviour)."""
    keys = []
    while (x, y) != (tx, ty):
        dx, dy = (tx > x) - (tx < x), (ty > y) - (ty < y)
        keys.append(_KEY_OF_DELTA[(dx, dy)])
        x, y = x + dx, y + dy
    return keys


def action_index(env, key):
    """The action index that sends the NetHack key `key` (a one-character string)."""
    code = ord(key)
    for i, a in enumerate(env.actions):
        if int(a) == code:
            return i
    raise ValueError(f"key {key!r} is not in the action set")


def versions():
    """The versions of Python and of the packages that make up the real game."""
    from importlib.metadata import version
    out = {"python": sys.version.split()[0]}
    for package in ["nle", "minihack", "gymnasium", "numpy"]:
        out[package] = version(package)
    return out
