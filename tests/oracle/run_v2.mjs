// Tick built Behavior3 v2 trees with npm behavior3 1.3.0 and record what b3py's v2 runtime must
// reproduce: per tick the tree status, the running node, the stack (node ids), the blackboard's
// variables (without the runtime's temp variables) and the lines Log nodes printed.
// (a tick's lines include those of the context update after it: timers fire there).
// stdin: JSON [{tree, ticks, dt, events: {tick: [event, ...]}}]; stdout: JSON results.
import fs from "fs";
import { Context, Node, Tree } from "./b3v2.mjs";

let lines = [];
for (const level of ["log", "info", "debug", "warn", "error"]) {
  // a node's exception prints its message and then the JavaScript stack: keep the message
  console[level] = (...args) => { lines.push(args.map(String).join(" ").split("\n")[0]); };
}

// A scripted leaf: returns args.seq[k % len] on its k-th tick (k counted in the blackboard, as
// variable n<id>) and writes k to its output slot.
class Script extends Node {
  onTick(tree) {
    const key = "n" + this.id;
    const k = tree.blackboard.get(key) ?? 0;
    tree.blackboard.set(key, k + 1);
    this.output.push(k);
    const seq = this.args.seq;
    return seq[k % seq.length];
  }
  static get descriptor() {
    return { name: "Script", type: "Action", children: 0, desc: "scripted leaf",
             args: [{ name: "seq", type: "json" }], output: ["k?"] };
  }
}

// b3py's stand-ins (declared=True) for a palette's actions and conditions that have no class:
// they succeed
function standIn(name, type) {
  return class extends Node {
    onTick() { return "success"; }
    static get descriptor() { return { name, type, desc: "stand-in" }; }
  };
}

class Ctx extends Context {
  constructor(data, standins) {
    super(); this.data = data; this.registerNode(Script);
    for (const [name, type] of Object.entries(standins ?? {})) this.registerNode(standIn(name, type));
  }
  loadTree(path) { this.trees[path] = this._createTree(this.data); return this.trees[path]; }
}

const cases = JSON.parse(fs.readFileSync(0, "utf-8"));
const out = [];
for (const c of cases) {
  lines = [];
  let res;
  try {
    const ctx = new Ctx(JSON.parse(JSON.stringify(c.tree)), c.standins);
    ctx.loadTree("t");
    const tree = new Tree(ctx, {}, "t");
    const ticks = [];
    for (let i = 0; i < c.ticks; i++) {
      lines = [];
      const status = tree.tick();
      for (const ev of (c.events[i] ?? [])) ctx.dispatch(ev);
      const vars = {};
      for (const k of Object.keys(tree.blackboard.values).sort()) {
        if (!k.startsWith("__TEMP_VAR")) vars[k] = tree.blackboard.values[k];
      }
      ticks.push({ status, running: tree.runningNode ? tree.runningNode.id : null,
                   stack: tree.stack._nodes.map((n) => n.id), vars, lines });
      ctx.update(c.dt);
    }
    res = { ok: true, ticks };
  } catch (e) {
    res = { ok: false, error: String(e.message ?? e) };
  }
  out.push(res);
}
process.stdout.write(JSON.stringify(out));
