"""The Python side of mead's bridge to the real MiniHack (NLE), protocol version 1.

One game per process: `python -u mead_bridge.py`, with this folder on PYTHONPATH (for
mead_envs, which registers MEAD-Sandbox-v0 and MEAD-LevitateFreeze-v0).

Requests, one ASCII line each on stdin:
    HELLO <version>        reply INFO {"protocol": 1, "nle": ..., "minihack": ..., "python": ...}
    MAKE <gym_id>          reply INFO {"actions": [[index, keycode, char, name], ...], "max_episode_steps": n}
    SEED <core> <disp>     no reply; NetHack's seeds for the next reset only
    RESET                  reply OBS
    STEP <action_index>    reply OBS
    CLOSE                  exit 0, no reply

Replies, little-endian: u32 magic 0x4D48424B, u8 kind (1 INFO, 2 OBS, 3 ERROR), then
    INFO / ERROR: u32 length + UTF-8 (JSON / the Python traceback)
    OBS: u8 flags (1 terminated, 2 truncated, 4 snapshot), i8 end_status, u16 n_msgs, f32 reward,
         i16 glyphs[21*79], i32 blstats[27], u8 message[256], i16 inv_glyphs[55],
         u8 inv_letters[55], u8 inv_oclasses[55], u8 inv_strs[55*80],
         n_msgs x (u16 length + bytes): every message line of the step, --More-- pages included.

On a terminal step NLE returns a garbage observation (its buffers after quitting); the arrays
sent are instead a snapshot taken at "You die..." / "It is fatal." or just before the quit.
"""
import json
import struct
import sys
import traceback

PROTOCOL = 1
MAGIC = 0x4D48424B
KEYS = ["glyphs", "blstats", "message", "inv_glyphs", "inv_letters", "inv_oclasses", "inv_strs"]
OUT = sys.stdout.buffer


def send(kind, payload):
    OUT.write(struct.pack("<IBI", MAGIC, kind, len(payload)) + payload)
    OUT.flush()


def send_json(obj):
    send(1, json.dumps(obj).encode())


class Game:
    def __init__(self, gym_id):
        import gymnasium as gym
        import minihack  # noqa: F401
        import mead_envs  # noqa: F401
        import numpy as np

        self.np = np
        self.env = gym.make(gym_id, observation_keys=KEYS).unwrapped
        u = self.env
        self.index = {k: u._observation_keys.index(k) for k in KEYS}
        self.msgs, self.snapshot, self.quitting = [], None, False
        step, quit_game = u.nethack.step, u._quit_game

        def step_wrapper(key):
            o, done = step(key)
            m = bytes(o[self.index["message"]]).split(b"\0", 1)[0]
            if m and not self.quitting and (not self.msgs or self.msgs[-1] != m):
                self.msgs.append(m)
            if self.snapshot is None and (m.startswith(b"You die") or b"It is fatal" in m):
                self.snapshot = self.copy(o)
            return o, done

        def quit_wrapper(observation, done):
            if self.snapshot is None:
                self.snapshot = self.copy(u.last_observation)
            self.quitting = True
            return quit_game(observation, done)

        u.nethack.step = step_wrapper
        u._quit_game = quit_wrapper

    def copy(self, o):
        return {k: self.np.array(o[i], copy=True) for k, i in self.index.items()}

    def info(self):
        u = self.env
        return {
            "actions": [[i, int(a), chr(int(a)), a.name] for i, a in enumerate(u.actions)],
            "max_episode_steps": u._max_episode_steps,
        }

    def frame(self, obs, reward, terminated, truncated, end_status):
        np = self.np
        snap = self.snapshot if terminated and self.snapshot is not None else None
        src = snap if snap is not None else obs
        flags = int(terminated) | (2 if truncated else 0) | (4 if snap is not None else 0)
        parts = [struct.pack("<IBBbHf", MAGIC, 2, flags, int(end_status), len(self.msgs), float(reward))]
        parts.append(np.ascontiguousarray(src["glyphs"], dtype="<i2").tobytes())
        parts.append(np.ascontiguousarray(src["blstats"], dtype="<i4").tobytes())
        parts.append(np.ascontiguousarray(src["message"], dtype=np.uint8).tobytes())
        parts.append(np.ascontiguousarray(src["inv_glyphs"], dtype="<i2").tobytes())
        parts.append(np.ascontiguousarray(src["inv_letters"], dtype=np.uint8).tobytes())
        parts.append(np.ascontiguousarray(src["inv_oclasses"], dtype=np.uint8).tobytes())
        parts.append(np.ascontiguousarray(src["inv_strs"], dtype=np.uint8).tobytes())
        for m in self.msgs:
            parts.append(struct.pack("<H", len(m)) + m)
        OUT.write(b"".join(parts))
        OUT.flush()

    def reset(self):
        self.msgs, self.snapshot, self.quitting = [], None, False
        obs, info = self.env.reset()
        self.frame(obs, 0.0, False, False, int(info["end_status"]))

    def step(self, action):
        self.msgs, self.snapshot, self.quitting = [], None, False
        obs, reward, terminated, truncated, info = self.env.step(action)
        self.frame(obs, reward, terminated, truncated, int(info["end_status"]))


def versions():
    import importlib.metadata as md

    found = {}
    for package in ("nle", "minihack", "gymnasium"):
        try:
            found[package] = md.version(package)
        except md.PackageNotFoundError:
            found[package] = None
    return found


def main():
    game = None
    for line in sys.stdin:
        words = line.split()
        if not words:
            continue
        try:
            command = words[0].upper()
            if command == "HELLO":
                send_json(dict(protocol=PROTOCOL, python=sys.version.split()[0], **versions()))
            elif command == "MAKE":
                game = Game(words[1])
                send_json(game.info())
            elif command == "SEED":
                game.env.seed(int(words[1]), int(words[2]), False)
            elif command == "RESET":
                game.reset()
            elif command == "STEP":
                game.step(int(words[1]))
            elif command == "CLOSE":
                break
            else:
                raise ValueError(f"unknown request {command!r}")
        except Exception:
            send(3, traceback.format_exc().encode())


if __name__ == "__main__":
    main()
