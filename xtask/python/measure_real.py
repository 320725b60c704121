"""Measures on the real game (NetHack 3.6.6 / NLE 1.3.0 / MiniHack 1.0.2) every number the lite
port's parity table compares (`crates/envs/src/minihack/parity.rs`), and writes them as JSON.

Usage (normally through `cargo xtask measure-real`):

    python measure_real.py --out PATH [--episodes N] [--bolt-trials N] [--resets N]
                           [--groups random,expert,bolt,reset]

With --groups, only those groups are measured and the others are kept from an existing PATH.

The four groups (every episode is seeded: NetHack's core and display seeds are both `seed`):

random  A uniformly random policy on each of the eight tasks, N episodes (default 3000), seeds
        10000.., actions from NumPy's `default_rng(1)` (one stream per task). Per task: the
        fractions of episodes that succeed (last reward > 0.5), die (end status 1), reach the
        250-step limit (end status -1) and end with the task's event but no reward
        (LevitateFreeze: froze without levitating); the mean length and return; the fraction of
        all steps that take no game time (reward exactly -0.01); and the flint stones thrown per
        episode (held at reset minus held before the last step, counted over every stack).
expert  The scripted experts, N attempts per row (default 3000). The skill tasks (seeds
        200000..): walk onto the object (diagonal steps first), pick it up, use it, and use it
        again until the episode ends; a freeze is aimed by one of three rules: `best` (the
        argmax of the exact bolt model `buzz_sim.table` for the cell), `random-diagonal`,
        `uniform`. One `random.Random(0)` stream serves all rows, in this order.
        LevitateFreeze (seeds 300000..): fetch the freeze object, then the levitation item,
        levitate, freeze (best direction) until the episode ends. Sandbox (seeds 400000..): fetch
        the nearest object (Chebyshev distance; first in row-major order on ties) and use it
        until the episode ends. Attempts where the expert cannot see what it needs at reset (an
        object under the hero) are skipped, and `episodes` counts the played ones. Per row:
        success, death, time limit, and the mean steps of the successful episodes.
bolt    Freeze-Wand and Freeze-Horn, T trials per tool (default 5000; seeds 50000.. for the
        wand, 150000.. for the horn; cells and directions from `default_rng(12345)` /
        `default_rng(12346)`): pick the tool up, walk to a uniformly random cell of the 8 x 8
        room, use it once in a uniformly random direction. Overall success and death, and the
        success by direction kind (orthogonal / diagonal) and d, the number of room cells ahead
        of the hero in that direction (diagonal: until the first wall either way), with the
        trials behind each.
reset   R seeded resets (default 1000, seeds 600000..) of Freeze-Wand and Levitate-Boots: the
        fraction whose task object lies under the hero (not visible on the map), and the
        starting flint stones and rocks (mean and histogram).

Progress goes to stderr; the JSON holds each group's values, the episodes or trials behind every
value, and the settings (seeds, counts, versions, wall time).
"""
import argparse
import collections
import json
import os
import random
import sys
import time

import numpy as np

import buzz_sim
from mh_common import (DIR_KEY, DIRS, FLINT, LARGE_ROOM, ROCK, action_index, count_held, inventory,
                       keys_to, kind_of, make, objects_on_map, pos, seeded_reset, versions)

TASKS = [
    "MiniHack-Levitate-Boots-Restricted-v0",
    "MiniHack-Levitate-Potion-Restricted-v0",
    "MiniHack-Levitate-Ring-Restricted-v0",
    "MiniHack-Freeze-Horn-Restricted-v0",
    "MiniHack-Freeze-Wand-Restricted-v0",
    "MiniHack-Freeze-Random-Restricted-v0",
    "MEAD-Sandbox-v0",
    "MEAD-LevitateFreeze-v0",
]
END_DEATH, END_SUCCESS, END_TIME_LIMIT = 1, 2, -1


def log(*args):
    print(*args, file=sys.stderr, flush=True)


# ---------------------------------------------------------------------------------------------
# random: a uniformly random policy

RANDOM_FIRST_SEED = 10_000
RANDOM_ACTION_SEED = 1


def random_task(gym_id, episodes):
    env = make(gym_id)
    rng = np.random.default_rng(RANDOM_ACTION_SEED)
    ends = collections.Counter()
    lens, rets, thrown = [], [], []
    no_time = 0
    for ep in range(episodes):
        obs = seeded_reset(env, RANDOM_FIRST_SEED + ep)
        flint_start = count_held(obs, FLINT)
        ret, t = 0.0, 0
        while True:
            # The terminal observation is NLE's end-of-game frame: count before the last step.
            flint_before = count_held(obs, FLINT)
            obs, r, terminated, truncated, info = env.step(int(rng.integers(env.action_space.n)))
            t += 1
            ret += r
            no_time += abs(r + 0.01) < 1e-9
            if terminated or truncated:
                break
        end = int(info["end_status"])
        if end == END_SUCCESS and r > 0.5:
            ends["success"] += 1
        elif end == END_SUCCESS:
            ends["ended_no_reward"] += 1
        elif end == END_DEATH:
            ends["death"] += 1
        elif end == END_TIME_LIMIT:
            ends["time_limit"] += 1
        lens.append(t)
        rets.append(ret)
        thrown.append(flint_start - flint_before)
    env.close()
    n = episodes
    return dict(
        task=gym_id,
        episodes=n,
        steps=int(sum(lens)),
        success=ends["success"] / n,
        death=ends["death"] / n,
        time_limit=ends["time_limit"] / n,
        ended_no_reward=ends["ended_no_reward"] / n,
        mean_len=float(np.mean(lens)),
        mean_return=float(np.mean(rets)),
        no_time_fraction=no_time / sum(lens),
        mean_flint_thrown=float(np.mean(thrown)),
    )


def measure_random(episodes):
    rows = []
    for gym_id in TASKS:
        t0 = time.time()
        row = random_task(gym_id, episodes)
        rows.append(row)
        log(f"random {gym_id:40s} success {row['success']:.3f} death {row['death']:.3f} "
            f"time limit {row['time_limit']:.3f} mean len {row['mean_len']:.1f} "
            f"({time.time() - t0:.0f} s)")
    settings = dict(episodes=episodes, first_seed=RANDOM_FIRST_SEED,
                    actions=f"numpy default_rng({RANDOM_ACTION_SEED}) per task, uniform over the action set")
    return settings, dict(tasks=rows)


# ---------------------------------------------------------------------------------------------
# expert: the scripted experts

SKILL_FIRST_SEED = 200_000
LEVITATE_FREEZE_FIRST_SEED = 300_000
SANDBOX_FIRST_SEED = 400_000
EXPERT_RULE_SEED = 0
BEST_TABLE = {"wand": buzz_sim.table("wand"), "horn": buzz_sim.table("horn")}
DIAGONALS = ["NE", "SE", "SW", "NW"]


def freeze_dir(kind, x, y, rule, rng):
    """The direction of a freeze from (x, y) under `rule`."""
    if rule == "uniform":
        return rng.choice(list(DIR_KEY))
    if rule == "random-diagonal":
        return rng.choice(DIAGONALS)
    x0, y0 = LARGE_ROOM[0], LARGE_ROOM[1]
    table = BEST_TABLE[kind]
    return max(DIR_KEY, key=lambda d: table[(x - x0, y - y0, d)][0])


def use_keys(kind, letter, x, y, rule, rng):
    """The keys that use the object held under `letter`, standing on (x, y). `f` and `g` are
    the FIRE and RUSH actions, whose keys answer the inventory prompt; `r` (READ) answers the
    ring-finger prompt and `y` (NW) the frost horn's "Improvise?"."""
    if kind == "boots":
        return ["W", letter]
    if kind == "potion":
        return ["q", letter]
    if kind == "ring":
        return ["P", letter, "r"]
    d = DIR_KEY[freeze_dir(kind, x, y, rule, rng)]
    return ["z", letter, d] if kind == "wand" else ["a", letter, "y", d]


class Episode:
    """Steps one episode by keys and remembers how it ended."""

    def __init__(self, env):
        self.env, self.steps, self.done = env, 0, False
        self.reward, self.end, self.obs = 0.0, 0, None

    def keys(self, keys):
        for k in keys:
            if self.done:
                return
            self.obs, self.reward, terminated, truncated, info = self.env.step(action_index(self.env, k))
            self.steps += 1
            self.end = int(info["end_status"])
            self.done = terminated or truncated

    def result(self):
        return dict(success=self.reward > 0.5, end=self.end, steps=self.steps)


def skill_episode(env, seed, rule, rng):
    obs = seeded_reset(env, seed)
    x, y = pos(obs)
    objects = objects_on_map(obs)
    ep = Episode(env)
    if objects:
        tx, ty, glyph = objects[0]
    else:  # under the hero at reset: pick it up where we stand
        tx, ty, glyph = x, y, None
    ep.obs = obs
    ep.keys(keys_to(x, y, tx, ty) + [","])
    if glyph is None:
        glyph = [g for letter, g, _ in inventory(ep.obs) if letter == "f"][0]
    kind = kind_of(glyph)
    while not ep.done:
        ep.keys(use_keys(kind, "f", tx, ty, rule, rng))
    return ep.result()


def levitate_freeze_episode(env, seed):
    obs = seeded_reset(env, seed)
    x, y = pos(obs)
    objects = objects_on_map(obs)
    if len(objects) < 2:
        return None  # an object is under the hero
    freeze = [o for o in objects if kind_of(o[2]) in ("wand", "horn")][0]
    lev = [o for o in objects if kind_of(o[2]) in ("boots", "ring", "potion")][0]
    ep = Episode(env)
    ep.obs = obs
    ep.keys(keys_to(x, y, freeze[0], freeze[1]) + [","])  # letter f
    ep.keys(keys_to(freeze[0], freeze[1], lev[0], lev[1]) + [","])  # letter g
    ep.keys(use_keys(kind_of(lev[2]), "g", lev[0], lev[1], "best", None))
    while not ep.done:
        if not any(letter == "f" for letter, _, _ in inventory(ep.obs)):
            ep.keys(["k", "j"])  # the freeze object is gone: idle until the time limit
        else:
            ep.keys(use_keys(kind_of(freeze[2]), "f", lev[0], lev[1], "best", None))
    return ep.result()


def sandbox_episode(env, seed):
    obs = seeded_reset(env, seed)
    x, y = pos(obs)
    objects = objects_on_map(obs)
    if not objects:
        return None  # nothing visible (no object, or the only one under the hero)
    ox, oy, glyph = min(objects, key=lambda o: max(abs(o[0] - x), abs(o[1] - y)))
    ep = Episode(env)
    ep.obs = obs
    ep.keys(keys_to(x, y, ox, oy) + [","])
    letter = [letter for letter, g, _ in inventory(ep.obs) if g == glyph][0]
    while not ep.done:
        ep.keys(use_keys(kind_of(glyph), letter, ox, oy, "best", None))
    return ep.result()


def expert_row(gym_id, rule, attempts, results):
    played = [r for r in results if r is not None]
    ok = [r for r in played if r["success"]]
    n = len(played)
    return dict(
        task=gym_id,
        rule=rule,
        attempts=attempts,
        episodes=n,
        successes=len(ok),
        success=len(ok) / n,
        death=sum(r["end"] == END_DEATH for r in played) / n,
        time_limit=sum(r["end"] == END_TIME_LIMIT for r in played) / n,
        mean_steps_to_success=float(np.mean([r["steps"] for r in ok])) if ok else None,
    )


def measure_expert(attempts):
    rng = random.Random(EXPERT_RULE_SEED)
    rows = []

    def done(row, t0):
        rows.append(row)
        log(f"expert {row['task']:40s} {row['rule']:16s} episodes {row['episodes']} success "
            f"{row['success']:.3f} death {row['death']:.3f} steps {row['mean_steps_to_success']:.2f} "
            f"({time.time() - t0:.0f} s)")

    for gym_id in TASKS[:6]:
        rules = ["best", "random-diagonal", "uniform"] if "Freeze" in gym_id else ["best"]
        env = make(gym_id)
        for rule in rules:
            t0 = time.time()
            results = [skill_episode(env, SKILL_FIRST_SEED + i, rule, rng) for i in range(attempts)]
            done(expert_row(gym_id, rule, attempts, results), t0)
        env.close()
    for gym_id, episode, first in [("MEAD-Sandbox-v0", sandbox_episode, SANDBOX_FIRST_SEED),
                                   ("MEAD-LevitateFreeze-v0", levitate_freeze_episode,
                                    LEVITATE_FREEZE_FIRST_SEED)]:
        env = make(gym_id)
        t0 = time.time()
        results = [episode(env, first + i) for i in range(attempts)]
        done(expert_row(gym_id, "best", attempts, results), t0)
        env.close()
    settings = dict(
        attempts=attempts,
        first_seed={"skill tasks": SKILL_FIRST_SEED, "MEAD-Sandbox-v0": SANDBOX_FIRST_SEED,
                    "MEAD-LevitateFreeze-v0": LEVITATE_FREEZE_FIRST_SEED},
        direction_rules=f"python random.Random({EXPERT_RULE_SEED}), one stream for all rows in order",
    )
    return settings, dict(rows=rows)


# ---------------------------------------------------------------------------------------------
# bolt: one use of the wand or the horn from a uniform cell in a uniform direction

BOLT = {  # tool: (task, first seed, cell/direction stream seed, use keys before the direction)
    "wand": ("MiniHack-Freeze-Wand-Restricted-v0", 50_000, 12_345, ["z", "f"]),
    "horn": ("MiniHack-Freeze-Horn-Restricted-v0", 150_000, 12_346, ["a", "f", "y"]),
}


def cells_ahead(rx, ry, d):
    """Room cells between (rx, ry) and the stone in direction d."""
    dx, dy = DIRS[d]
    w, h = LARGE_ROOM[2], LARGE_ROOM[3]
    n, x, y = 0, rx + dx, ry + dy
    while 0 <= x < w and 0 <= y < h:
        n, x, y = n + 1, x + dx, y + dy
    return n


def bolt_tool(tool, trials):
    gym_id, first_seed, stream, use = BOLT[tool]
    x0, y0, w, h = LARGE_ROOM
    env = make(gym_id)
    rng = np.random.default_rng(stream)
    by_d = {kind: [[0, 0] for _ in range(8)] for kind in ("orthogonal", "diagonal")}
    success = death = 0
    for i in range(trials):
        obs = seeded_reset(env, first_seed + i)
        ax, ay = pos(obs)
        objects = objects_on_map(obs)
        tx, ty = (objects[0][0], objects[0][1]) if objects else (ax, ay)
        ep = Episode(env)
        ep.obs = obs
        ep.keys(keys_to(ax, ay, tx, ty) + [","])
        rx, ry = int(rng.integers(w)), int(rng.integers(h))
        ep.keys(keys_to(tx, ty, x0 + rx, y0 + ry))
        assert pos(ep.obs) == (x0 + rx, y0 + ry), (pos(ep.obs), rx, ry)
        ep.keys(use)
        d = list(DIR_KEY)[int(rng.integers(8))]
        ep.keys([DIR_KEY[d]])
        hit = ep.reward > 0.5
        success += hit
        death += ep.end == END_DEATH
        cell = by_d["orthogonal" if 0 in DIRS[d] else "diagonal"][cells_ahead(rx, ry, d)]
        cell[0] += 1
        cell[1] += hit
    env.close()
    return dict(
        task=gym_id,
        tool=tool,
        trials=trials,
        success=success / trials,
        death=death / trials,
        by_distance={kind: [dict(d=d, trials=n, success=(s / n if n else None))
                            for d, (n, s) in enumerate(cells)]
                     for kind, cells in by_d.items()},
    )


def measure_bolt(trials):
    tools = []
    for tool in BOLT:
        t0 = time.time()
        row = bolt_tool(tool, trials)
        tools.append(row)
        log(f"bolt {tool}: trials {trials} success {row['success']:.3f} death {row['death']:.3f} "
            f"({time.time() - t0:.0f} s)")
    settings = dict(
        trials=trials,
        first_seed={tool: v[1] for tool, v in BOLT.items()},
        cells_and_directions={tool: f"numpy default_rng({v[2]}): x, y, then the direction"
                              for tool, v in BOLT.items()},
    )
    return settings, dict(tools=tools)


# ---------------------------------------------------------------------------------------------
# reset: seeded resets

RESET_FIRST_SEED = 600_000
RESET_TASKS = ["MiniHack-Freeze-Wand-Restricted-v0", "MiniHack-Levitate-Boots-Restricted-v0"]


def histogram(values):
    return [[v, c] for v, c in sorted(collections.Counter(values).items())]


def reset_task(gym_id, resets):
    env = make(gym_id)
    under, flint, rocks = 0, [], []
    for i in range(resets):
        obs = seeded_reset(env, RESET_FIRST_SEED + i)
        under += not objects_on_map(obs)
        flint.append(count_held(obs, FLINT))
        rocks.append(count_held(obs, ROCK))
    env.close()
    return dict(
        task=gym_id,
        resets=resets,
        object_under_start=under / resets,
        flint=dict(mean=float(np.mean(flint)), histogram=histogram(flint)),
        rocks=dict(mean=float(np.mean(rocks)), histogram=histogram(rocks)),
    )


def measure_reset(resets):
    tasks = []
    for gym_id in RESET_TASKS:
        t0 = time.time()
        row = reset_task(gym_id, resets)
        tasks.append(row)
        log(f"reset {gym_id:40s} object under the start {row['object_under_start']:.3f} flint "
            f"{row['flint']['mean']:.3f} rocks {row['rocks']['mean']:.3f} ({time.time() - t0:.0f} s)")
    return dict(resets=resets, first_seed=RESET_FIRST_SEED), dict(tasks=tasks)


# ---------------------------------------------------------------------------------------------

ABOUT = ("Real-game reference numbers for the lite port's parity table "
         "(crates/envs/src/minihack/parity.rs), written by xtask/python/measure_real.py "
         "(cargo xtask measure-real); see docs/minihack-lite.md.")


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--out", required=True, help="the JSON file to write")
    p.add_argument("--episodes", type=int, default=3000, help="episodes per random-policy task and attempts per expert row")
    p.add_argument("--bolt-trials", type=int, default=5000, help="trials per tool")
    p.add_argument("--resets", type=int, default=1000, help="resets per task")
    p.add_argument("--groups", default="random,expert,bolt,reset", help="comma-separated groups to measure")
    a = p.parse_args()
    groups = [g for g in a.groups.split(",") if g]
    measures = {"random": (measure_random, a.episodes), "expert": (measure_expert, a.episodes),
                "bolt": (measure_bolt, a.bolt_trials), "reset": (measure_reset, a.resets)}
    unknown = [g for g in groups if g not in measures]
    if unknown:
        p.error(f"unknown groups {unknown}; known: {', '.join(measures)}")
    data = {"about": ABOUT}
    if set(groups) != set(measures) and os.path.exists(a.out):
        with open(a.out) as f:
            data.update(json.load(f))
    ver = versions()
    for group in measures:
        if group not in groups:
            continue
        fn, count = measures[group]
        t0 = time.time()
        settings, values = fn(count)
        settings.update(versions=ver, wall_s=round(time.time() - t0, 1))
        data[group] = dict(settings=settings, **values)
        log(f"{group}: {settings['wall_s']} s")
    missing = [g for g in measures if g not in data]
    if missing:
        sys.exit(f"{a.out} would lack the groups {missing}: measure them too")
    data = {k: data[k] for k in ["about", *measures]}
    tmp = a.out + ".tmp"
    with open(tmp, "w") as f:
        json.dump(data, f, indent=1)
        f.write("\n")
    os.replace(tmp, a.out)
    log(f"wrote {a.out}")


if __name__ == "__main__":
    main()
