// Containment of the SR-ESMF's sets in a recording with /sim/state and /esmf/set:
//   node esmf_eval.mjs FILE.mcap
// Prints one JSON line: sets, checked, inside, flagged (suspect/disjoint/invalid), the worst
// level (x - c)^T (L L^T)^-1 (x - c) of an unflagged set, and the mean position and attitude
// semi-axes (projections on each axis).
import { open } from "node:fs/promises";
import { createRequire } from "node:module";
const require = createRequire(import.meta.url);
const { McapIndexedReader } = require("@mcap/core");
const { FileHandleReadable } = require("@mcap/nodejs");
const { parseIDL } = require("@foxglove/omgidl-parser");
const { MessageReader } = require("@foxglove/omgidl-serialization");
const { decompress } = require("fzstd");
const h = await open(process.argv[2], "r");
const r = await McapIndexedReader.Initialize({ readable: new FileHandleReadable(h),
  decompressHandlers: { zstd: (b, n) => decompress(b, new Uint8Array(Number(n))) } });
const readers = new Map();
for (const [id, ch] of r.channelsById) {
  const s = r.schemasById.get(ch.schemaId);
  readers.set(id, new MessageReader(s.name, parseIDL(new TextDecoder().decode(s.data))));
}
const truth = new Map(), sets = [];
for await (const m of r.readMessages({ topics: ["/sim/state", "/esmf/set"] })) {
  const ch = r.channelsById.get(m.channelId);
  const v = readers.get(m.channelId).readMessage(m.data);
  if (ch.topic === "/sim/state") {
    truth.set(BigInt(v.header.stamp_ns), [v.airspeed_mps, v.alpha_rad, v.q_radps, v.theta_rad, v.p_radps, v.phi_rad,
      v.r_radps, v.psi_rad, v.beta_rad, v.x_m, v.y_m, v.h_m]);
  } else sets.push(v);
}
const st = { sets: 0, checked: 0, inside: 0, suspect: 0, disjoint: 0, invalid: 0, flagged_outside: 0,
  worst_unflagged: 0, first_outside_s: null, pos_axes: [0, 0, 0], att_axes: [0, 0, 0], n_axes: 0 };
const kSetDisjoint = 1, kSetInvalid = 4, kSetSuspect = 8;
for (const s of sets) {
  st.sets++;
  const flags = s.status;
  if (flags & kSetInvalid) { st.invalid++; continue; }
  const x = truth.get(BigInt(s.state_time_ns));
  if (!x) continue;
  const n = 12, L = Array.from({ length: n }, () => new Array(n).fill(0));
  let k = 0;
  for (let i = 0; i < n; i++) for (let j = 0; j <= i; j++) L[i][j] = s.sqrt_shape[k++];
  const e = x.map((xi, i) => xi - s.center[i]);
  e[7] -= 2 * Math.PI * Math.round(e[7] / (2 * Math.PI));
  const z = new Array(n).fill(0);
  for (let i = 0; i < n; i++) { let acc = e[i]; for (let j = 0; j < i; j++) acc -= L[i][j] * z[j]; z[i] = acc / L[i][i]; }
  const q = z.reduce((a, b) => a + b * b, 0);
  const flagged = (flags & (kSetSuspect | kSetDisjoint)) !== 0;
  if (flags & kSetSuspect) st.suspect++;
  if (flags & kSetDisjoint) st.disjoint++;
  st.checked++;
  if (q <= 1 + 1e-9) st.inside++;
  else if (flagged) st.flagged_outside++;
  else { st.worst_unflagged = Math.max(st.worst_unflagged, q); if (st.first_outside_s === null) st.first_outside_s = Number(s.state_time_ns) / 1e9; }
  const axis = (i) => Math.sqrt(L[i].reduce((a, b) => a + b * b, 0));
  [9, 10, 11].forEach((i, j) => st.pos_axes[j] += axis(i));
  [5, 3, 7].forEach((i, j) => st.att_axes[j] += axis(i) * 180 / Math.PI);
  st.n_axes++;
}
st.pos_axes = st.pos_axes.map((a) => +(a / st.n_axes).toFixed(2));
st.att_axes = st.att_axes.map((a) => +(a / st.n_axes).toFixed(2));
delete st.n_axes;
console.log(JSON.stringify(st));
