// Runs random trees in behavior3js 0.2.2 (the npm package) and prints statuses and hook traces.
// Usage: node run_b3js.js cases.json compat|fixed
// "fixed" applies b3py's fixes to the reference: A and B (close-after-tick), C (closing a node
// closes its open descendants first) and D (Limiter's open keeps the count).
'use strict';
const fs = require('fs');
const path = require('path');
const b3 = require(path.join(__dirname, 'node_modules', 'behavior3js'));
global.b3 = b3; // the published Repeater refers to a global b3

let fakeNow = 0;
Date.prototype.getTime = function () { return fakeNow; };

const NAMES = {1: 'SUCCESS', 2: 'FAILURE', 3: 'RUNNING', 4: 'ERROR'};
const name = (s) => (s in NAMES ? NAMES[s] : String(s));

const Script = b3.Class(b3.Action, {
  name: 'Script',
  initialize: function (p) { b3.Action.prototype.initialize.call(this); this.k = 0; },
  tick: function (t) { const sc = this.properties.script; const s = sc[this.k % sc.length]; this.k++; return s; },
});

const mode = process.argv[3];
if (mode === 'fixed') {
  b3.BehaviorTree.prototype.tick = function (target, bb) {
    const tick = new b3.Tick();
    tick.debug = this.debug; tick.target = target; tick.blackboard = bb; tick.tree = this;
    const state = this.root._execute(tick);
    const last = bb.get('openNodes', this.id);
    const curr = tick._openNodes.slice(0);
    for (let i = last.length - 1; i >= 0; i--) {
      const n = last[i];
      if (curr.indexOf(n) < 0 && bb.get('isOpen', this.id, n.id)) n._close(tick);
    }
    bb.set('openNodes', curr, this.id);
    return state;
  };
  b3.Tick.prototype._closeNode = function (node) {
    const st = this._openNodes;
    const at = st.lastIndexOf(node);
    if (at < 0) return;
    while (st.length - 1 > at) {
      const d = st.pop();
      this.blackboard.set('isOpen', false, this.tree.id, d.id);
      d.close(this);
    }
    st.pop();
  };
  b3.Limiter.prototype.open = function (t) {
    if (t.blackboard.get('i', t.tree.id, this.id) === undefined) t.blackboard.set('i', 0, t.tree.id, this.id);
  };
}

const cases = JSON.parse(fs.readFileSync(process.argv[2], 'utf8'));
const out = [];
for (const c of cases) {
  const tree = new b3.BehaviorTree();
  tree.load(c.tree, {Script: Script});
  let log = [];
  const seen = new Set();
  const walk = (n) => {
    if (!n || seen.has(n)) return; seen.add(n);
    for (const h of ['enter', 'open', 'close', 'exit']) {
      const orig = n[h];
      n[h] = function (t) { log.push([h, n.id]); return orig.call(this, t); };
    }
    const ot = n.tick;
    n.tick = function (t) { const s = ot.call(this, t); log.push(['tick', n.id, name(s)]); return s; };
    (n.children || []).forEach(walk);
    walk(n.child);
  };
  walk(tree.root);
  const bb = new b3.Blackboard();
  const ticks = [];
  fakeNow = c.start;
  for (let k = 0; k < c.ticks; k++) {
    fakeNow += c.step;
    log = [];
    const s = tree.tick(null, bb);
    ticks.push({status: name(s), events: log});
  }
  out.push(ticks);
}
process.stdout.write(JSON.stringify(out));
