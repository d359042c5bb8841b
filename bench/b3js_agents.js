// behavior3js 0.2.2 (npm) ticking many agents of one tree one by one, as bench_batch.py does
// with b3py.batch. Prints JSON: agent ticks per second, best of ROUNDS.
// Usage: node bench/b3js_agents.js SHAPE AGENTS SECONDS ROUNDS   (SHAPE: npc-7 | sequence-1101)
'use strict';
const path = require('path');
const b3 = require(path.join(__dirname, '..', 'tests', 'oracle', 'node_modules', 'behavior3js'));
global.b3 = b3;
const [shape, nArg, secArg, roundArg] = process.argv.slice(2);
const N = parseInt(nArg, 10);
const secs = parseFloat(secArg || '2');
const rounds = parseInt(roundArg || '5', 10);

// the world: one flag per agent, as bench_batch.py's (same seeded pattern is not needed: the
// share of agents on each branch is what matters, 30 % each)
const enemy = new Uint8Array(N);
const hungry = new Uint8Array(N);
let x = 12345;
function rnd() { x = (x * 1103515245 + 12345) % 2147483648; return x / 2147483648; }
for (let i = 0; i < N; i++) { enemy[i] = rnd() < 0.3 ? 1 : 0; hungry[i] = rnd() < 0.3 ? 1 : 0; }

const IsEnemyVisible = b3.Class(b3.Condition, {name: 'IsEnemyVisible',
  tick: function (t) { return enemy[t.target.i] ? b3.SUCCESS : b3.FAILURE; }});
const IsHungry = b3.Class(b3.Condition, {name: 'IsHungry',
  tick: function (t) { return hungry[t.target.i] ? b3.SUCCESS : b3.FAILURE; }});
const Attack = b3.Class(b3.Action, {name: 'Attack', tick: function () { return b3.SUCCESS; }});
const Eat = b3.Class(b3.Action, {name: 'Eat', tick: function () { return b3.RUNNING; }});
const Wander = b3.Class(b3.Action, {name: 'Wander', tick: function () { return b3.RUNNING; }});
const Ok = b3.Class(b3.Action, {name: 'Ok', tick: function () { return b3.SUCCESS; }});

function make() {
  if (shape === 'npc-7') {
    return new b3.Priority({children: [
      new b3.Sequence({children: [new IsEnemyVisible(), new Attack()]}),
      new b3.Sequence({children: [new IsHungry(), new Eat()]}),
      new Wander()]});
  }
  const kids = [];
  for (let i = 0; i < 100; i++) {
    const leaves = [];
    for (let j = 0; j < 10; j++) leaves.push(new Ok());
    kids.push(new b3.Sequence({children: leaves}));
  }
  return new b3.Sequence({children: kids});
}

const tree = new b3.BehaviorTree();
tree.root = make();
const boards = [];
const targets = [];
for (let i = 0; i < N; i++) { boards.push(new b3.Blackboard()); targets.push({i: i}); }
let best = 0;
for (let r = 0; r < rounds; r++) {
  let ticks = 0;
  const t0 = process.hrtime.bigint();
  const limit = BigInt(Math.round((secs / rounds) * 1e9));
  do {
    for (let i = 0; i < N; i++) tree.tick(targets[i], boards[i]);
    ticks += N;
  } while (process.hrtime.bigint() - t0 < limit);
  const dt = Number(process.hrtime.bigint() - t0) / 1e9;
  best = Math.max(best, ticks / dt);
}
process.stdout.write(JSON.stringify({agent_ticks_per_s: best}));
