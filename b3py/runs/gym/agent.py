"""A tree as a policy in the user's own Gymnasium loop::

    agent = b3py.gym.Agent(b3py.gym.load("trees/taxi-maxq.json"), env, seed=0)
    obs, info = env.reset(seed=0)
    agent.reset(obs)
    while True:
        obs, r, terminated, truncated, info = env.step(agent.act(obs))
        agent.observe(r, terminated, truncated, obs)
        if terminated or truncated:
            break

In a tree, one tick is one environment step, and a learning node that performs an action reads
its reward and the next state in the same tick. In the user's loop the reward and the next
observation come after ``act`` has returned, so the tick is held at its step: ``act`` runs the
tree up to the step and returns the action; the next ``act`` (with the next observation) or
``observe`` at the episode's end lets that tick finish. The tree runs in a greenlet for this
(``greenlet``, in the ``gym`` extra: a switch costs about a microsecond), or, without it, on a
helper thread, one of the two threads running at a time (a hand-over costs some 20 µs): the
same calls, in the same order, as ``b3py trials`` makes. In a greenlet, the loop's calls must
come from the thread that made the agent's first ``act``.
"""

from __future__ import annotations

import threading
from typing import Any

from b3py.base.errors import ConfigError, TreeError
from b3py.core.blackboard import Blackboard
from b3py.core.status import SUCCESS
from b3py.learning.nodes import learning_nodes, seed_tree
from b3py.runs.gym.envs import EnvSpec, Layout
from b3py.runs.gym.world import GymWorld

try:  # (the tree's tick held at its step: a greenlet's switch, else a thread's hand-over)
    import greenlet as _greenlet
except ImportError:  # pragma: no cover - the gym extra installs it
    _greenlet = None


class _Held(GymWorld):
    """The agent's target: ``step`` records the action and waits for the loop's outcome."""

    def __init__(self, layout: Layout, agent: Agent) -> None:
        super().__init__(layout, None)
        self._agent = agent

    def step(self, action: Any) -> Any:
        if self.chosen is not None:
            super().step(action)  # (the error: a second step in one tick)
        self.chosen = self._layout.action(action)
        self._agent._hand_over("action")
        return SUCCESS


class Agent:
    """``tree`` (``b3py.gym.load``) acting in ``env`` (a Gymnasium environment or an id such
    as ``"Taxi-v4"``; default: the tree's ``env`` property). ``frozen``: greedy, no learning.
    ``seed``: seeds the learning nodes (as ``b3py.load(seed=...)``)."""

    def __init__(self, tree: Any, env: Any = None, frozen: bool = False,
                 seed: Any = None) -> None:
        if env is None:
            env = tree.properties.get("env")
            if not isinstance(env, str):
                raise ConfigError("Agent needs the environment: Agent(tree, env) or the tree's "
                                  "env property")
            if ":" in EnvSpec.parse(env).env_id:  # Gymnasium imports a module:Env id's module
                raise ConfigError(f"the tree's env property {env!r} names a module:Env id: a "
                                  "tree file names no code to import; give Agent(tree, env)")
        spec = EnvSpec.parse(env) if isinstance(env, str) else EnvSpec(env.spec.id,
                                                                       dict(env.spec.kwargs))
        meant = tree.properties.get("env")
        if isinstance(meant, str) and meant and \
                EnvSpec.parse(meant).env_id.split("-")[0] != spec.env_id.split("-")[0]:
            import warnings

            from b3py.classic.loader import LoadWarning
            warnings.warn(f"the tree {tree.title!r} is for {meant} (its env property), the "
                          f"environment given is {spec.env_id}: its nodes may read what this "
                          "environment's observation does not have", LoadWarning, stacklevel=2)
        self.layout = Layout(spec, env if not isinstance(env, str) else spec.make())
        self.tree = tree
        self.world = _Held(self.layout, self)
        self.blackboard = Blackboard()
        if seed is not None:
            seed_tree(tree, seed)
        for n in learning_nodes(tree):
            n.frozen = frozen or n.frozen
        self._turn = threading.Condition()
        self._who = "loop"  # whose turn it is: "loop" or "tree"
        self._why = ""  # why the tree handed back: "action", "closed", "error"
        self._error: BaseException | None = None
        self._thread: threading.Thread | None = None
        self._glet: Any = None  # the tree's greenlet (greenlet installed)
        self._threads = _greenlet is None  # hand over between threads instead
        self._held = False  # a tick waits at its step
        self._ending = False
        self._acted = False  # an action given, its outcome (observe) not yet

    # ---- the loop's side ----------------------------------------------------------------
    def reset(self, observation: Any) -> None:
        """A new episode starts at ``observation`` (the previous one is closed if it was not)."""
        if self._held:
            self._end()
        w = self.world
        w.terminated = w.truncated = False
        w.steps = 0
        w.episode_return = 0.0
        w.show(observation)
        self._acted = False

    def act(self, observation: Any) -> int:
        """The tree's action (its index) at ``observation``."""
        if self._acted:
            raise TreeError("act() again before observe(): give the last action's outcome "
                            "first, agent.observe(reward, terminated, truncated) (its reward "
                            "would be lost, and the learning nodes would learn without it)")
        self.world.show(observation)
        self._run_tree()
        if self._why != "action":
            raise TreeError("the tree ended without taking an action")
        self._acted = True
        return self.world.chosen  # type: ignore[return-value]

    def observe(self, reward: float, terminated: bool = False, truncated: bool = False,
                observation: Any = None) -> None:
        """The outcome of the last action: its reward; at the episode's end, the tick finishes
        and the tree is closed. A terminated episode's state reads as terminal (every
        observation part None); give a truncated one's last ``observation``, which the
        learning nodes bootstrap from (without it they see the state before the step)."""
        w = self.world
        self._acted = False
        w.add_reward(float(reward))
        w.steps += 1
        w.episode_return += float(reward)
        if terminated or truncated:
            w.terminated, w.truncated = bool(terminated), bool(truncated)
            if terminated:
                w.show_terminal()
            elif observation is not None:
                w.show(observation)
            self._end()

    def close(self) -> None:
        """Close the tree and stop its thread (an episode left in the middle)."""
        if self._held:
            self._end()

    # ---- the hand-over between the two threads ------------------------------------------
    def _end(self) -> None:
        self._ending = True
        self._run_tree()
        self._ending = False

    def _run_tree(self) -> None:
        if not self._threads:
            if self._glet is None:
                self._glet = _greenlet.greenlet(self._tree_loop)
            self._glet.parent = _greenlet.getcurrent()  # (the loop, wherever it switched from)
            self._glet.switch()
            self._after_turn()
            return
        if self._thread is None:
            self._thread = threading.Thread(target=self._tree_loop, daemon=True,
                                            name="b3py gym agent")
            self._who = "tree"
            self._thread.start()
        else:
            with self._turn:
                self._who = "tree"
                self._turn.notify_all()
        with self._turn:
            while self._who != "loop":
                self._turn.wait()
        self._after_turn()

    def _after_turn(self) -> None:
        """The tree handed the turn back: raise its error, or note whether a tick is held."""
        if self._why == "error":
            err, self._error = self._error, None
            self._thread = self._glet = None
            self._held = False
            raise err  # type: ignore[misc]
        self._held = self._why == "action"

    def _hand_over(self, why: str) -> None:
        """(The tree's side) give the turn to the loop and wait for it back."""
        if not self._threads:
            self._why = why
            self._glet.parent.switch()
            return
        with self._turn:
            self._why = why
            self._who = "loop"
            self._turn.notify_all()
            while self._who != "tree":
                self._turn.wait()

    def _tree_loop(self) -> None:
        from b3py.runs.gym.training import IDLE_TICKS
        w, tree, bb = self.world, self.tree, self.blackboard
        idle = 0
        try:
            while True:
                if self._ending:
                    tree.close(w, bb)
                    self._hand_over("closed")
                    continue
                w.begin_tick()
                tree.tick(w, bb)
                idle = idle + 1 if w.chosen is None else 0
                if idle >= IDLE_TICKS:
                    raise TreeError(f"the tree ticked {IDLE_TICKS} times in a row without "
                                    "taking an action (no target.step)")
        except BaseException as e:  # handed to the loop's side, raised there
            if not self._threads:
                if isinstance(e, _greenlet.GreenletExit):
                    raise  # (the agent was dropped with a tick held: nothing to hand over)
                self._error = e
                self._why = "error"
                return  # (the greenlet ends: its parent, the loop, goes on)
            with self._turn:
                self._error = e
                self._why = "error"
                self._who = "loop"
                self._turn.notify_all()
