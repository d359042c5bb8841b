// behavior3js 0.2.2 (npm) on the same tree shapes as bench.py; prints JSON rates.
// Usage: node bench/b3js_bench.js SECONDS [ROUNDS [SHAPE]]
'use strict';
const path = require('path');
const b3 = require(path.join(__dirname, '..', 'tests', 'oracle', 'node_modules', 'behavior3js'));
global.b3 = b3;
const secs = parseFloat(process.argv[2] || '2');
const rounds = parseInt(process.argv[3] || '5', 10);

const Alternate = b3.Class(b3.Action, {
  name: 'Alternate',
  initialize: function () { b3.Action.prototype.initialize.call(this); this.k = 0; },
  tick: function () { this.k++; return this.k % 2 ? b3.RUNNING : b3.SUCCESS; },
});

const Succeed = b3.Class(b3.Action, {name: 'Succeed', tick: function () { return b3.SUCCESS; }});
const Fail = b3.Class(b3.Action, {name: 'Fail', tick: function () { return b3.FAILURE; }});

function seqOfSeqs(outer, inner, lastFails, top, own) {
  const Ok = own ? Succeed : b3.Succeeder;
  const Bad = own ? Fail : b3.Failer;
  const kids = [];
  for (let i = 0; i < outer; i++) {
    const leaves = [];
    for (let j = 0; j < inner; j++) leaves.push(lastFails && j === inner - 1 ? new Bad() : new Ok());
    kids.push(new b3.Sequence({children: leaves}));
  }
  return top === 'priority' ? new b3.Priority({children: kids}) : new b3.Sequence({children: kids});
}

function memChain(depth) {
  let node = new Alternate();
  for (let i = 0; i < depth; i++) node = new b3.MemSequence({children: [new Alternate(), node]});
  return node;
}

const shapes = {
  'sequence-1101': () => seqOfSeqs(100, 10, false, 'sequence'),
  'priority-1101': () => seqOfSeqs(100, 10, true, 'priority'),
  'sequence-1101-own-leaves': () => seqOfSeqs(100, 10, false, 'sequence', true),
  'priority-1101-own-leaves': () => seqOfSeqs(100, 10, true, 'priority', true),
  'memsequence-chain-10': () => memChain(10),
  'memsequence-chain-500': () => memChain(500),
  'tree-10001': () => seqOfSeqs(1000, 9, false, 'sequence'),
};

const only = process.argv[4];  // one shape's name: only its row (bench.py --paired)
const out = {};
for (const [name, make] of Object.entries(shapes)) {
  if (only && name !== only) continue;
  const tree = new b3.BehaviorTree();
  tree.root = make();
  const bb = new b3.Blackboard();
  let best = 0;
  for (let r = 0; r < rounds; r++) { // best of several rounds, as bench.py does
    let nodes = 0;
    const t0 = process.hrtime.bigint();
    const limit = BigInt(Math.round((secs / rounds) * 1e9));
    while (process.hrtime.bigint() - t0 < limit) {
      for (let i = 0; i < 10; i++) { tree.tick(null, bb); nodes += bb.get('nodeCount', tree.id); }
    }
    const dt = Number(process.hrtime.bigint() - t0) / 1e9;
    best = Math.max(best, nodes / dt);
  }
  out[name] = {nodes_per_s: best};
}
process.stdout.write(JSON.stringify(out));
