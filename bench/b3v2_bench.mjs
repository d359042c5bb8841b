// npm behavior3 1.3.0 (the v2 runtime, tests/oracle/b3v2.mjs) on the shape bench_v2.py ticks: a
// Sequence of OUTER Sequences of INNER leaves of the user's own class (each returns success).
// Usage: node bench/b3v2_bench.mjs SECONDS ROUNDS OUTER INNER; prints JSON {"rate": ...}
// (node executions per second, best of ROUNDS).
import { Context, Node, Tree } from "../tests/oracle/b3v2.mjs";

const [secs, rounds, outer, inner] = process.argv.slice(2).map(Number);

class Ok extends Node {
  onTick() { return "success"; }
  static get descriptor() { return { name: "Ok", type: "Action", children: 0, desc: "user leaf" }; }
}

let id = 0;
const leaf = () => ({ id: ++id, name: "Ok" });
const kids = [];
for (let i = 0; i < outer; i++) {
  const ls = [];
  for (let j = 0; j < inner; j++) ls.push(leaf());
  kids.push({ id: ++id, name: "Sequence", children: ls });
}
const data = { name: "bench", root: { id: ++id, name: "Sequence", children: kids } };
const nodes = 1 + outer * (1 + inner);

class Ctx extends Context {
  constructor() { super(); this.registerNode(Ok); }
  loadTree(path) { this.trees[path] = this._createTree(data); return this.trees[path]; }
}
const ctx = new Ctx();
ctx.loadTree("t");
const tree = new Tree(ctx, {}, "t");
if (tree.tick() !== "success") throw new Error("the bench tree did not succeed");
let best = 0;
for (let r = 0; r < rounds; r++) {
  let ticks = 0;
  const t0 = process.hrtime.bigint();
  const limit = BigInt(Math.round((secs / rounds) * 1e9));
  while (process.hrtime.bigint() - t0 < limit) {
    for (let i = 0; i < 10; i++) tree.tick();
    ticks += 10;
  }
  const dt = Number(process.hrtime.bigint() - t0) / 1e9;
  best = Math.max(best, (ticks * nodes) / dt);
}
process.stdout.write(JSON.stringify({ rate: best }));
