"""The paper's two custom tasks in the real MiniHack, described in docs/minihack-game.md ("The
custom tasks"). `import mead_envs` registers

  MEAD-Sandbox-v0         each levitation and freeze object with p = 0.5, a second copy with
                          p = 0.5; any use gives +1 and ends the episode
  MEAD-LevitateFreeze-v0  a wand of cold or a frost horn, and a levitation item; the freeze
                          ends the episode, with reward 1 only while levitating

Both use the 17-action set, the MiniHackSkill defaults, 250 steps and an 8 x 8 lit room; the
objects stand on distinct random cells (a pile cannot be picked up).
"""
from minihack import MiniHackSkill, RewardManager
from minihack.envs import register
from minihack.reward_manager import Event
from nle import nethack

ACTIONS = tuple(nethack.CompassDirection) + (
    nethack.Command.PICKUP,
    nethack.Command.ZAP,
    nethack.Command.WEAR,
    nethack.Command.APPLY,
    nethack.Command.QUAFF,
    nethack.Command.PUTON,
    nethack.Command.FIRE,
    nethack.Command.READ,
    nethack.Command.RUSH,
)
LEVITATION = ["You float up", "You start to float in the air", "Up, up, and awaaaay!",
              "a ring of levitation (on left hand)", "a ring of levitation (on right hand)"]
FREEZE = ["The bolt of cold bounces!"]

_CELLS = ",".join(f"({x},{y})" for y in range(8) for x in range(8))
_ROOM = ("MAZE: \"mylevel\", ' '\nFLAGS:hardfloor\nINIT_MAP: solidfill,' '\nGEOMETRY:center,center\n"
         "MAP\n" + "........\n" * 8 + "ENDMAP\nREGION:(0,0,7,7),lit,\"ordinary\"\n"
         f"$place = {{ {_CELLS} }}\nSHUFFLE: $place\n")


def _one_or_two(obj, slot):
    return (f"IF [50%] {{\n    OBJECT:{obj},$place[{slot}],blessed\n"
            f"    IF [50%] {{\n        OBJECT:{obj},$place[{slot + 1}],blessed\n    }}\n}}\n")


SANDBOX_DES = _ROOM + "".join(_one_or_two(obj, 2 * i) for i, obj in enumerate(
    ["('[',\"levitation boots\")", "('=',\"levitation\")", "('!',\"levitation\")",
     "('(',\"frost horn\")", "('/',\"cold\")"]))

LEVITATE_FREEZE_DES = _ROOM + """IF [50%] {
    OBJECT:('/',"cold"),$place[0],blessed
} ELSE {
    OBJECT:('(',"frost horn"),$place[0],blessed
}
IF [33%] {
    OBJECT:('!',"levitation"),$place[1],blessed
} ELSE {
    IF [50%] {
        OBJECT:('=',"levitation"),$place[1],blessed
    } ELSE {
        OBJECT:('[',"levitation boots"),$place[1],blessed
    }
}
"""


def _message(env, observation):
    return bytes(observation[env._original_observation_keys.index("message")]).decode("latin-1")


class FreezeWhileLevitating(Event):
    """Ends the episode on the freeze message; reward 1 only if the hero levitates then."""

    def __init__(self):
        super().__init__(1.0, False, True, False)

    def check(self, env, previous_observation, action, observation):
        if any(m in _message(env, observation) for m in FREEZE):
            self.achieved = True
            condition = int(observation[env._blstats_index][nethack.NLE_BL_CONDITION])
            return 1.0 if condition & nethack.BL_MASK_LEV else 0.0
        return 0.0


class Sandbox(MiniHackSkill):
    def __init__(self, *args, **kwargs):
        rewards = RewardManager()
        rewards.add_message_event(LEVITATION + FREEZE)
        kwargs.setdefault("actions", ACTIONS)
        kwargs.setdefault("max_episode_steps", 250)
        super().__init__(*args, des_file=SANDBOX_DES, reward_manager=rewards, **kwargs)


class LevitateFreeze(MiniHackSkill):
    def __init__(self, *args, **kwargs):
        rewards = RewardManager()
        rewards.add_event(FreezeWhileLevitating())
        kwargs.setdefault("actions", ACTIONS)
        kwargs.setdefault("max_episode_steps", 250)
        super().__init__(*args, des_file=LEVITATE_FREEZE_DES, reward_manager=rewards, **kwargs)


register(id="MEAD-Sandbox-v0", entry_point="mead_envs:Sandbox")
register(id="MEAD-LevitateFreeze-v0", entry_point="mead_envs:LevitateFreeze")
