// Values of expressions under npm behavior3 1.3.0's ExpressionEvaluator, for b3py's differential
// test of its port. stdin: JSON [[expr, env], ...]; stdout: JSON [{ok, value} | {ok: false}].
import fs from "fs";
import { ExpressionEvaluator } from "./b3v2.mjs";
console.error = () => {};
const cases = JSON.parse(fs.readFileSync(0, "utf-8"));
const out = cases.map(([x, env]) => {
  try {
    const e = new ExpressionEvaluator(x);
    if (!e.dryRun()) return { ok: false };
    const v = e.evaluate(env);
    if (typeof v === "number" && !Number.isFinite(v)) return { ok: true, value: String(v) };
    return { ok: true, value: v === undefined ? null : v };
  } catch {
    return { ok: false };
  }
});
process.stdout.write(JSON.stringify(out));
