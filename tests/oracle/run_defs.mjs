// The node descriptors npm behavior3 1.3.0 registers in a fresh Context (name -> descriptor):
// what b3py's built-in v2 classes declare (their palette entries) must match.
import { Context } from "./b3v2.mjs";

const ctx = new Context();
process.stdout.write(JSON.stringify(ctx.nodeDefs));
