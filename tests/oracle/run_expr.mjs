// Validity of expressions under npm behavior3 1.3.0's ExpressionEvaluator (constructor + dryRun),
// for b3py's differential test of its port. stdin: JSON array of strings; stdout: JSON booleans.
import fs from "fs";
import { ExpressionEvaluator } from "./b3v2.mjs";
console.error = () => {};  // dryRun prints why an expression is invalid; only the verdict matters
const exprs = JSON.parse(fs.readFileSync(0, "utf-8"));
const out = exprs.map((x) => {
  try {
    return new ExpressionEvaluator(x).dryRun();
  } catch {
    return false;
  }
});
process.stdout.write(JSON.stringify(out));
