"""A ``.dps`` world as a Gymnasium environment.

``DpsEnv(path, stage=None)`` steps the scenario's rules world directly with action calls:

- **actions**: the world's actions with their ranged parameters. When every parameter is a
  whole number, a symbol or a bool (the grid worlds: ``reach x y``, ``grasp``, ``release``),
  the action space is ``Discrete(N)`` over every call (``env.calls[i]`` is its text, e.g.
  ``"reach 2 3"``); with a float parameter it is a ``Dict`` with ``"action"`` (which action)
  and one entry per ``"ACTION.PARAM"``. ``step`` also takes a call's text.
- **observations**: a ``Dict`` with one entry per sensor (declared, or emitted by a rule), each
  a ``Sequence`` of what the sensor reports (one ``Dict`` per thing perceived: numbers as
  ``Box`` within their declared range, bools as ``Discrete(2)``, symbols as ``Text``).
- **reward and termination**: the stage's ``until`` condition (reward 1 when it holds after a
  step, and the episode terminates), or the callables ``until(state)`` / ``reward(state,
  reached)`` on the world's true state; the episode is truncated at the stage's ``at most`` /
  ``run`` limit (or ``max_steps``), or when the world refuses an action (``info["error"]``).
- ``reset(seed=)``: the initial world (the stages' start operations up to the chosen stage
  carried out), its sensor noise seeded by ``seed``.

``env.dev_pschema_agent(...)`` makes the paper's agent for this world and ``env.play(agent)``
lets it take one execution (a schema or a whole chain) in the same world, with the same reward,
termination and truncation.
"""

from __future__ import annotations

import itertools
import json
import os
import string
from typing import Any, Callable, Optional, Union

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from . import DpsError, Scenario, _sets, _usage_error, _weights, load

__all__ = ["DpsEnv", "MAX_DISCRETE_ACTIONS"]

#: Beyond this many calls the action space is a ``Dict`` rather than one ``Discrete``.
MAX_DISCRETE_ACTIONS = 100_000
#: The characters a symbol may have in a ``Text`` space, and its longest length.
SYMBOL_CHARSET = string.ascii_letters + string.digits + "_-.:/+'@#$%&*!?=<>()[]{}, "
SYMBOL_LENGTH = 256
#: The episode length when the stage has no limit and none is given.
DEFAULT_MAX_STEPS = 100

_INT = np.iinfo(np.int64)


def _value_text(v: Any) -> str:
    if isinstance(v, (bool, np.bool_)):
        return "true" if v else "false"
    if isinstance(v, (float, np.floating)):
        return repr(float(v))
    return str(int(v)) if isinstance(v, (int, np.integer)) else str(v)


def _param_values(kind: Any) -> Optional[list]:
    """Every value of a finite parameter kind; ``None`` for a float range."""
    if kind == "Bool":
        return [False, True]
    (tag, body), = kind.items()
    if tag == "Int":
        return list(range(int(body["min"]), int(body["max"]) + 1))
    if tag == "Sym":
        return list(body["choices"])
    return None


def _param_space(kind: Any) -> spaces.Space:
    if kind == "Bool":
        return spaces.Discrete(2)
    (tag, body), = kind.items()
    if tag == "Int":
        lo, hi = int(body["min"]), int(body["max"])
        return spaces.Discrete(hi - lo + 1, start=lo)
    if tag == "Sym":
        return spaces.Discrete(len(body["choices"]))
    return spaces.Box(float(body["min"]), float(body["max"]), shape=(), dtype=np.float64)


def _field_space(field: dict) -> Optional[spaces.Space]:
    ty, rng = field["type"], field.get("range")
    if ty == "int":
        lo, hi = (int(rng[0]), int(rng[1])) if rng else (_INT.min, _INT.max)
        return spaces.Box(lo, hi, shape=(), dtype=np.int64)
    if ty == "float":
        lo, hi = (float(rng[0]), float(rng[1])) if rng else (-np.inf, np.inf)
        return spaces.Box(lo, hi, shape=(), dtype=np.float64)
    if ty == "bool":
        return spaces.Discrete(2)
    if ty == "symbol":
        return spaces.Text(max_length=SYMBOL_LENGTH, min_length=0, charset=SYMBOL_CHARSET)
    return None  # positions and entities are never reported by a sensor


class DpsEnv(gym.Env):
    """A ``.dps`` world (a path or a loaded :class:`dps.Scenario`) as a Gymnasium environment;
    see the module's documentation."""

    metadata = {"render_modes": ["ansi"], "render_fps": 4}

    def __init__(
        self,
        path: Union[str, "os.PathLike[str]", Scenario],
        stage: Optional[str] = None,
        until: Optional[Callable[[dict], bool]] = None,
        reward: Optional[Callable[[dict, bool], float]] = None,
        max_steps: Optional[int] = None,
        render_mode: Optional[str] = None,
    ) -> None:
        self.scenario = path if isinstance(path, Scenario) else load(path)
        native = self.scenario._native
        self._stages = json.loads(native.stages_json())
        self.stage = self._choose_stage(stage)
        self._until = until
        self._reward = reward
        chosen = next((s for s in self._stages if s["name"] == self.stage), None)
        if max_steps is None:
            max_steps = chosen["limit"] if chosen and chosen["limit"] else DEFAULT_MAX_STEPS
        self.max_steps = int(max_steps)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode {render_mode!r} is not one of {self.metadata['render_modes']}")
        self.render_mode = render_mode
        self.spec_dict = json.loads(native.spec_json())
        self._build_action_space()
        self._build_observation_space(json.loads(native.sensors_json()))
        self._world = None
        self._steps = 0

    # ---- spaces -------------------------------------------------------------------------------

    def _choose_stage(self, stage: Optional[str]) -> Optional[str]:
        names = [s["name"] for s in self._stages]
        if stage is not None:
            if stage not in names:
                raise _usage_error(
                    f"the scenario has no stage `{stage}`; its stages are "
                    + (", ".join(f"`{n}`" for n in names) or "none")
                )
            return stage
        with_goal = [s["name"] for s in self._stages if s["goal"]]
        if with_goal:
            return with_goal[0]
        return names[0] if names else None

    def _build_action_space(self) -> None:
        actions = self.spec_dict["actions"]
        self._actions = actions
        finite = [[_param_values(p["kind"]) for p in a["params"]] for a in actions]
        count = sum(
            int(np.prod([len(v) for v in vals])) if all(v is not None for v in vals) else -1
            for vals in finite
        ) if actions else 0
        all_finite = all(all(v is not None for v in vals) for vals in finite)
        if actions and all_finite and 0 < count <= MAX_DISCRETE_ACTIONS:
            #: The text of every call, indexed by the ``Discrete`` action.
            self.calls = [
                " ".join([a["name"], *map(_value_text, combo)])
                for a, vals in zip(actions, finite)
                for combo in itertools.product(*vals)
            ]
            self.action_space = spaces.Discrete(len(self.calls))
        else:
            self.calls = None
            entries = {"action": spaces.Discrete(max(len(actions), 1))}
            for a in actions:
                for p in a["params"]:
                    entries[f"{a['name']}.{p['name']}"] = _param_space(p["kind"])
            self.action_space = spaces.Dict(entries)

    def _build_observation_space(self, sensors: list) -> None:
        fields: dict = {}
        for s in sensors:
            mine = fields.setdefault(s["name"], {})
            for f in s["fields"]:
                space = _field_space(f)
                if space is not None and f["name"] not in mine:
                    mine[f["name"]] = (f, space)
        self._fields = fields
        self.observation_space = spaces.Dict(
            {
                name: spaces.Sequence(spaces.Dict({k: sp for k, (_, sp) in fs.items()}), stack=False)
                for name, fs in fields.items()
            }
        )

    def action_text(self, action: Any) -> str:
        """The call an action of :attr:`action_space` stands for, e.g. ``"reach 2 3"``."""
        if isinstance(action, str):
            return action
        if self.calls is not None:
            return self.calls[int(action)]
        a = self._actions[int(action["action"])]
        args = []
        for p in a["params"]:
            v = action[f"{a['name']}.{p['name']}"]
            kind = p["kind"]
            if kind == "Bool":
                args.append(_value_text(bool(v)))
            elif "Sym" in kind:
                args.append(kind["Sym"]["choices"][int(v)])
            elif "Float" in kind:
                args.append(_value_text(float(np.asarray(v))))
            else:
                args.append(_value_text(int(v)))
        return " ".join([a["name"], *args])

    # ---- observations -------------------------------------------------------------------------

    def _encode(self, sensor: str, props: dict) -> dict:
        out = {}
        for name, (f, space) in self._fields[sensor].items():
            v = props.get(name)
            if f["type"] == "int":
                out[name] = np.array(space.low if v is None else v, dtype=np.int64)
            elif f["type"] == "float":
                x = float(space.low if v is None or isinstance(v, bool) else v)
                out[name] = np.array(np.clip(x, space.low, space.high), dtype=np.float64)
            elif f["type"] == "bool":
                out[name] = np.int64(bool(v))
            else:
                out[name] = "" if v is None else str(v)[:SYMBOL_LENGTH]
        return out

    def _observe(self) -> dict:
        grouped: dict = {name: [] for name in self._fields}
        for o in json.loads(self._world.perceive_json()):
            if o["sensor"] in grouped:
                grouped[o["sensor"]].append(self._encode(o["sensor"], o["props"]))
        return {name: tuple(items) for name, items in grouped.items()}

    def state(self) -> dict:
        """The world's true state: entity → property → value (as in a trace's ``world``)."""
        return json.loads(self._world.state_json())

    # ---- the Gymnasium API --------------------------------------------------------------------

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None):
        super().reset(seed=seed)
        world_seed = int(self.np_random.integers(0, 2**63 - 1))
        self._world = self.scenario._native.world(world_seed)
        for s in self._stages:
            self._world.apply_stage(s["name"], "start")
            if s["name"] == self.stage:
                break
        self._steps = 0
        return self._observe(), {"stage": self.stage}

    def _after(self, info: dict):
        if self.stage is not None:
            self._world.apply_stage(self.stage, "after_each")
        self._steps += 1
        if self._until is not None:
            reached = bool(self._until(self.state()))
        elif self.stage is not None:
            reached = bool(self._world.holds(self.stage))
        else:
            reached = False
        reward = (
            float(self._reward(self.state(), reached))
            if self._reward is not None
            else (1.0 if reached else 0.0)
        )
        truncated = not reached and self._steps >= self.max_steps
        return self._observe(), reward, reached, truncated, info

    def step(self, action: Any):
        if self._world is None:
            raise _usage_error("call reset() before step()")
        text = self.action_text(action)
        try:
            self._world.act(text)
        except DpsError as e:
            # The world refused (e.g. a rule moved something off the grid): the episode ends.
            return self._observe(), 0.0, False, True, {"action": text, "error": e.text}
        return self._after({"action": text})

    def dev_pschema_agent(
        self,
        seed: int = 0,
        weights: Any = None,
        excitation: Optional[str] = None,
        memory: Any = None,
        **switches: Any,
    ):
        """The scenario's Dev-PSchema agent (its agent block, with ``weights``, ``excitation``
        and readings as keywords applied as ``dps run`` applies them), for :meth:`play`."""
        return self.scenario._native.agent(
            seed=seed,
            weights=_weights(weights),
            excitation=excitation,
            set=_sets(switches),
            memory=memory,
        )

    def play(self, agent):
        """One execution of the Dev-PSchema ``agent`` (a schema, or a chain's every action) in
        this environment's world; returns what :meth:`step` returns, its trace record in
        ``info["record"]``."""
        if self._world is None:
            raise _usage_error("call reset() before play()")
        try:
            record = json.loads(agent.step(self._world, stage=self.stage or "gym"))
        except DpsError as e:
            return self._observe(), 0.0, False, True, {"error": e.text}
        return self._after({"action": " → ".join(record["actions"]), "record": record})

    def render(self):
        if self.render_mode == "ansi" and self._world is not None:
            return self._world.render()
        return None


gym.register(id="dps/World-v0", entry_point="dps.gym:DpsEnv")
