"""Real-game traces for lock-step comparison with the lite port.

Usage: python lockstep_trace.py <gym_id> <episodes> <out.jsonl> [first_seed] [policy]

For each episode: seed NetHack (core = disp = seed), reset, record the start (hero, strength,
flint and rock counts, blessed starting items, visible task objects), then play `policy`
(`random`: uniform random actions from a NumPy stream seeded with the episode seed) and record
every step: action, final message line, the step's message list, hero position, time, HP,
condition bits, inventory (letter, glyph, text), the glyphs of the room, reward, end status.
On terminal steps the state is the pre-quit / at-death snapshot (as the bridge returns).
Needs nle==1.3.0 and minihack==1.0.2.
"""
import json
import sys

import gymnasium as gym
import minihack  # noqa: F401
import numpy as np

import os
import sys

# MEAD-Sandbox-v0 and MEAD-LevitateFreeze-v0 are registered by the crate's own module.
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "crates", "envs", "python"))
import mead_envs  # noqa: E402,F401

KEYS = ["glyphs", "blstats", "message", "inv_glyphs", "inv_letters", "inv_oclasses", "inv_strs"]
AGENT = 329
TASK_GLYPHS = set(range(2049, 2084)) | set(range(2178, 2203)) | set(range(2289, 2316)) | {2131}


def text(arr):
    raw = bytes(np.asarray(arr, dtype=np.uint8))
    return raw.split(b"\0", 1)[0].decode("latin-1")


class Recorder:
    """Wraps the NLE step and quit functions to see every message and the real final state."""

    def __init__(self, gym_id):
        self.env = gym.make(gym_id, observation_keys=KEYS).unwrapped
        u = self.env
        self.idx = {k: u._observation_keys.index(k) for k in KEYS}
        self.msgs, self.snapshot, self.quitting = [], None, False
        step, quit_game = u.nethack.step, u._quit_game

        def step_wrapper(key):
            o, d = step(key)
            m = bytes(o[self.idx["message"]]).split(b"\0", 1)[0]
            if m and not self.quitting and (not self.msgs or self.msgs[-1] != m):
                self.msgs.append(m)
            if (m.startswith(b"You die") or b"It is fatal" in m) and self.snapshot is None:
                self.snapshot = {k: np.array(o[i], copy=True) for k, i in self.idx.items()}
            return o, d

        def quit_wrapper(observation, done):
            if self.snapshot is None:
                self.snapshot = {k: np.array(u.last_observation[i], copy=True) for k, i in self.idx.items()}
            self.quitting = True
            return quit_game(observation, done)

        u.nethack.step = step_wrapper
        u._quit_game = quit_wrapper

    def frame(self, obs, room):
        x0, y0, w, h = room
        inv = []
        for i in range(55):
            letter = int(obs["inv_letters"][i])
            if letter == 0:
                break
            inv.append([chr(letter), int(obs["inv_glyphs"][i]), text(obs["inv_strs"][i])])
        g = obs["glyphs"]
        bl = obs["blstats"]
        return dict(
            msg=text(obs["message"]),
            pos=[int(bl[0]), int(bl[1])],
            t=int(bl[20]),
            hp=int(bl[10]),
            cond=int(bl[25]),
            inv=inv,
            room=[int(g[y][x]) for y in range(y0, y0 + h) for x in range(x0, x0 + w)],
        )


def main():
    gym_id, episodes, out_path = sys.argv[1], int(sys.argv[2]), sys.argv[3]
    first_seed = int(sys.argv[4]) if len(sys.argv) > 4 else 0
    rec = Recorder(gym_id)
    u = rec.env
    small = gym_id.startswith("MiniHack-Levitate")
    room = (36, 9, 5, 5) if small else (36, 7, 8, 8)
    n_actions = u.action_space.n
    with open(out_path, "w") as out:
        for ep in range(episodes):
            seed = first_seed + ep
            u.seed(seed, seed, False)
            rec.msgs, rec.snapshot, rec.quitting = [], None, False
            obs, _ = u.reset()
            inv = {chr(int(l)): (int(g), text(s)) for l, g, s in zip(obs["inv_letters"], obs["inv_glyphs"], obs["inv_strs"]) if int(l)}
            bl = obs["blstats"]
            hero = (int(bl[0]), int(bl[1]))
            objects = [[x, y, int(obs["glyphs"][y][x])]
                       for y in range(21) for x in range(79)
                       if int(obs["glyphs"][y][x]) in TASK_GLYPHS]
            init = dict(
                hero=list(hero),
                str125=int(bl[3]),
                flint=int(inv["c"][1].split()[0]),
                rocks=int(inv["d"][1].split()[0]),
                blessed=["blessed" in inv[k][1] for k in "abe"],
                objects=objects,
                message=text(obs["message"]),
                frame=rec.frame(obs, room),
            )
            rng = np.random.default_rng(seed)
            steps = []
            while True:
                a = int(rng.integers(n_actions))
                rec.msgs, rec.snapshot, rec.quitting = [], None, False
                obs, r, te, tr, info = u.step(a)
                src = rec.snapshot if (te and rec.snapshot is not None) else obs
                f = rec.frame(src, room)
                f.update(a=a, msgs=[m.decode("latin-1") for m in rec.msgs], r=float(r),
                         end=int(info["end_status"]))
                steps.append(f)
                if te or tr:
                    break
            out.write(json.dumps(dict(env=gym_id, seed=seed, init=init, steps=steps)) + "\n")
    u.close()


if __name__ == "__main__":
    main()
