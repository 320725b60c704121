"""Compacts full lock-step traces (from lockstep_trace.py) into the test fixture that
`crates/envs/tests/lockstep.rs` replays on the lite port without the real game.

Usage: python compact_traces.py <trace.jsonl> <episodes> <out.jsonl>

Per episode the fixture keeps the start (hero, strength, flint and rock counts, blessed
starting items, objects), the actions, the index of the first step whose outcome is random
(a bolt, a potion occupant, ...; comparison stops there), and per step the low 32 bits of the FNV-1a (64) digest
of the frame: final message, message list, hero position, time, HP, condition bits,
inventory, room glyphs, reward, end status (see `digest` below; the Rust test computes the
same string).
"""
import json
import sys

RANDOM_EVENTS = ["dressing maneuver", "bolt of cold", "ghost", "djinni", "Ouch!", "wrest",
                 "Nothing happens", "glows and fades", "You produce"]


def fnv1a64(data):
    h = 0xCBF29CE484222325
    for b in data:
        h ^= b
        h = (h * 0x100000001B3) & 0xFFFFFFFFFFFFFFFF
    return h


def digest(f):
    inv = "\x1e".join(f"{letter}:{glyph}:{text}" for letter, glyph, text in f["inv"])
    fields = [
        f["msg"],
        "\x1e".join(f["msgs"]),
        f"{f['pos'][0]},{f['pos'][1]}",
        str(f["t"]),
        str(f["hp"]),
        str(f["cond"]),
        inv,
        ",".join(str(g) for g in f["room"]),
        f"{f['r']:.2f}",
        str(f["end"]),
    ]
    return "%08x" % (0xFFFFFFFF & fnv1a64("\x1f".join(fields).encode("latin-1")))


def main():
    src, n, out_path = sys.argv[1], int(sys.argv[2]), sys.argv[3]
    kept = 0
    with open(src) as inp, open(out_path, "w") as out:
        for line in inp:
            if kept >= n:
                break
            ep = json.loads(line)
            init = ep["init"]
            if not init["objects"] or init["message"].startswith("There is"):
                continue  # an object under the hero is not visible at reset
            stop = len(ep["steps"])
            for i, s in enumerate(ep["steps"]):
                text = json.dumps(s["msgs"]) + s["msg"]
                if any(e in text for e in RANDOM_EVENTS):
                    stop = i
                    break
            steps = ep["steps"][:stop]
            out.write(json.dumps(dict(
                seed=ep["seed"], hero=init["hero"], str125=init["str125"], flint=init["flint"],
                rocks=init["rocks"], blessed=init["blessed"], objects=init["objects"],
                actions=[s["a"] for s in steps], stop=stop,
                digests=[digest(s) for s in steps])) + "\n")
            kept += 1


if __name__ == "__main__":
    main()
