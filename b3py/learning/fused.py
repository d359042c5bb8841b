"""A learning node's tick as one generated function for the target type it is ticked against.

The hooks (``_tick_by_hooks``) run the learning rules through calls: the state, reward, ready
and mask sources each through a reader, ``decide``, ``current_epsilon``, the performer, ``update`` and
``_alpha``, about a dozen Python calls a tick. For a node whose class overrides none of those
rules (``_Classic._rules``) the code of all of them is written out in one function, with each
source's read generated for the target type in place (``sources.read_code``): the same reads,
writes, draws and errors in the same order, a dozen calls less. One code object is made per
combination of node kind and kinds of source, shared by every node of that combination.

What the function leaves to the node's own methods, where it is rare or needs more than the
rules: a tie-break ``_ties`` forces (exact scoring) and the random baseline
(``random_policy``) decide through ``decide``; a traced tick or node (its updates go to the
trace), intra-option learning or another type of target go through ``_Classic._tick_slow``
(which binds a new type and comes back, or ticks through the hooks).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

from b3py.base.errors import TreeError
from b3py.core.status import ERROR, FAILURE, RUNNING, SUCCESS
from b3py.learning.sources import READ_NAMES, inline_name, read_code, read_needs

#: the rules written out here (with the hooks of ``_Classic._rules``): a class that overrides
#: one keeps its node off the generated tick
FUSED_HOOKS = ("decide", "current_epsilon", "values", "update", "_alpha", "_best",
               "_allowed_of", "choices", "tick", "_tell")

_CODE: dict[tuple, Callable] = {}


def _indent(lines: list[str], n: int) -> list[str]:
    return [" " * n + ln for ln in lines]


def _decide(masked: bool) -> list[str]:
    """ε-greedy on the row ``q`` of state ``s`` (``_Learner.decide``, its common case)."""
    lines = [
        "if node._ties is not None or node.random_policy:",
        "    a = node.decide(tick, s, allowed)" if masked else "    a = node.decide(tick, s)",
        "else:",
        "    q = node.q.get(s) or node.values(s)",
        "    rng = node._draws",
        "    if node.frozen:",
        "        eps = 0.0",
        "    else:",
        "        eps = node.epsilon",
        "        sch = node.epsilonSchedule",
        "        if sch != 'constant':",
        "            if sch == 'linear':",
        "                eps = eps - node.epsilonDecay * node.decisions",
        "            else:",
        "                eps = eps * (node.epsilonDecay ** node.decisions)",
        "        fl = node.epsilonMin",
        "        if not eps > fl:",
        "            eps = fl",
        "    explored = eps > 0 and rng.random() < eps",
        "    if explored:",
    ]
    if masked:
        lines += [
            "        a = allowed[rng.integers(len(allowed))]",
            "    else:",  # (max, its first maximal and the count of ties, in one loop)
            "        a = -1",
            "        for i in allowed:",
            "            v = q[i]",
            "            if a < 0 or v > best:",
            "                best, a, nt = v, i, 1",
            "            elif v == best:",
            "                nt += 1",
            "        if nt > 1:",
            "            ties = [i for i in allowed if q[i] == best]",
            "            a = ties[rng.integers(nt)]",
        ]
    else:
        lines += [
            "        a = rng.integers(len(q))",
            "    else:",
            "        best = max(q)",
            "        a = q.index(best)",
            "        if q.count(best) != 1:",
            "            ties = [i for i, v in enumerate(q) if v == best]",
            "            if len(ties) > 1:",
            "                a = ties[rng.integers(len(ties))]",
        ]
    return lines + ["    node.decisions += 1", "    if node.listeners:",
                    "        node._tell(tick, s, q, a, explored, allowed)" if masked else
                    "        node._tell(tick, s, q, a, explored, None)"]


def _update(state: list[str], state_out: str, mask: list[str] | None, mask_out: str
            ) -> list[str]:
    """``_Learner.update(mem['s'], a, mem['R'], k, s', allowed')`` written out: s' (and its
    mask) are read first, as the call's arguments were, then the rule runs unless frozen."""
    lines = ["if node.episodic:", "    s2 = None", "else:",
             *_indent(state, 4), f"    s2 = {state_out}"]
    if mask is not None:
        lines += [*_indent(mask, 4), f"    al2 = node._allowed_of({mask_out})"]
    lines += [
        "if not (node.frozen or node.random_policy):",
        "    Q = node.q",
        "    q = Q.get(s0) or node.values(s0)",
        "    if s2 is None:",
        "        target = R",
        "    else:",
        "        row = Q.get(s2) or node.values(s2)",
    ]
    if mask is not None:
        lines += ["        if al2:", "            best = row[al2[0]]", "            for i in al2:",
                  "                v = row[i]", "                if v > best:",
                  "                    best = v", "        else:", "            best = max(row)"]
    else:
        lines += ["        best = max(row)"]
    lines += [
        "        target = R + (node.gamma ** k) * best",
        "    cnt = node.n.get(s0)",
        "    if cnt is None:",
        "        cnt = node.n[s0] = [0] * len(node.choices)",
        "    cnt[a] += 1",
        "    if node.alphaSchedule == 'visits':",
        "        al = visits_step(cnt[a], node.alphaPower)",
        "        if not al > node.alphaMin:",
        "            al = node.alphaMin",
        "    else:",
        "        al = node.alpha",
        "    q[a] += al * (target - q[a])",
    ]
    return lines


def _perform(method: str | None) -> list[str]:
    """``sources.performer``'s call on a target's method written out (its status in
    ``status``; ``method``: the method's name); any other performer is the node's own."""
    if method is None:
        return ["status = node._do(tick, node.actions[a])"]
    return ["try:", f"    f = t.{method}", "except AttributeError:", "    f = None",
            "if not callable(f):", "    raise not_method()", "status = f(node.actions[a])",
            "if status is True or status is None:", "    status = SUCCESS",
            "elif status is False:", "    status = FAILURE"]


def fused_tick(node: Any, tt: type, visits_step: Callable) -> Callable[[Any], Any]:
    """The generated tick of ``node`` (a built-in learning node's rules: ``_Classic`` asks
    only for a node that keeps them) for targets of type ``tt``; ``visits_step``: the visits
    schedule's step size."""
    composite = node._composite
    skinds, sneeds, smissing = read_needs(node, node._state_src, tt)
    rkinds, rneeds, rmissing = read_needs(node, [node._reward_src], tt)
    ready = None if composite else node._ready_src
    allowed = None if composite else node._allowed_src
    ykinds, yneeds, ymissing = read_needs(node, [ready], tt) if ready else ((), [], None)
    mkinds, mneeds, mmissing = read_needs(node, [allowed], tt) if allowed else ((), [], None)
    pkind, pname = ("", "") if composite else node._perform_src
    names = tuple(tuple(inline_name(k, v) for k, v in zip(kinds, needs)) for kinds, needs in
                  ((skinds, sneeds), (rkinds, rneeds), (ykinds, yneeds), (mkinds, mneeds)))
    method = inline_name("attr", pname) if pkind == "target" and \
        not issubclass(tt, Mapping) else None
    key = (composite, skinds, rkinds, ykinds, mkinds, names, method)
    make = _CODE.get(key)
    if make is None:
        make = _CODE[key] = _generate(key)
    args = dict(node=node, NID=node.id, TT=tt, slow=node._tick_slow,
                smissing=smissing, rmissing=rmissing, ymissing=ymissing, mmissing=mmissing,
                visits_step=visits_step, not_method=lambda: TreeError(
                    f"{node!r}: target.{pname} is not a method of the target"))
    for tag, needs in (("s", sneeds), ("r", rneeds), ("y", yneeds), ("m", mneeds)):
        for i, v in enumerate(needs):
            args[f"{tag}a{i}"] = v
    return make(**args)


def _generate(key: tuple) -> Callable:
    composite, skinds, rkinds, ykinds, mkinds, names, method = key
    state, state_out = read_code(skinds, "state", "s", names[0])
    reward, reward_out = read_code(rkinds, "reward", "r", names[1])
    mask, mask_out = read_code(mkinds, "value", "m", names[3]) if mkinds else (None, "")
    body = ["t = tick.target", "if type(t) is not TT or tick.tracer is not None or "
            "node.intraOption or node._tracer is not None:", "    return slow(tick)"]
    if composite:
        body += ["execs = node._execs", "if not execs:", "    return ERROR"]
    body += ["nodes = tick._mem.nodes", "mem = nodes.get(NID)", "if mem is None:",
             "    mem = nodes[NID] = {}", "a = mem.get('choice')", "if a is None:"]
    start = []
    if ykinds:
        yread, yout = read_code(ykinds, "value", "y", names[2])
        start += [*yread, f"if not {yout}:", "    return FAILURE"]
    if mask is not None:
        start += [*mask, f"allowed = node._allowed_of({mask_out})", "if allowed == ():",
                  "    return FAILURE"]
    # (the choice's state, return and step count are read from locals after the choice ran;
    # the memory holds them all along, as the rules' code keeps them)
    start += [*reward, f"{reward_out}", *state, f"s = {state_out}", *_decide(mask is not None),
              "mem['choice'] = a", "mem['s'] = s0 = s", "mem['sk'] = s", "mem['R'] = R = 0.0",
              "mem['k'] = k = 0"]
    body += _indent(start, 4)
    body += ["else:", "    s0 = mem['s']", "    R = mem['R']", "    k = mem['k']"]
    if composite:
        body += ["status = execs[a](tick)"]
    else:
        body += _perform(method)
    body += [*reward, f"r = {reward_out}", "if r:", "    R += (node.gamma ** k) * r",
             "k += 1", "mem['R'] = R", "mem['k'] = k",
             "if status != RUNNING:", *_indent(_update(state, state_out, mask, mask_out), 4),
             "    mem['choice'] = None", "return status"]
    names = ["node", "NID", "TT", "slow", "smissing", "rmissing", "ymissing", "mmissing",
             "visits_step", "not_method"]
    for tag, kinds in (("s", skinds), ("r", rkinds), ("y", ykinds), ("m", mkinds)):
        names += [f"{tag}a{i}" for i in range(len(kinds))]
    code = [f"def make({', '.join(names)}):", "    def tick(tick):", *_indent(body, 8),
            "    return tick"]
    ns: dict[str, Any] = dict(READ_NAMES, ERROR=ERROR, FAILURE=FAILURE, RUNNING=RUNNING,
                              SUCCESS=SUCCESS)
    exec(compile("\n".join(code), f"<b3py learning tick {key}>", "exec"), ns)  # noqa: S102
    return ns["make"]
